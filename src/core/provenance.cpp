#include "pickahead/core/provenance.hpp"

#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>

namespace pickahead {

namespace {

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

std::string git_commit() {
#ifdef PICKAHEAD_SOURCE_DIR
  const std::string command = "git -C '" PICKAHEAD_SOURCE_DIR "' describe --always --dirty 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return "unknown";
  std::string out;
  std::array<char, 128> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) out += buffer.data();
  const int status = pclose(pipe);
  out = trimmed(out);
  return status == 0 && !out.empty() ? out : "unknown";
#else
  return "unknown";
#endif
}

// The value of the first line of `file` that starts with `key`, after the separator.
std::string field_of(const char* file, const std::string& key, char separator) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const auto at = line.find(separator);
    if (at == std::string::npos) continue;
    std::string value = line.substr(at + 1);
    while (!value.empty() && (value.front() == ' ' || value.front() == '"')) value.erase(value.begin());
    while (!value.empty() && value.back() == '"') value.pop_back();
    return trimmed(value);
  }
  return "unknown";
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

}  // namespace

nlohmann::json provenance() {
  return {{"commit", git_commit()},
          {"machine",
           {{"cpu", field_of("/proc/cpuinfo", "model name", ':')},
            {"cores", std::thread::hardware_concurrency()},
            {"os", field_of("/etc/os-release", "PRETTY_NAME", '=')}}},
          {"time_utc", utc_now()}};
}

}  // namespace pickahead
