// `pickahead train`: data-parallel training whose rank is killed, resumed from its checkpoint.
#include <signal.h>
#include <unistd.h>

#include <cstdint>
#include <random>

#include "child_processes.hpp"
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// A rank killed with SIGKILL half way: the other rank stops with an error instead of waiting forever,
// and the same training started again (here through launch) resumes from rank 0's checkpoint.
TEST(CliTrain, TrainingWithAKilledRankResumesFromTheCheckpoint) {
  const auto& [dir, db, model, tiny, collected] = tiny_collection("killed_rank", 16);
  ASSERT_EQ(collected.exit_code, 0) << collected.output;
  const auto train = [&](int epochs) {
    return "train manipulation --db " + db + " --model-config " + tiny + " --epochs " + std::to_string(epochs) +
           " --patience 150 --batch 4 --out " + model;
  };
  std::mt19937 pick(static_cast<std::uint32_t>(::getpid()));
  const std::string store = "tcp://127.0.0.1:" + std::to_string(20000 + pick() % 40000);
  // The killed ranks are given more epochs than they could reach (the epochs are not part of a
  // checkpoint's identity): they are still training when rank 1 is killed, whatever the speed.
  const auto start_rank = [&](int rank) {
    return start_shell(std::string(PICKAHEAD_EXECUTABLE) + " " + train(100000) + " --world-size 2 --rank " +
                       std::to_string(rank) + " --store " + store + " > " +
                       (dir / ("rank" + std::to_string(rank) + ".log")).string() + " 2>&1");
  };
  const pid_t rank0 = start_rank(0);
  const pid_t rank1 = start_rank(1);
  // Once rank 0 has written a checkpoint, kill rank 1.
  const bool checkpointed = wait_until([&] { return std::filesystem::exists(model + ".checkpoint"); });
  ASSERT_EQ(kill(rank1, SIGKILL), 0);
  ASSERT_EQ(wait_for_exit(rank1), 128 + SIGKILL);
  if (!checkpointed) kill(rank0, SIGKILL);
  ASSERT_TRUE(checkpointed) << "rank 0 wrote no checkpoint within " << hang_guard_s << " s";
  // The surviving rank notices the dead peer in its next collective and fails, at the latest when that
  // collective times out (data_parallel.timeout_s, 600 s by default): only a hang goes beyond.
  const int rank0_status = wait_for_exit(rank0, 600.0 + hang_guard_s);
  EXPECT_NE(rank0_status, -1) << "rank 0 still waits for its dead peer: a hang";
  EXPECT_TRUE(rank0_status > 0 && rank0_status < 128) << "rank 0 finished without its peer (status " << rank0_status
                                                       << ")";
  EXPECT_FALSE(std::filesystem::exists(model)) << "no model from a broken run";
  const Result resumed = run("launch -n 2 -- " + train(150));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed from " + model + ".checkpoint"), std::string::npos) << resumed.output;
  EXPECT_TRUE(std::filesystem::exists(model));
  EXPECT_FALSE(std::filesystem::exists(model + ".checkpoint"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
