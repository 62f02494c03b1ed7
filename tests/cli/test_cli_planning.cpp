// `pickahead plan` and `pickahead experiment planning` (src/cli/planning.cpp).
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// One plan on row3 with the shipped models: its picture, its JSON, and the simulation back as it was (the
// true images after the path came from a saved copy).
TEST(CliPlanning, PlanWritesThePathAsPicturesAndJson) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const auto dir = temp_dir() / "plan";
  const std::string command = "plan --objects row3 --seed 3 --depth 2 --branching 2 --model " + models +
                              "/manipulation.pt --prediction-config " + models + "/prediction.json --out " +
                              dir.string() + " --json";
  const Result r = run(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_GE(j["nodes"].get<int>(), 1);
  EXPECT_LE(j["nodes"].get<int>(), 1 + 2 + 4);
  EXPECT_EQ(j["config"]["depth"], 2);
  EXPECT_EQ(j["model"], "transition");
  ASSERT_FALSE(j["best_path"].empty()) << r.output;
  EXPECT_EQ(j["true_rewards"].size(), j["best_path"].size());
  EXPECT_EQ(j["l1_mm_predicted_vs_true"].size(), j["best_path"].size() + 1);
  EXPECT_TRUE(std::filesystem::exists(dir / "plan.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plan.json"));
  EXPECT_EQ(run(command + " --candidates 1").exit_code, 2) << "fewer candidates than branching is refused";
}

// The planning experiment's JSON has the fields for every variant, from two short episodes each.
TEST(CliPlanning, PlanningExperimentReportsEveryVariant) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const Result r = run("experiment planning --scene row3 --seed 5 --episodes 1 --episodes-simulator 1 --depth 1 "
                       "--branching 2 --simulator-depth 1 --simulator-branching 2 --max-actions 4 --model " + models +
                       "/manipulation.pt --prediction-config " + models + "/prediction.json --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  for (const char* variant : {"greedy", "planned", "simulator"}) {
    ASSERT_TRUE(j.contains(variant)) << variant << "\n" << r.output;
    for (const char* field : {"mean_actions", "mean_actions_stderr", "success_rate", "episodes", "plan_time_s"}) {
      EXPECT_TRUE(j[variant].contains(field)) << variant << " " << field;
    }
    EXPECT_EQ(j[variant]["episodes"], 1);
    const auto& run_json = j[variant]["runs"][0];
    EXPECT_LE(run_json["actions"].get<int>(), 4);
    EXPECT_EQ(run_json["sequence"].size(), run_json["actions"].get<std::size_t>());
  }
}

// The planning experiment resumes from OUT/partial.json: a finished episode kept there is not run again.
TEST(CliPlanning, PlanningExperimentResumesFromItsPartialFile) {
  const auto dir = temp_dir() / "planning-resume";
  std::filesystem::remove_all(dir);
  const std::string models = PICKAHEAD_MODELS_DIR;
  const std::string command = "experiment planning --scene row3 --seed 5 --episodes 2 --variants greedy --max-actions 4 "
                              "--model " + models + "/manipulation.pt --prediction-config " + models +
                              "/prediction.json --json --out " + dir.string();
  const Result whole = run(command);
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "partial.json"));  // gone once finished
  const auto result = nlohmann::json::parse(last_line(whole.output));
  // A checkpoint as if stopped after the first episode (the key: the settings as result.json has them),
  // with a marker in the episode to see that it is kept.
  nlohmann::json key;
  for (const char* field : {"objects", "count", "seed", "model", "max_actions", "planner", "simulator_planner",
                            "prediction", "predict_between_images"}) {
    key[field] = result.at(field);
  }
  nlohmann::json episode = result["greedy"]["runs"][0];
  ASSERT_EQ(episode["seed"], 5);
  episode["decisions"] = 1234;
  std::ofstream(dir / "partial.json") << nlohmann::json{{"settings", key}, {"items", {{"greedy/5", episode}}}}.dump();
  const Result resumed = run(command);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming with 1 finished episodes"), std::string::npos) << resumed.output;
  const auto again = nlohmann::json::parse(last_line(resumed.output));
  EXPECT_EQ(again["greedy"]["runs"][0]["decisions"], 1234);
  // The other episode ran as before (but for its wall time).
  nlohmann::json second = again["greedy"]["runs"][1], before = result["greedy"]["runs"][1];
  second.erase("plan_time_s");
  before.erase("plan_time_s");
  EXPECT_EQ(second, before);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
