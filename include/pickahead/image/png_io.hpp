#pragma once
// PNG files: the in-memory codec of png_codec.hpp plus reading and writing the bytes. Lossless 16-bit
// depth images, 8-bit RGB pictures.

#include <string>

#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/image/rgb_image.hpp"

namespace pickahead {

// Writes a 16-bit greyscale PNG (encode_depth_png), so that read_depth_png returns an equal image.
// Throws std::runtime_error naming the path on failure and leaves no partial file behind.
void write_depth_png(const std::string& path, const OrthographicImage& image);
// Reads a PNG written by write_depth_png. A 16-bit greyscale PNG without pickahead's text chunks is read
// with the default density and range. Throws std::runtime_error naming the path and the problem
// (missing file, not a PNG, not 16-bit greyscale, bad metadata).
OrthographicImage read_depth_png(const std::string& path);

// Throws std::invalid_argument naming the path when the size and the bytes do not agree.
void write_rgb_png(const std::string& path, const RgbImage& image);
RgbImage read_rgb_png(const std::string& path);

}  // namespace pickahead
