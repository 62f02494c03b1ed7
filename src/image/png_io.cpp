#include "pickahead/image/png_io.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

#include "pickahead/core/atomic_file.hpp"
#include "pickahead/image/png_codec.hpp"

namespace pickahead {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("PNG '" + path + "': " + problem);
}

std::string system_error_text() { return std::strerror(errno); }

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

std::vector<std::uint8_t> read_file(const std::string& path) {
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) fail(path, "cannot open for reading: " + system_error_text());
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[1 << 16];
  std::size_t count = 0;
  while ((count = std::fread(chunk, 1, sizeof(chunk), file.get())) > 0) bytes.insert(bytes.end(), chunk, chunk + count);
  if (std::ferror(file.get()) != 0) fail(path, "read failed: " + system_error_text());
  return bytes;
}

// Atomically (core/atomic_file.hpp): a failed or killed write leaves the old file, never a truncated one.
// The folder must exist (a missing one is a wrong path more often than not).
void write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder)) fail(path, "cannot open for writing: no folder " + folder.string());
  try {
    write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const std::runtime_error& error) {
    fail(path, error.what());
  }
}

// Runs a codec call; its errors (which name only the problem) get the path, keeping their type.
template <typename Codec>
auto naming_path(const std::string& path, Codec&& codec) {
  try {
    return codec();
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument("PNG '" + path + "': " + error.what());
  } catch (const std::runtime_error& error) {
    fail(path, error.what());
  }
}

}  // namespace

void write_depth_png(const std::string& path, const OrthographicImage& image) {
  if (image.empty()) fail(path, "cannot write an empty image");
  write_file(path, naming_path(path, [&] { return encode_depth_png(image); }));
}

OrthographicImage read_depth_png(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file(path);
  return naming_path(path, [&] { return decode_depth_png(bytes); });
}

void write_rgb_png(const std::string& path, const RgbImage& image) {
  write_file(path, naming_path(path, [&] { return encode_rgb_png(image); }));
}

RgbImage read_rgb_png(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file(path);
  return naming_path(path, [&] { return decode_rgb_png(bytes); });
}

}  // namespace pickahead
