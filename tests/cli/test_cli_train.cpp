// `pickahead train`: data-parallel training whose rank is killed, resumed from its checkpoint.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <random>
#include <thread>

#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// A rank killed with SIGKILL half way: the other rank stops with an error instead of waiting forever,
// and the same training started again (here through launch) resumes from rank 0's checkpoint.
TEST(CliTrain, TrainingWithAKilledRankResumesFromTheCheckpoint) {
  const auto& [dir, db, model, tiny, collected] = tiny_collection("killed_rank", 16);
  ASSERT_EQ(collected.exit_code, 0) << collected.output;
  const std::string train = "train manipulation --db " + db + " --model-config " + tiny +
                            " --epochs 150 --patience 150 --batch 4 --out " + model;
  std::mt19937 pick(static_cast<std::uint32_t>(::getpid()));
  const std::string store = "tcp://127.0.0.1:" + std::to_string(20000 + pick() % 40000);
  const auto start_rank = [&](int rank) {
    const pid_t child = fork();
    if (child == 0) {
      const std::string command = std::string("exec ") + PICKAHEAD_EXECUTABLE + " " + train + " --world-size 2 --rank " +
                                  std::to_string(rank) + " --store " + store + " > " +
                                  (dir / ("rank" + std::to_string(rank) + ".log")).string() + " 2>&1";
      execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    return child;
  };
  const pid_t rank0 = start_rank(0);
  const pid_t rank1 = start_rank(1);
  // Once rank 0 has written a checkpoint, kill rank 1.
  for (int i = 0; i < 600 && !std::filesystem::exists(model + ".checkpoint"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(std::filesystem::exists(model + ".checkpoint")) << "rank 0 wrote no checkpoint";
  ASSERT_EQ(kill(rank1, SIGKILL), 0);
  int status = 0;
  waitpid(rank1, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  // The surviving rank notices the dead peer in its next collective and fails (well within the timeout).
  const auto killed_at = std::chrono::steady_clock::now();
  ASSERT_EQ(waitpid(rank0, &status, 0), rank0);
  const double noticed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << "rank 0 finished without its peer";
  EXPECT_LT(noticed_s, 60.0);
  EXPECT_FALSE(std::filesystem::exists(model)) << "no model from a broken run";
  const Result resumed = run("launch -n 2 -- " + train);
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from " + model + ".checkpoint"), std::string::npos) << resumed.output;
  EXPECT_TRUE(std::filesystem::exists(model));
  EXPECT_FALSE(std::filesystem::exists(model + ".checkpoint"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
