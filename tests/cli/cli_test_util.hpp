#pragma once
// Helpers of the CLI tests, which run the real `pickahead` executable (PICKAHEAD_EXECUTABLE) as a user
// would; one test file per subcommand. Brings what every one of them uses (GoogleTest, files, JSON).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace pickahead::test {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// `pickahead ARGUMENTS` through the shell; its exit code and everything it printed.
inline Result run(const std::string& arguments) {
  const std::string command = std::string(PICKAHEAD_EXECUTABLE) + " " + arguments + " 2>&1";
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) r.output += buffer.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The last line of `text` (e.g. the JSON object that --json prints last).
inline std::string last_line(const std::string& text) {
  std::string s = text;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s.substr(s.find_last_of('\n') + 1);
}

// A temporary folder of this process (each test case runs in a process of its own).
inline std::filesystem::path temp_dir() {
  auto dir = std::filesystem::temp_directory_path() / ("pickahead_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

// A fresh folder `name` in temp_dir() with a tiny collection of `actions` actions for training M on
// (configs/tiny-manipulation.json), collected by `pickahead collect`.
struct TinyCollection {
  std::filesystem::path dir;
  std::string db;          // DIR/tiny.db
  std::string model;       // DIR/m.pt, where the tests train M to
  std::string tiny;        // the tiny model config
  Result collected;        // of the collect command
};
inline TinyCollection tiny_collection(const std::string& name, int actions) {
  TinyCollection c;
  c.dir = temp_dir() / name;
  std::filesystem::remove_all(c.dir);
  std::filesystem::create_directories(c.dir);
  c.db = (c.dir / "tiny.db").string();
  c.model = (c.dir / "m.pt").string();
  c.tiny = std::string(PICKAHEAD_CONFIGS_DIR) + "/tiny-manipulation.json";
  c.collected = run("collect --db " + c.db + " --actions " + std::to_string(actions) +
                    " --retrain-every 10000000 --rotations 2 --epochs 1 --steps-per-epoch 1 --seed 1 --model-config " +
                    c.tiny);
  return c;
}

}  // namespace pickahead::test
