// `pickahead launch`: W ranks of a training command on this machine.
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// Data-parallel training on this machine: 2 ranks of `train manipulation` on a tiny collection; a rank
// that fails makes launch fail, naming the rank and how to resume.
TEST(CliLaunch, LaunchTrainsWithTwoRanksAndStopsWhenOneFails) {
  const auto& [dir, db, model, tiny, collected] = tiny_collection("launch", 12);
  ASSERT_EQ(collected.exit_code, 0) << collected.output;
  const std::string train = " -- train manipulation --db " + db + " --model-config " + tiny + " --epochs 2 --batch 4 --out ";
  const Result ok = run("launch -n 2" + train + model);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(model)) << ok.output;
  EXPECT_FALSE(std::filesystem::exists(model + ".checkpoint")) << "a finished run leaves no checkpoint";
  EXPECT_NE(ok.output.find("[rank 1] rank 1: done"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("launch: all 2 ranks finished"), std::string::npos) << ok.output;

  // A batch too small for 2 ranks' shards (BatchNorm needs 2 samples a shard): every rank fails.
  const Result failed = run("launch -n 2 -- train manipulation --db " + db + " --batch 2 --out " + (dir / "x.pt").string());
  EXPECT_EQ(failed.exit_code, 1) << failed.output;
  EXPECT_NE(failed.output.find("launch: rank "), std::string::npos) << failed.output;
  EXPECT_NE(failed.output.find("re-running the same command resumes"), std::string::npos) << failed.output;
  EXPECT_EQ(run("launch -n 2 -- collect --db " + db).exit_code, 2);  // only train commands
}

}  // namespace
}  // namespace pickahead::test
