// pickahead launch -n W [--port P] -- train ...: a data-parallel training with W ranks on this machine
// (docs/distributed-training.md). Starts W children of this executable with --world-size, --rank and
// --store tcp://127.0.0.1:PORT added, forwards their output line by line with a "[rank R] " prefix
// (rank 0's stdout, the result, unprefixed), and when one rank fails stops the others.

#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "pickahead/core/config.hpp"
#include "subprocess.hpp"

namespace pickahead::cli {

namespace {

struct LaunchOptions {
  int processes = 2;
  int port = 0;  // 0: a free port
  double stop_grace_s = 10.0;
  std::vector<std::string> command;
};

// A port nobody listens on now (bound to port 0 and released; rank 0 binds it a moment later).
int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    close(fd);
    throw std::runtime_error(std::string("no free port: ") + std::strerror(errno));
  }
  close(fd);
  return ntohs(address.sin_port);
}

// One output stream of a rank, forwarded a whole line at a time so that the ranks' lines do not mix.
struct Stream {
  int fd = -1;
  FILE* to = nullptr;
  std::string prefix, pending;

  void forward(const char* data, std::size_t size) {
    pending.append(data, size);
    std::size_t start = 0;
    for (std::size_t end; (end = pending.find('\n', start)) != std::string::npos; start = end + 1) {
      std::fprintf(to, "%s%.*s\n", prefix.c_str(), static_cast<int>(end - start), pending.data() + start);
    }
    pending.erase(0, start);
    std::fflush(to);
  }
  // Reads what is there; false at end of file.
  bool drain() {
    char buffer[8192];
    while (true) {
      const ssize_t n = read(fd, buffer, sizeof(buffer));
      if (n > 0) {
        forward(buffer, static_cast<std::size_t>(n));
      } else if (n == 0) {
        if (!pending.empty()) forward("\n", 1);
        close(fd);
        fd = -1;
        return false;
      } else {
        return errno == EAGAIN || errno == EINTR;
      }
    }
  }
};

struct Rank {
  int rank = 0;
  pid_t pid = -1;
  bool running = true;
  bool stopped = false;  // by launch, after another rank failed
  int exit_code = 0;
  Stream out, err;
};

std::string describe(int code) {
  if (code > 128) return "was killed by signal " + std::to_string(code - 128) + " (" + strsignal(code - 128) + ")";
  return "exited with code " + std::to_string(code);
}

