#include "subprocess.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <stdexcept>

extern char** environ;

namespace pickahead::cli {

std::filesystem::path own_executable() { return std::filesystem::read_symlink("/proc/self/exe"); }

namespace {

struct SpawnInput {
  std::vector<std::string> argv_strings, env_strings;
  std::vector<char*> argv, envp;
  std::string command_line;
};

// argv and the environment of this process with `environment` set on top.
void prepare(SpawnInput& in, const std::filesystem::path& program, const std::vector<std::string>& arguments,
             const std::vector<std::pair<std::string, std::string>>& environment) {
  in.command_line = program.string();
  for (const std::string& a : arguments) in.command_line += " " + a;
  in.argv_strings = {program.string()};
  in.argv_strings.insert(in.argv_strings.end(), arguments.begin(), arguments.end());
  for (std::string& a : in.argv_strings) in.argv.push_back(a.data());
  in.argv.push_back(nullptr);

  std::map<std::string, std::string> variables;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const auto at = entry.find('=');
    if (at != std::string::npos) variables[entry.substr(0, at)] = entry.substr(at + 1);
  }
  for (const auto& [name, value] : environment) variables[name] = value;
  for (const auto& [name, value] : variables) in.env_strings.push_back(name + "=" + value);
  for (std::string& e : in.env_strings) in.envp.push_back(e.data());
  in.envp.push_back(nullptr);
}

}  // namespace

pid_t start_child(const std::filesystem::path& program, const std::vector<std::string>& arguments,
                  const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file,
                  const std::vector<std::pair<std::string, std::string>>& environment) {
  SpawnInput in;
  prepare(in, program, arguments, environment);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, program.c_str(), &actions, nullptr, in.argv.data(), in.envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) throw std::runtime_error("cannot start " + in.command_line + ": " + std::strerror(error));
  return pid;
}

PipedChild start_piped_child(const std::filesystem::path& program, const std::vector<std::string>& arguments,
                             const std::vector<std::pair<std::string, std::string>>& environment) {
  SpawnInput in;
  prepare(in, program, arguments, environment);
  int out[2], err[2];
  if (pipe2(out, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (pipe2(err, O_CLOEXEC) != 0) {
    close(out[0]);
    close(out[1]);
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);  // dup2 clears close-on-exec
  posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, program.c_str(), &actions, nullptr, in.argv.data(), in.envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  close(err[1]);
  if (error != 0) {
    close(out[0]);
    close(err[0]);
    throw std::runtime_error("cannot start " + in.command_line + ": " + std::strerror(error));
  }
  fcntl(out[0], F_SETFL, fcntl(out[0], F_GETFL) | O_NONBLOCK);
  fcntl(err[0], F_SETFL, fcntl(err[0], F_GETFL) | O_NONBLOCK);
  return {pid, out[0], err[0]};
}

std::pair<pid_t, int> wait_for_child() {
  int status = 0;
  pid_t pid = 0;
  do {
    pid = waitpid(-1, &status, 0);
  } while (pid < 0 && errno == EINTR);
  if (pid < 0) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1;
  return {pid, code};
}

}  // namespace pickahead::cli
