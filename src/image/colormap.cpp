#include "pickahead/image/colormap.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pickahead {

namespace {

std::uint8_t to_byte(double unit) { return static_cast<std::uint8_t>(std::lround(std::clamp(unit, 0.0, 1.0) * 255.0)); }

void check_layout(const RgbImage& image, const char* caller) {
  const std::size_t expected =
      static_cast<std::size_t>(std::max(image.width, 0)) * static_cast<std::size_t>(std::max(image.height, 0)) * 3;
  if (image.width < 0 || image.height < 0 || image.rgb.size() != expected) {
    throw std::invalid_argument(std::string(caller) + ": an image of " + std::to_string(image.width) + " x " +
                                std::to_string(image.height) + " has " + std::to_string(image.rgb.size()) +
                                " bytes, expected " + std::to_string(expected));
  }
}

void check_gap(int gap_px, const char* caller) {
  if (gap_px < 0)
    throw std::invalid_argument(std::string(caller) + ": gap_px must be >= 0, got " + std::to_string(gap_px));
}

constexpr std::uint8_t gap_value = 255;  // white gaps between pictures

}  // namespace

// matplotlib's "jet": three tent functions, so 0 is dark blue (0, 0, 128), 0.5 light green and 1 dark
// red (128, 0, 0).
std::array<std::uint8_t, 3> blue_to_red(double t) {
  if (std::isnan(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const auto tent = [t](double centre) { return 1.5 - std::abs(4.0 * t - centre); };
  return {to_byte(tent(3.0)), to_byte(tent(2.0)), to_byte(tent(1.0))};
}

RgbImage colorize(const std::vector<float>& values, int width, int height, double lo, double hi) {
  if (width < 0 || height < 0 || values.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    throw std::invalid_argument("colorize: " + std::to_string(values.size()) + " values do not fill " +
                                std::to_string(width) + " x " + std::to_string(height));
  }
  if (!(hi >= lo)) {
    throw std::invalid_argument("colorize: hi (" + std::to_string(hi) + ") must be >= lo (" + std::to_string(lo) + ")");
  }
  RgbImage image{width, height, std::vector<std::uint8_t>(values.size() * 3)};
  const double range = hi - lo;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double value = values[k];
    std::array<std::uint8_t, 3> colour = {0, 0, 0};  // NaN: black, so it stands out
    if (!std::isnan(value)) {
      // A constant field (hi == lo) shows everything at or below it as blue.
      const double t = range > 0.0 ? (value - lo) / range : (value > lo ? 1.0 : 0.0);
      colour = blue_to_red(t);
    }
    std::copy(colour.begin(), colour.end(), image.rgb.begin() + static_cast<std::ptrdiff_t>(3 * k));
  }
  return image;
}

RgbImage depth_to_grey(const OrthographicImage& image) {
  RgbImage grey{image.width(), image.height(), std::vector<std::uint8_t>(image.data().size() * 3, 0)};
  const std::vector<std::uint16_t> encoded = image.to_u16();
  for (std::size_t k = 0; k < encoded.size(); ++k) {
    if (encoded[k] == 0) continue;  // no measurement stays black
    // Valid depths map to 1..255 so that the farthest one is still distinguishable from black.
    const auto level = static_cast<std::uint8_t>(1 + (static_cast<unsigned>(encoded[k]) - 1u) * 254u / 65534u);
    grey.rgb[3 * k] = grey.rgb[3 * k + 1] = grey.rgb[3 * k + 2] = level;
  }
  return grey;
}

RgbImage hconcat(const std::vector<RgbImage>& images, int gap_px) {
  check_gap(gap_px, "hconcat");
  if (images.empty()) return {};
  const int height = images.front().height;
  int width = gap_px * static_cast<int>(images.size() - 1);
  for (const RgbImage& image : images) {
    check_layout(image, "hconcat");
    if (image.height != height) {
      throw std::invalid_argument("hconcat: heights differ (" + std::to_string(height) + " and " +
                                  std::to_string(image.height) + ")");
    }
    width += image.width;
  }
  RgbImage result{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 3, gap_value)};
  int column = 0;
  for (const RgbImage& image : images) {
    const std::size_t row_bytes = static_cast<std::size_t>(image.width) * 3;
    for (int row = 0; row < height; ++row) {
      const auto source = image.rgb.begin() + static_cast<std::ptrdiff_t>(row * row_bytes);
      const auto target = result.rgb.begin() + (static_cast<std::ptrdiff_t>(row) * width + column) * 3;
      std::copy(source, source + static_cast<std::ptrdiff_t>(row_bytes), target);
    }
    column += image.width + gap_px;
  }
  return result;
}

RgbImage vconcat(const std::vector<RgbImage>& images, int gap_px) {
  check_gap(gap_px, "vconcat");
  if (images.empty()) return {};
  const int width = images.front().width;
  int height = gap_px * static_cast<int>(images.size() - 1);
  for (const RgbImage& image : images) {
    check_layout(image, "vconcat");
    if (image.width != width) {
      throw std::invalid_argument("vconcat: widths differ (" + std::to_string(width) + " and " +
                                  std::to_string(image.width) + ")");
    }
    height += image.height;
  }
  RgbImage result{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height * 3, gap_value)};
  const std::size_t row_bytes = static_cast<std::size_t>(width) * 3;
  std::size_t offset = 0;
  for (const RgbImage& image : images) {
    // Rows are contiguous, so each picture is one block.
    std::copy(image.rgb.begin(), image.rgb.end(), result.rgb.begin() + static_cast<std::ptrdiff_t>(offset));
    offset += image.rgb.size() + static_cast<std::size_t>(gap_px) * row_bytes;
  }
  return result;
}

RgbImage upscale_nearest(const RgbImage& image, int factor) {
  check_layout(image, "upscale_nearest");
  if (factor < 1) {
    throw std::invalid_argument("upscale_nearest: factor must be >= 1, got " + std::to_string(factor));
  }
  const int width = image.width * factor;
  RgbImage result{width, image.height * factor,
                  std::vector<std::uint8_t>(static_cast<std::size_t>(width) * image.height * factor * 3)};
  for (int row = 0; row < result.height; ++row) {
    for (int column = 0; column < width; ++column) {
      const auto source = image.rgb.begin() +
                          (static_cast<std::ptrdiff_t>(row / factor) * image.width + column / factor) * 3;
      std::copy(source, source + 3, result.rgb.begin() + (static_cast<std::ptrdiff_t>(row) * width + column) * 3);
    }
  }
  return result;
}

}  // namespace pickahead
