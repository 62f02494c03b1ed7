#pragma once
// An 8-bit RGB picture for people to look at (grids, failure pictures, colour renders).

#include <cstdint>
#include <vector>

namespace pickahead {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};

}  // namespace pickahead
