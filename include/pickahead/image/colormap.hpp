#pragma once
// Colour maps for pictures people look at: depth in grey, uncertainty from blue (low) to red (high).

#include <array>
#include <cstdint>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/image/rgb_image.hpp"

namespace pickahead {

// t in [0, 1] (clamped) -> blue (0) through cyan, green, yellow to red (1), like matplotlib's "jet".
std::array<std::uint8_t, 3> blue_to_red(double t);
// Values (e.g. variance) mapped linearly from [lo, hi] to blue..red.
RgbImage colorize(const std::vector<float>& values, int width, int height, double lo, double hi);
// Depth image in grey, nearer brighter, no measurement black.
RgbImage depth_to_grey(const OrthographicImage& image);
// Horizontal concatenation of equally tall pictures with a gap, for picture grids.
RgbImage hconcat(const std::vector<RgbImage>& images, int gap_px = 2);
RgbImage vconcat(const std::vector<RgbImage>& images, int gap_px = 2);
// Each pixel repeated factor x factor times (nearest neighbour), so small windows are readable.
// Throws std::invalid_argument naming the factor when it is below 1.
RgbImage upscale_nearest(const RgbImage& image, int factor);

}  // namespace pickahead
