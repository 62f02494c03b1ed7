#pragma once
// In-memory 16-bit greyscale PNG encoding for the dataset's image blobs: no temporary files, so that
// storing an image is one SQLite write and cannot leave files behind when the process dies.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pickahead {

using PngTexts = std::vector<std::pair<std::string, std::string>>;  // tEXt chunks: key, value

// values: row-major, width x height. Throws std::invalid_argument for a size mismatch and
// std::runtime_error when libpng fails.
std::vector<std::uint8_t> encode_u16_png(const std::vector<std::uint16_t>& values, int width, int height,
                                         const PngTexts& texts = {});

// Decodes a 16-bit greyscale PNG that must be exactly expected_width x expected_height (checked before
// anything is allocated, so a damaged header cannot ask for gigabytes). Throws std::runtime_error with
// the problem only; the caller adds which blob it was.
std::vector<std::uint16_t> decode_u16_png(const std::uint8_t* data, std::size_t size, int expected_width,
                                          int expected_height);

}  // namespace pickahead
