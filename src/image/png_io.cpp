#include "pickahead/image/png_io.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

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

// Does not leave a truncated file behind when writing fails.
void write_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  FilePtr file(std::fopen(path.c_str(), "wb"));
  if (!file) fail(path, "cannot open for writing: " + system_error_text());
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), file.get()) == bytes.size() &&
                       std::fflush(file.get()) == 0 && std::ferror(file.get()) == 0;
  if (!written) {
    const std::string problem = "write failed: " + system_error_text();
    file.reset();
    std::remove(path.c_str());
    fail(path, problem);
  }
  if (std::fclose(file.release()) != 0) {
    const std::string problem = "close failed: " + system_error_text();
    std::remove(path.c_str());
    fail(path, problem);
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
