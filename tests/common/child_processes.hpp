#pragma once
// Child processes of the tests that kill a command half way, and waits on what they do. A test waits for
// an observable event (a file, a row count, a published model, a byte on a pipe), never for a time that
// assumes the machine's speed: the deadlines here only turn a hang into a failure, and are far beyond
// what any run needs on a loaded machine.

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>

namespace pickahead::test {

// How long a test waits for an event before it calls it a hang.
inline constexpr double hang_guard_s = 300.0;

// `command` in /bin/sh, exec'd so that the pid is the command's own (a signal goes to it).
inline pid_t start_shell(const std::string& command) {
  const pid_t child = fork();
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return child;
}

// Polls `condition` until it holds (true) or `guard_s` has passed (false).
inline bool wait_until(const std::function<bool()>& condition, double guard_s = hang_guard_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(guard_s);
  for (;;) {
    if (condition()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// The child's exit status (128 + the signal when a signal ended it), or -1 when it has not ended within
// `guard_s` (a hang: it is killed then).
inline int wait_for_exit(pid_t child, double guard_s = hang_guard_s) {
  int status = 0;
  if (wait_until([&] { return waitpid(child, &status, WNOHANG) == child; }, guard_s)) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  kill(child, SIGKILL);
  waitpid(child, &status, 0);
  return -1;
}

}  // namespace pickahead::test
