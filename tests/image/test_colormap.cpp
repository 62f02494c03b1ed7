#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "pickahead/image/colormap.hpp"

namespace pickahead {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

// Hue in degrees, 0 = red, 120 = green, 240 = blue.
double hue_deg(const Rgb& colour) {
  const double r = colour[0];
  const double g = colour[1];
  const double b = colour[2];
  const double max = std::max({r, g, b});
  const double min = std::min({r, g, b});
  if (max == min) return 0.0;
  double hue = 0.0;
  if (max == r) {
    hue = 60.0 * std::fmod((g - b) / (max - min), 6.0);
  } else if (max == g) {
    hue = 60.0 * ((b - r) / (max - min) + 2.0);
  } else {
    hue = 60.0 * ((r - g) / (max - min) + 4.0);
  }
  return hue < 0.0 ? hue + 360.0 : hue;
}

Rgb pixel(const RgbImage& image, int x, int y) {
  const std::size_t at = (static_cast<std::size_t>(y) * image.width + x) * 3;
  return {image.rgb[at], image.rgb[at + 1], image.rgb[at + 2]};
}

RgbImage solid(int width, int height, Rgb colour) {
  RgbImage image{width, height, {}};
  for (int k = 0; k < width * height; ++k) image.rgb.insert(image.rgb.end(), colour.begin(), colour.end());
  return image;
}

TEST(BlueToRed, EndpointsAndMiddle) {
  EXPECT_EQ(blue_to_red(0.0), (Rgb{0, 0, 128}));
  EXPECT_EQ(blue_to_red(1.0), (Rgb{128, 0, 0}));
  const Rgb middle = blue_to_red(0.5);
  EXPECT_EQ(middle[1], 255);  // green dominates
  EXPECT_LT(middle[0], 255);
  EXPECT_LT(middle[2], 255);
  // Clamped outside [0, 1]; NaN shows as the low end rather than garbage.
  EXPECT_EQ(blue_to_red(-3.0), blue_to_red(0.0));
  EXPECT_EQ(blue_to_red(7.0), blue_to_red(1.0));
  EXPECT_EQ(blue_to_red(std::nan("")), blue_to_red(0.0));
}

TEST(BlueToRed, HueFallsMonotonicallyFromBlueToRed) {
  double previous_hue = hue_deg(blue_to_red(0.0));
  EXPECT_DOUBLE_EQ(previous_hue, 240.0);
  for (int k = 1; k <= 1000; ++k) {
    const double hue = hue_deg(blue_to_red(k / 1000.0));
    EXPECT_LE(hue, previous_hue + 1e-9) << "t = " << k / 1000.0;
    previous_hue = hue;
  }
  EXPECT_DOUBLE_EQ(previous_hue, 0.0);
}

TEST(Colorize, MapsTheRangeOntoTheColourMap) {
  const std::vector<float> values = {0.0f, 1.0f, 2.0f, -5.0f, 9.0f, std::nanf("")};
  const RgbImage image = colorize(values, 3, 2, 0.0, 2.0);
  EXPECT_EQ(image.width, 3);
  EXPECT_EQ(image.height, 2);
  ASSERT_EQ(image.rgb.size(), 18u);
  EXPECT_EQ(pixel(image, 0, 0), blue_to_red(0.0));
  EXPECT_EQ(pixel(image, 1, 0), blue_to_red(0.5));
  EXPECT_EQ(pixel(image, 2, 0), blue_to_red(1.0));
  EXPECT_EQ(pixel(image, 0, 1), blue_to_red(0.0));
  EXPECT_EQ(pixel(image, 1, 1), blue_to_red(1.0));
  EXPECT_EQ(pixel(image, 2, 1), (Rgb{0, 0, 0}));
  // A constant field does not divide by zero.
  EXPECT_EQ(pixel(colorize({3.0f}, 1, 1, 3.0, 3.0), 0, 0), blue_to_red(0.0));
  EXPECT_THROW(colorize(values, 2, 2, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(colorize(values, 3, 2, 1.0, 0.0), std::invalid_argument);
}

TEST(DepthToGrey, NearerIsBrighterAndMissingIsBlack) {
  OrthographicImage image(4, 1, 1000, 0.2, 0.4);
  image.at(0, 0) = 0.2f;  // nearest
  image.at(1, 0) = 0.3f;
  image.at(2, 0) = 0.4f;  // farthest
  image.at(3, 0) = 0.0f;  // no measurement
  const RgbImage grey = depth_to_grey(image);
  ASSERT_EQ(grey.width, 4);
  ASSERT_EQ(grey.height, 1);
  EXPECT_EQ(pixel(grey, 0, 0), (Rgb{255, 255, 255}));
  EXPECT_GT(pixel(grey, 1, 0)[0], pixel(grey, 2, 0)[0]);
  EXPECT_NEAR(pixel(grey, 1, 0)[0], 128, 1);
  EXPECT_EQ(pixel(grey, 2, 0), (Rgb{1, 1, 1}));  // still distinguishable from no measurement
  EXPECT_EQ(pixel(grey, 3, 0), (Rgb{0, 0, 0}));
}

TEST(Concat, HorizontalPlacesPicturesWithWhiteGaps) {
  const RgbImage left = solid(2, 3, {10, 20, 30});
  const RgbImage right = solid(4, 3, {40, 50, 60});
  const RgbImage joined = hconcat({left, right}, 1);
  EXPECT_EQ(joined.width, 7);
  EXPECT_EQ(joined.height, 3);
  ASSERT_EQ(joined.rgb.size(), 7u * 3u * 3u);
  for (int y = 0; y < 3; ++y) {
    EXPECT_EQ(pixel(joined, 1, y), (Rgb{10, 20, 30}));
    EXPECT_EQ(pixel(joined, 2, y), (Rgb{255, 255, 255}));
    EXPECT_EQ(pixel(joined, 3, y), (Rgb{40, 50, 60}));
    EXPECT_EQ(pixel(joined, 6, y), (Rgb{40, 50, 60}));
  }
  EXPECT_EQ(hconcat({left, right, left}).width, 2 + 2 + 4 + 2 + 2);  // default gap 2
  EXPECT_EQ(hconcat({left}, 5).width, 2);
  EXPECT_EQ(hconcat({}).width, 0);
  EXPECT_THROW(hconcat({left, solid(2, 4, {0, 0, 0})}), std::invalid_argument);
  EXPECT_THROW(hconcat({left, right}, -1), std::invalid_argument);
  EXPECT_THROW(hconcat({left, RgbImage{2, 3, std::vector<std::uint8_t>(5)}}), std::invalid_argument);
}

TEST(Concat, VerticalPlacesPicturesWithWhiteGaps) {
  const RgbImage top = solid(3, 2, {10, 20, 30});
  const RgbImage bottom = solid(3, 1, {40, 50, 60});
  const RgbImage joined = vconcat({top, bottom}, 3);
  EXPECT_EQ(joined.width, 3);
  EXPECT_EQ(joined.height, 6);
  ASSERT_EQ(joined.rgb.size(), 3u * 6u * 3u);
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(pixel(joined, x, 1), (Rgb{10, 20, 30}));
    for (int y = 2; y < 5; ++y) EXPECT_EQ(pixel(joined, x, y), (Rgb{255, 255, 255}));
    EXPECT_EQ(pixel(joined, x, 5), (Rgb{40, 50, 60}));
  }
  EXPECT_THROW(vconcat({top, solid(4, 2, {0, 0, 0})}), std::invalid_argument);
  // A grid: rows of hconcat stacked by vconcat.
  const RgbImage row = hconcat({top, top});
  EXPECT_EQ(vconcat({row, row}).height, 2 + 2 + 2);
  EXPECT_EQ(vconcat({row, row}).width, 8);
}

}  // namespace
}  // namespace pickahead
