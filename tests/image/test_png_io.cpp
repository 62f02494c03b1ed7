#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/image/png_codec.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class PngIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = fs::temp_directory_path() /
                 ("pickahead_png_io_" + std::string(info->name()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }
  std::string path(const std::string& name) const { return (directory_ / name).string(); }

 private:
  fs::path directory_;
};

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xffffffffu;
  for (std::size_t k = 0; k < size; ++k) {
    crc ^= data[k];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::uint32_t read_u32(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  return (std::uint32_t{bytes[at]} << 24) | (std::uint32_t{bytes[at + 1]} << 16) | (std::uint32_t{bytes[at + 2]} << 8) |
         bytes[at + 3];
}

// Calls edit(type, data) for every chunk of a PNG file, then fixes each chunk's CRC, so tests can forge
// PNGs with bad metadata without linking libpng. edit must keep the data length.
void edit_chunks(const std::string& path,
                 const std::function<void(std::array<char, 4>& type, std::uint8_t* data, std::size_t size)>& edit) {
  std::vector<std::uint8_t> bytes = read_bytes(path);
  std::size_t at = 8;  // after the signature
  while (at + 12 <= bytes.size()) {
    const std::size_t length = read_u32(bytes, at);
    std::array<char, 4> type{};
    for (int k = 0; k < 4; ++k) type[k] = static_cast<char>(bytes[at + 4 + k]);
    edit(type, bytes.data() + at + 8, length);
    for (int k = 0; k < 4; ++k) bytes[at + 4 + k] = static_cast<std::uint8_t>(type[k]);
    const std::uint32_t crc = crc32(bytes.data() + at + 4, length + 4);
    for (int k = 0; k < 4; ++k) bytes[at + 8 + length + k] = static_cast<std::uint8_t>(crc >> (24 - 8 * k));
    at += 12 + length;
  }
  write_bytes(path, bytes);
}

bool is_text_chunk_with_key(const std::array<char, 4>& type, const std::uint8_t* data, std::size_t size,
                            const std::string& key) {
  return std::string(type.data(), 4) == "tEXt" && size > key.size() &&
         std::string(reinterpret_cast<const char*>(data), key.size() + 1) == key + std::string(1, '\0');
}

std::string runtime_error_message(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "(no runtime_error thrown)";
}

OrthographicImage random_depth_image(std::mt19937& gen, int width, int height) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Values with all 17 significant digits, so that a lossy text format would show.
  OrthographicImage image(width, height, 1000 + 2000 * unit(gen), 0.2 + 0.05 * unit(gen), 0.4 + 0.05 * unit(gen),
                          {unit(gen) - 0.5, unit(gen) - 0.5, 0.3 + 0.1 * unit(gen), 6.0 * unit(gen) - 3.0});
  std::uniform_int_distribution<int> value(0, 65535);
  std::vector<std::uint16_t> values(static_cast<std::size_t>(width) * height);
  for (std::uint16_t& v : values) v = static_cast<std::uint16_t>(value(gen));
  values[0] = 0;
  values[1] = 1;
  values[2] = 65535;
  image.from_u16(values);
  return image;
}

TEST_F(PngIo, RandomDepthImagesRoundTripExactly) {
  std::mt19937 gen(42);
  for (int trial = 0; trial < 10; ++trial) {
    std::uniform_int_distribution<int> side(3, 200);
    const OrthographicImage image = random_depth_image(gen, side(gen), side(gen));
    const std::string file = path("depth_" + std::to_string(trial) + ".png");
    write_depth_png(file, image);
    const OrthographicImage read = read_depth_png(file);
    ASSERT_EQ(read.width(), image.width());
    ASSERT_EQ(read.height(), image.height());
    EXPECT_EQ(read.pixel_density(), image.pixel_density());
    EXPECT_EQ(read.depth_min_m(), image.depth_min_m());
    EXPECT_EQ(read.depth_max_m(), image.depth_max_m());
    EXPECT_EQ(read.camera().x, image.camera().x);
    EXPECT_EQ(read.camera().y, image.camera().y);
    EXPECT_EQ(read.camera().z, image.camera().z);
    EXPECT_EQ(read.camera().a, image.camera().a);
    EXPECT_EQ(read.to_u16(), image.to_u16());
    EXPECT_EQ(read.data(), image.data());
  }
}

