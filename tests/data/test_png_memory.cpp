#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "png_memory.hpp"

namespace pickahead {
namespace {

std::string runtime_error_message(const std::vector<std::uint8_t>& png, int width, int height) {
  try {
    decode_u16_png(png.data(), png.size(), width, height);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected a std::runtime_error";
  return "";
}

TEST(PngMemory, RoundTripIsExactIncludingExtremes) {
  const int width = 37;  // odd sizes catch row-stride mistakes
  const int height = 23;
  std::vector<std::uint16_t> values(static_cast<std::size_t>(width) * height);
  std::mt19937 rng(1);
  for (std::uint16_t& v : values) v = static_cast<std::uint16_t>(rng());
  values[0] = 0;
  values[1] = 65535;
  values[2] = 255;
  values[3] = 256;
  const std::vector<std::uint8_t> png = encode_u16_png(values, width, height, {{"key", "value"}});
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  EXPECT_EQ(decode_u16_png(png.data(), png.size(), width, height), values);
}

TEST(PngMemory, EncodingIsDeterministic) {
  const std::vector<std::uint16_t> values(100, 1234);
  EXPECT_EQ(encode_u16_png(values, 10, 10), encode_u16_png(values, 10, 10));
}

TEST(PngMemory, EncodeRejectsBadSizes) {
  EXPECT_THROW(encode_u16_png(std::vector<std::uint16_t>(10), 3, 3), std::invalid_argument);
  EXPECT_THROW(encode_u16_png({}, 0, 3), std::invalid_argument);
}

TEST(PngMemory, DecodeReportsBadData) {
  const std::vector<std::uint16_t> values(64 * 64, 40000);
  const std::vector<std::uint8_t> png = encode_u16_png(values, 64, 64);

  EXPECT_NE(runtime_error_message({1, 2, 3}, 64, 64).find("not PNG data"), std::string::npos);
  EXPECT_NE(runtime_error_message(std::vector<std::uint8_t>(png.begin(), png.begin() + 40), 64, 64).find("truncated"),
            std::string::npos);
  EXPECT_NE(runtime_error_message(png, 64, 65).find("expected 64 x 65"), std::string::npos);

  std::vector<std::uint8_t> flipped = png;
  flipped[flipped.size() / 2] ^= 0xff;  // inside the compressed data: the CRC or zlib catches it
  EXPECT_FALSE(runtime_error_message(flipped, 64, 64).empty());

  EXPECT_THROW(decode_u16_png(nullptr, 0, 64, 64), std::runtime_error);
}

}  // namespace
}  // namespace pickahead