int launch_command(const LaunchOptions& o) {
  if (o.command.empty() || o.command.front() != "train") {
    throw ConfigError("launch: the command after -- must be `train manipulation ...` or `train transition ...`, not `" +
                      (o.command.empty() ? std::string() : o.command.front()) + "`");
  }
  for (const std::string& argument : o.command) {
    if (argument == "--world-size" || argument == "--rank" || argument == "--store") {
      throw ConfigError("launch: " + argument + " is set by launch; leave it out of the command");
    }
  }
  const int port = o.port != 0 ? o.port : free_port();
  const std::string store = "tcp://127.0.0.1:" + std::to_string(port);
  // The ranks share this machine's cores: more LibTorch threads than cores make the OpenMP threads spin
  // against each other at every barrier (torch_runtime.hpp: 10-20x slower), so each rank gets cores / W.
  std::vector<std::pair<std::string, std::string>> environment;
  const char* threads_set = std::getenv("PICKAHEAD_TORCH_THREADS");
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::string threads = threads_set != nullptr ? threads_set : std::to_string(std::max(1, cores / o.processes));
  environment.emplace_back("PICKAHEAD_TORCH_THREADS", threads);
  std::string shown;
  for (const std::string& a : o.command) shown += " " + a;
  std::fprintf(stderr, "launch: %d ranks of `pickahead%s`, store %s, %s LibTorch threads each\n", o.processes,
               shown.c_str(), store.c_str(), threads.c_str());

  std::vector<std::unique_ptr<Rank>> ranks;
  for (int r = 0; r < o.processes; ++r) {
    std::vector<std::string> arguments = o.command;
    for (const std::string& a : {std::string("--world-size"), std::to_string(o.processes), std::string("--rank"),
                                 std::to_string(r), std::string("--store"), store}) {
      arguments.push_back(a);
    }
    auto rank = std::make_unique<Rank>();
    rank->rank = r;
    const PipedChild child = start_piped_child(own_executable(), arguments, environment);
    rank->pid = child.pid;
    const std::string prefix = "[rank " + std::to_string(r) + "] ";
    rank->out = {child.stdout_fd, stdout, r == 0 ? std::string() : prefix, {}};
    rank->err = {child.stderr_fd, stderr, prefix, {}};
    ranks.push_back(std::move(rank));
  }

  const Rank* first_failure = nullptr;
  auto stop_deadline = std::chrono::steady_clock::time_point::max();
  bool killed = false;
  while (std::any_of(ranks.begin(), ranks.end(), [](const auto& r) { return r->running || r->out.fd >= 0 || r->err.fd >= 0; })) {
    std::vector<pollfd> fds;
    std::vector<Stream*> streams;
    for (auto& r : ranks) {
      for (Stream* s : {&r->out, &r->err}) {
        if (s->fd >= 0) {
          fds.push_back({s->fd, POLLIN, 0});
          streams.push_back(s);
        }
      }
    }
    if (!fds.empty()) {
      poll(fds.data(), fds.size(), 50);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].revents != 0) streams[i]->drain();
    }
    for (auto& r : ranks) {
      if (!r->running) continue;
      int status = 0;
      if (waitpid(r->pid, &status, WNOHANG) != r->pid) continue;
      r->running = false;
      r->exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1;
      if (r->exit_code != 0 && first_failure == nullptr) {
        first_failure = r.get();
        // The others would wait for the dead rank in their next collective until the timeout.
        for (auto& other : ranks) {
          if (other->running) {
            kill(other->pid, SIGTERM);
            other->stopped = true;
          }
        }
        stop_deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                std::chrono::duration<double>(o.stop_grace_s));
      }
    }
    if (!killed && std::chrono::steady_clock::now() > stop_deadline) {
      for (auto& r : ranks) {
        if (r->running) kill(r->pid, SIGKILL);
      }
      killed = true;
    }
  }

  if (first_failure == nullptr) {
    std::fprintf(stderr, "launch: all %d ranks finished\n", o.processes);
    return 0;
  }
  std::fprintf(stderr, "launch: rank %d %s; stopped the other ranks", first_failure->rank,
               describe(first_failure->exit_code).c_str());
  for (const auto& r : ranks) {
    if (r.get() != first_failure && r->exit_code != 0 && !r->stopped) {
      std::fprintf(stderr, "; rank %d %s too", r->rank, describe(r->exit_code).c_str());
    }
  }
  std::fprintf(stderr,
               ".\nlaunch: re-running the same command resumes from the last checkpoint (the training's OUT.checkpoint, "
               "written by rank 0).\n");
  return 1;
}

}  // namespace

void add_launch_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<LaunchOptions>();
  auto* cmd = app.add_subcommand("launch", "data-parallel training: W ranks of `train ...` on this machine");
  cmd->add_option("-n,--processes", o->processes, "ranks (processes) to start")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--port", o->port, "port of rank 0's store on 127.0.0.1 (0: a free one)")
      ->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--stop-grace", o->stop_grace_s, "seconds the other ranks get to stop (SIGTERM) before SIGKILL")
      ->check(CLI::Range(0.0, 3600.0))->capture_default_str();
  cmd->add_option("command", o->command, "after --: the train command, e.g. -- train manipulation --db D --out M")
      ->required();
  commands.push_back({cmd, [o](const Invocation&) { return launch_command(*o); }});
}

}  // namespace pickahead::cli
