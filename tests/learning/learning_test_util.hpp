#pragma once
// Helpers shared by the learning tests.

#include <unistd.h>

#include <filesystem>
#include <string>

namespace pickahead {

// An empty temporary folder of this process, e.g. /tmp/pickahead_learning_kill_1234.
inline std::filesystem::path fresh_test_dir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pickahead_learning_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace pickahead
