#pragma once
// The finished items of a long run (episodes, rows), kept in one file so that a run with the same
// settings, started again after a kill, does not run them again:
//   {"settings": <what produced the items>, "items": {"<id>": <item>, ...}}
// The file is rewritten atomically (write_file_atomically) after each item, so that it always holds
// every item finished before the kill. A file of other settings is ignored (and replaced at the first
// item), as is one that cannot be read. LibTorch-free.

#include <cstddef>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace pickahead {

class ResumableResults {
 public:
  enum class Opened {
    no_file,         // nothing to resume (or no file given)
    resumed,         // the file's items are kept
    other_settings,  // the file was written with other settings: ignored
    unreadable,      // the file is not such a file: ignored
  };

  // Reads `file` when it exists. `file` empty: nothing is read or written (items are kept in memory).
  ResumableResults(std::filesystem::path file, nlohmann::json settings);

  Opened opened() const { return opened_; }
  const std::filesystem::path& file() const { return file_; }
  const nlohmann::json& settings() const { return settings_; }

  // The item of `id`, nullptr when it is not finished.
  const nlohmann::json* find(const std::string& id) const;
  bool contains(const std::string& id) const { return find(id) != nullptr; }
  std::size_t size() const { return items_.size(); }
  const nlohmann::json& items() const { return items_; }  // an object, id -> item

  // Keeps `item` under `id` (replacing one there) and rewrites the file.
  void add(const std::string& id, nlohmann::json item);
  // Removes the file: the run is finished (its results written elsewhere).
  void remove_file();

 private:
  void write() const;

  std::filesystem::path file_;
  nlohmann::json settings_;
  nlohmann::json items_ = nlohmann::json::object();
  Opened opened_ = Opened::no_file;
};

}  // namespace pickahead
