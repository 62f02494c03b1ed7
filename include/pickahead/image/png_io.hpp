#pragma once
// Lossless 16-bit PNG I/O for depth images, and 8-bit RGB PNG output for pictures.

#include <cstdint>
#include <string>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// Writes a 16-bit greyscale PNG (the encoding of OrthographicImage::to_u16) and keeps pixel density,
// depth range and camera pose in PNG text chunks, so that read_depth_png returns an equal image.
// Throws std::runtime_error naming the path on failure.
void write_depth_png(const std::string& path, const OrthographicImage& image);
// Reads a PNG written by write_depth_png. A 16-bit greyscale PNG without pickahead's text chunks is read
// with the default density and range. Throws std::runtime_error naming the path and the problem
// (missing file, not a PNG, not 16-bit greyscale, bad metadata).
OrthographicImage read_depth_png(const std::string& path);

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};
void write_rgb_png(const std::string& path, const RgbImage& image);
RgbImage read_rgb_png(const std::string& path);

}  // namespace pickahead
