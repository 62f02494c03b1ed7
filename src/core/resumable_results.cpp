#include "pickahead/core/resumable_results.hpp"

#include <fstream>
#include <iterator>
#include <system_error>
#include <utility>

#include "pickahead/core/atomic_file.hpp"

namespace pickahead {

ResumableResults::ResumableResults(std::filesystem::path file, nlohmann::json settings)
    : file_(std::move(file)), settings_(std::move(settings)) {
  std::error_code error;
  if (file_.empty() || !std::filesystem::is_regular_file(file_, error)) return;
  std::ifstream in(file_, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("settings") || !j.contains("items") || !j["items"].is_object()) {
    opened_ = Opened::unreadable;
  } else if (j["settings"] != settings_) {
    opened_ = Opened::other_settings;
  } else {
    items_ = j["items"];
    opened_ = Opened::resumed;
  }
}

const nlohmann::json* ResumableResults::find(const std::string& id) const {
  const auto it = items_.find(id);
  return it == items_.end() ? nullptr : &*it;
}

void ResumableResults::add(const std::string& id, nlohmann::json item) {
  items_[id] = std::move(item);
  write();
}

void ResumableResults::write() const {
  if (file_.empty()) return;
  write_file_atomically(file_, nlohmann::json{{"settings", settings_}, {"items", items_}}.dump() + "\n");
}

void ResumableResults::remove_file() {
  if (file_.empty()) return;
  std::error_code error;
  std::filesystem::remove(file_, error);
}

}  // namespace pickahead
