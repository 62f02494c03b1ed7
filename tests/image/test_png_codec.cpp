#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/image/format_exact.hpp"
#include "pickahead/image/png_codec.hpp"

namespace pickahead {
namespace {

std::string runtime_error_message(const std::vector<std::uint8_t>& png, int width, int height) {
  try {
    decode_grey16_png(png, width, height);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected a std::runtime_error";
  return "";
}

Grey16Image grey(int width, int height, std::vector<std::uint16_t> values, PngTexts texts = {}) {
  return {width, height, std::move(values), std::move(texts)};
}

TEST(PngCodec, Grey16RoundTripIsExactIncludingExtremes) {
  const int width = 37;  // odd sizes catch row-stride mistakes
  const int height = 23;
  std::vector<std::uint16_t> values(static_cast<std::size_t>(width) * height);
  std::mt19937 rng(1);
  for (std::uint16_t& v : values) v = static_cast<std::uint16_t>(rng());
  values[0] = 0;
  values[1] = 65535;
  values[2] = 255;
  values[3] = 256;
  const std::vector<std::uint8_t> png = encode_grey16_png(grey(width, height, values, {{"key", "value"}}));
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  const Grey16Image decoded = decode_grey16_png(png, width, height);
  EXPECT_EQ(decoded.values, values);
  EXPECT_EQ(decoded.texts, (PngTexts{{"key", "value"}}));
  // Without an expected size, any size is accepted.
  EXPECT_EQ(decode_grey16_png(png).width, width);
  EXPECT_EQ(decode_grey16_png(png).height, height);
}

TEST(PngCodec, EncodingIsDeterministic) {
  const std::vector<std::uint16_t> values(100, 1234);
  EXPECT_EQ(encode_grey16_png(grey(10, 10, values)), encode_grey16_png(grey(10, 10, values)));
}

TEST(PngCodec, EncodeRejectsBadSizes) {
  EXPECT_THROW(encode_grey16_png(grey(3, 3, std::vector<std::uint16_t>(10))), std::invalid_argument);
  EXPECT_THROW(encode_grey16_png(grey(0, 3, {})), std::invalid_argument);
  EXPECT_THROW(encode_rgb_png({2, 2, std::vector<std::uint8_t>(11)}), std::invalid_argument);
  EXPECT_THROW(encode_rgb_png({0, 0, {}}), std::invalid_argument);
}

TEST(PngCodec, DecodeReportsBadData) {
  const std::vector<std::uint16_t> values(64 * 64, 40000);
  const std::vector<std::uint8_t> png = encode_grey16_png(grey(64, 64, values));

  EXPECT_NE(runtime_error_message({1, 2, 3}, 64, 64).find("not PNG data"), std::string::npos);
  EXPECT_NE(runtime_error_message(std::vector<std::uint8_t>(png.begin(), png.begin() + 40), 64, 64).find("truncated"),
            std::string::npos);
  EXPECT_NE(runtime_error_message(png, 64, 65).find("expected 64 x 65"), std::string::npos);

  std::vector<std::uint8_t> flipped = png;
  flipped[flipped.size() / 2] ^= 0xff;  // inside the compressed data: the CRC or zlib catches it
  EXPECT_FALSE(runtime_error_message(flipped, 64, 64).empty());

  EXPECT_THROW(decode_grey16_png(std::span<const std::uint8_t>(), 64, 64), std::runtime_error);
  EXPECT_THROW(decode_rgb_png(std::span<const std::uint8_t>()), std::runtime_error);
}

TEST(PngCodec, RgbIsNotGrey16) {
  const std::vector<std::uint8_t> png = encode_rgb_png({2, 1, {1, 2, 3, 4, 5, 6}});
  EXPECT_NE(runtime_error_message(png, 2, 1).find("16-bit greyscale"), std::string::npos);
  EXPECT_EQ(decode_rgb_png(png).rgb, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6}));
}

TEST(PngCodec, DepthImagesRoundTripInMemory) {
  OrthographicImage image(3, 2, 1234.5678901234567, 0.2123456789012345, 0.4, {0.1, -0.2, 0.3333333333333333, 1.5});
  image.from_u16({0, 1, 2, 65535, 40000, 12345});
  const OrthographicImage read = decode_depth_png(encode_depth_png(image));
  EXPECT_EQ(read.pixel_density(), image.pixel_density());
  EXPECT_EQ(read.depth_min_m(), image.depth_min_m());
  EXPECT_EQ(read.camera().z, image.camera().z);
  EXPECT_EQ(read.camera().a, image.camera().a);
  EXPECT_EQ(read.to_u16(), image.to_u16());
  // The depth texts are those of a grey16 PNG with pickahead's keys (the dataset relies on it).
  const Grey16Image raw = decode_grey16_png(encode_depth_png(image), 3, 2);
  ASSERT_EQ(raw.texts.size(), 4u);
  EXPECT_EQ(raw.texts[0], (std::pair<std::string, std::string>{"pickahead.pixel_density", "1234.5678901234567"}));
  EXPECT_EQ(raw.texts[3], (std::pair<std::string, std::string>{"pickahead.camera", "0.1 -0.2 0.3333333333333333 1.5"}));
}

TEST(FormatExact, ShortestTextThatReadsBackExactly) {
  EXPECT_EQ(format_exact(0.5), "0.5");
  EXPECT_EQ(format_exact(1000.0), "1000");
  EXPECT_EQ(format_exact(-0.2), "-0.2");
  EXPECT_EQ(format_exact(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(format_exact(1e-5), "1e-05");
}

}  // namespace
}  // namespace pickahead
