#pragma once
// A fresh folder of the temporary directory for one test (this process's id in its name, so that test
// runs side by side do not meet).

#include <unistd.h>

#include <filesystem>
#include <string>

namespace pickahead::test {

inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("pickahead-core-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

}  // namespace pickahead::test
