#include "model_archive.hpp"

#include <torch/torch.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "pickahead/core/atomic_file.hpp"

namespace pickahead::model_archive {

namespace {
constexpr const char* format_key = "pickahead_format";
constexpr const char* metadata_key = "pickahead_metadata";
}  // namespace

std::string utc_now_iso8601() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

void save(const torch::nn::Module& module, const Format& format, const std::string& metadata_json,
          const std::string& path) {
  const std::string kind = format.kind;
  torch::serialize::OutputArchive archive;
  module.save(archive);
  archive.write(format_key, c10::IValue(std::string(format.tag)));
  archive.write(metadata_key, c10::IValue(metadata_json));
  std::ostringstream bytes;
  try {
    archive.save_to(bytes);
  } catch (const c10::Error& e) {
    throw std::runtime_error(path + ": cannot write " + kind + ": " + first_line(e.what_without_backtrace()));
  }
  try {
    write_file_atomically(path, bytes.str());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + " (" + kind + ")");  // e names the path
  }
}

std::string open(torch::serialize::InputArchive& archive, const std::string& path, const Format& format) {
  const std::string kind = format.kind;
  const std::string format_tag = format.tag;
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error(path + ": cannot read " + kind + ": no such file");
  }
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw std::runtime_error(path + ": not a pickahead " + kind + " (not a LibTorch archive: " +
                             first_line(e.what_without_backtrace()) + ")");
  }
  c10::IValue stored_format;
  if (!archive.try_read(format_key, stored_format) || !stored_format.isString()) {
    throw std::runtime_error(path + ": not a pickahead " + kind + " (a LibTorch archive without a " + format_key +
                             " entry)");
  }
  if (stored_format.toStringRef() != format_tag) {
    throw std::runtime_error(path + ": not a " + kind + ": the file is \"" + stored_format.toStringRef() +
                             "\", expected \"" + format_tag + "\"");
  }
  c10::IValue metadata_text;
  if (!archive.try_read(metadata_key, metadata_text) || !metadata_text.isString()) {
    throw std::runtime_error(path + ": damaged " + kind + ": no " + metadata_key + " entry");
  }
  return metadata_text.toStringRef();
}

void load_parameters(torch::nn::Module& module, torch::serialize::InputArchive& archive, const std::string& path,
                     const Format& format) {
  try {
    module.load(archive);
  } catch (const c10::Error& e) {
    throw std::runtime_error(path + ": damaged " + format.kind + ": " + first_line(e.what_without_backtrace()));
  }
}

}  // namespace pickahead::model_archive