TEST_F(PngIo, FilesHoldExactlyTheBytesOfTheMemoryCodec) {
  // The dataset stores encode_depth_png's bytes as blobs; a blob saved to a file must read back.
  std::mt19937 gen(7);
  const OrthographicImage image = random_depth_image(gen, 31, 17);
  const std::string file = path("depth.png");
  write_depth_png(file, image);
  EXPECT_EQ(read_bytes(file), encode_depth_png(image));
  const RgbImage picture{2, 1, {1, 2, 3, 4, 5, 6}};
  write_rgb_png(file, picture);
  EXPECT_EQ(read_bytes(file), encode_rgb_png(picture));
}

TEST_F(PngIo, PixelsAreStoredBigEndianAsSixteenBitGrey) {
  OrthographicImage image(2, 1, 1000, 0.2, 0.4);
  image.from_u16({0x1234, 0xabcd});
  const std::string file = path("tiny.png");
  write_depth_png(file, image);
  const std::vector<std::uint8_t> bytes = read_bytes(file);
  ASSERT_GT(bytes.size(), 33u);
  // IHDR right after the signature: width, height, bit depth 16, colour type 0 (grey).
  EXPECT_EQ(std::string(bytes.begin() + 12, bytes.begin() + 16), "IHDR");
  EXPECT_EQ(read_u32(bytes, 16), 2u);
  EXPECT_EQ(read_u32(bytes, 20), 1u);
  EXPECT_EQ(bytes[24], 16);
  EXPECT_EQ(bytes[25], 0);
  EXPECT_EQ(read_depth_png(file).to_u16(), (std::vector<std::uint16_t>{0x1234, 0xabcd}));
}

TEST_F(PngIo, GreyPngWithoutMetadataGetsDefaults) {
  std::mt19937 gen(42);
  const OrthographicImage image = random_depth_image(gen, 20, 10);
  const std::string file = path("plain.png");
  write_depth_png(file, image);
  // Rename every tEXt chunk to an unknown ancillary type, which readers skip.
  edit_chunks(file, [](std::array<char, 4>& type, std::uint8_t*, std::size_t) {
    if (std::string(type.data(), 4) == "tEXt") type = {'t', 'E', 'X', 'q'};
  });
  const OrthographicImage read = read_depth_png(file);
  const OrthographicImage defaults;
  EXPECT_EQ(read.pixel_density(), defaults.pixel_density());
  EXPECT_EQ(read.depth_min_m(), defaults.depth_min_m());
  EXPECT_EQ(read.depth_max_m(), defaults.depth_max_m());
  EXPECT_EQ(read.camera().z, defaults.camera().z);
  EXPECT_EQ(read.to_u16(), image.to_u16());
}

TEST_F(PngIo, MissingFileErrorNamesThePath) {
  const std::string file = path("does_not_exist.png");
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("cannot open"), std::string::npos) << message;
  EXPECT_NE(runtime_error_message([&] { read_rgb_png(file); }).find(file), std::string::npos);
}

TEST_F(PngIo, NonPngFileIsRejected) {
  const std::string file = path("text.png");
  write_bytes(file, {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'});
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("not PNG"), std::string::npos) << message;
  const std::string short_file = path("short.png");
  write_bytes(short_file, {0x89, 'P'});
  EXPECT_NE(runtime_error_message([&] { read_depth_png(short_file); }).find("not PNG"), std::string::npos);
}

TEST_F(PngIo, RgbPngIsNotADepthImage) {
  const std::string file = path("rgb.png");
  write_rgb_png(file, {2, 2, std::vector<std::uint8_t>(12, 7)});
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("16-bit greyscale"), std::string::npos) << message;
}

TEST_F(PngIo, UnparsableMetadataIsReported) {
  std::mt19937 gen(42);
  const OrthographicImage image = random_depth_image(gen, 8, 8);
  const std::string file = path("bad_metadata.png");
  write_depth_png(file, image);
  const std::string key = "pickahead.depth_min";
  edit_chunks(file, [&](std::array<char, 4>& type, std::uint8_t* data, std::size_t size) {
    if (!is_text_chunk_with_key(type, data, size, key)) return;
    for (std::size_t k = key.size() + 1; k < size; ++k) data[k] = 'x';
  });
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find(key), std::string::npos) << message;
  EXPECT_NE(message.find("bad metadata"), std::string::npos) << message;
}

