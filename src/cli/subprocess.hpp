#pragma once
// Running pickahead itself as a child process: experiments that consist of many `run`s start them two at
// a time on the 2 cores, each with its own log, so that one row's failure or a stop loses only that row.

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace pickahead::cli {

// This executable (/proc/self/exe).
std::filesystem::path own_executable();

// Starts `program` with `arguments`, stdout into `stdout_file` and stderr into `stderr_file` (both
// truncated), the environment of this process with `environment` set on top. Throws std::runtime_error
// with the command line when the child cannot be started.
pid_t start_child(const std::filesystem::path& program, const std::vector<std::string>& arguments,
                  const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file,
                  const std::vector<std::pair<std::string, std::string>>& environment = {});

// A child whose stdout and stderr come back through pipes (read ends, non-blocking, close-on-exec).
struct PipedChild {
  pid_t pid = -1;
  int stdout_fd = -1;
  int stderr_fd = -1;
};
// Like start_child, with the output into pipes instead of files.
PipedChild start_piped_child(const std::filesystem::path& program, const std::vector<std::string>& arguments,
                             const std::vector<std::pair<std::string, std::string>>& environment = {});

// Waits for any child; returns its pid and exit code (128 + signal when it was killed).
std::pair<pid_t, int> wait_for_child();

}  // namespace pickahead::cli
