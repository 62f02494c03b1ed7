#pragma once
// PNG encoding and decoding in memory: 16-bit greyscale (lossless, for depth) and 8-bit RGB (pictures).
// The dataset stores these bytes as blobs; png_io.hpp writes and reads them as files.
//
// Errors: std::invalid_argument for a caller's mistake (sizes that do not match), std::runtime_error
// for data that is not what was expected. Messages name the problem only; callers add which file or
// blob it was.

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/image/rgb_image.hpp"

namespace pickahead {

using PngTexts = std::vector<std::pair<std::string, std::string>>;  // tEXt chunks: key, value

struct Grey16Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> values;  // row-major, width x height
  PngTexts texts;                     // decoding: the text chunks before the image data
};

std::vector<std::uint8_t> encode_grey16_png(const Grey16Image& image);
// Decodes a 16-bit greyscale PNG. With an expected size (both > 0) the header must match it, checked
// before anything is allocated, so a damaged header cannot ask for gigabytes.
Grey16Image decode_grey16_png(std::span<const std::uint8_t> png, int expected_width = 0, int expected_height = 0);

std::vector<std::uint8_t> encode_rgb_png(const RgbImage& image);
// Any PNG (palette, grey, alpha, 16 bit) converted to 8-bit RGB.
RgbImage decode_rgb_png(std::span<const std::uint8_t> png);

// The 16-bit encoding of OrthographicImage::to_u16, with pixel density, depth range and camera pose in
// text chunks (written exactly), so that decode_depth_png returns an equal image.
std::vector<std::uint8_t> encode_depth_png(const OrthographicImage& image);
// A 16-bit greyscale PNG without pickahead's text chunks gets the default density, range and pose.
OrthographicImage decode_depth_png(std::span<const std::uint8_t> png);

}  // namespace pickahead