TEST_F(PngIo, InconsistentMetadataIsReported) {
  // A parsable but impossible range (depth_min > depth_max) is bad metadata too.
  OrthographicImage image(4, 4, 1000, 0.5, 0.9);
  const std::string file = path("bad_range.png");
  write_depth_png(file, image);
  edit_chunks(file, [](std::array<char, 4>& type, std::uint8_t* data, std::size_t size) {
    if (is_text_chunk_with_key(type, data, size, "pickahead.depth_max")) data[size - 1] = '1';  // 0.9 -> 0.1
  });
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("bad metadata"), std::string::npos) << message;
}

TEST_F(PngIo, TruncatedFileIsReported) {
  std::mt19937 gen(42);
  const std::string file = path("truncated.png");
  write_depth_png(file, random_depth_image(gen, 64, 64));
  std::vector<std::uint8_t> bytes = read_bytes(file);
  bytes.resize(bytes.size() / 2);
  write_bytes(file, bytes);
  const std::string message = runtime_error_message([&] { read_depth_png(file); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
}

TEST_F(PngIo, WritingIntoAMissingDirectoryThrows) {
  const std::string file = path("no_such_directory/depth.png");
  OrthographicImage image(4, 4, 1000, 0.2, 0.4);
  const std::string message = runtime_error_message([&] { write_depth_png(file, image); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(runtime_error_message([&] { write_rgb_png(file, {1, 1, {1, 2, 3}}); }).find(file), std::string::npos);
  EXPECT_THROW(write_depth_png(path("empty.png"), OrthographicImage()), std::runtime_error);
}

TEST_F(PngIo, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  const std::string file = path("depth.png");
  OrthographicImage image(4, 4, 1000, 0.2, 0.4);
  image.at(1, 2) = 0.3f;
  write_depth_png(file, image);
  const std::string blocked = path("blocked.png");  // a folder where the file should go: the rename fails
  fs::create_directories(fs::path(blocked) / "inside");
  EXPECT_NE(runtime_error_message([&] { write_depth_png(blocked, OrthographicImage(4, 4, 1000, 0.2, 0.4)); }).find(blocked),
            std::string::npos);
  EXPECT_TRUE(fs::is_directory(fs::path(blocked) / "inside"));
  EXPECT_EQ(read_depth_png(file).to_u16(), image.to_u16());
  for (const auto& entry : fs::directory_iterator(fs::path(file).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST_F(PngIo, RgbRoundTripsExactly) {
  std::mt19937 gen(42);
  std::uniform_int_distribution<int> byte(0, 255);
  RgbImage image{37, 19, std::vector<std::uint8_t>(37 * 19 * 3)};
  for (std::uint8_t& b : image.rgb) b = static_cast<std::uint8_t>(byte(gen));
  const std::string file = path("rgb.png");
  write_rgb_png(file, image);
  const RgbImage read = read_rgb_png(file);
  EXPECT_EQ(read.width, image.width);
  EXPECT_EQ(read.height, image.height);
  EXPECT_EQ(read.rgb, image.rgb);
}

TEST_F(PngIo, GreyPngReadsAsRgb) {
  OrthographicImage image(3, 1, 1000, 0.2, 0.4);
  image.from_u16({0, 0x8000, 0xffff});
  const std::string file = path("grey.png");
  write_depth_png(file, image);
  const RgbImage read = read_rgb_png(file);
  ASSERT_EQ(read.rgb.size(), 9u);
  EXPECT_EQ(read.rgb, (std::vector<std::uint8_t>{0, 0, 0, 0x80, 0x80, 0x80, 0xff, 0xff, 0xff}));
}

TEST_F(PngIo, RgbWithWrongByteCountIsRejected) {
  EXPECT_THROW(write_rgb_png(path("bad.png"), {2, 2, std::vector<std::uint8_t>(11)}), std::invalid_argument);
  EXPECT_THROW(write_rgb_png(path("bad.png"), {0, 0, {}}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path("bad.png")));
}

}  // namespace
}  // namespace pickahead
