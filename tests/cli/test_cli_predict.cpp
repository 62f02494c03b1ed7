// `pickahead experiment generalisation` (src/cli/predict.cpp).
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// Objects never seen with the shipped models at toy sizes: the grasp rate, a sequence's picture and the
// figures by step in result.json, which the report shows.
TEST(CliPredict, GeneralisationWritesGraspRateAndSequences) {
  const auto dir = temp_dir() / "generalisation";
  std::filesystem::remove_all(dir);
  const std::string models = PICKAHEAD_MODELS_DIR;
  const Result r = run("experiment generalisation --model " + models + "/manipulation.pt --transition " + models +
                       "/transition-bicycle.pt --count 6 --episodes 1 --grasps 2 --sequences 1 --steps 2 --seed 5 "
                       "--json --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_EQ(j["experiment"], "generalisation");
  EXPECT_EQ(j["objects"], "novel");
  EXPECT_GT(j["attempts"].get<int>(), 0);
  ASSERT_EQ(j.at("by_step").size(), 2u);
  EXPECT_GT(j["by_step"][0]["l1_mm_predicted"].get<double>(), 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "sequence-5.png"));
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "result.json"))["experiment"], "generalisation");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
