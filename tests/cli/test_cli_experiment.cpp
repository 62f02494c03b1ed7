// `pickahead experiment grasp-rate-vs-step` and `experiment calibration` (src/cli/experiment.cpp).
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// The grasp-rate-over-step analysis again from saved records (no models needed): the JSON and the plot.
TEST(CliExperiment, GraspRateVsStepAnalysesSavedRecords) {
  const auto dir = temp_dir() / "fig7";
  std::filesystem::create_directories(dir);
  nlohmann::json records = nlohmann::json::array();
  for (int t = 0; t <= 4; ++t) {
    for (int k = 0; k < 10; ++k) {
      const bool predicted = t > 0;
      records.push_back({{"seed", 1}, {"step", t}, {"estimated_reward", 0.9}, {"sigma_a", 0.01 * t},
                         {"success", k >= t}, {"objects_left", 20},
                         {"sigma2_literal", predicted ? nlohmann::json(0.001 * t) : nlohmann::json(nullptr)},
                         {"sigma2_shortcut", predicted ? nlohmann::json(0.1 * t) : nlohmann::json(nullptr)},
                         {"sigma2_mc", predicted ? nlohmann::json(0.0005 * t) : nlohmann::json(nullptr)}});
    }
  }
  std::ofstream(dir / "records.json") << records.dump();
  const Result r = run("experiment grasp-rate-vs-step --records " + (dir / "records.json").string() + " --alpha 1 --json --out " +
                       dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  ASSERT_EQ(j.at("steps").size(), 5u);
  EXPECT_EQ(j["steps"][2]["attempts"], 10);
  EXPECT_NEAR(j["steps"][2]["grasp_rate"].get<double>(), 0.8, 1e-12);
  EXPECT_EQ(j.at("fit").size(), 3u);
  EXPECT_GT(j.at("t_star").get<double>(), 0.0);
  EXPECT_GT(j.at("sigma_image2").get<double>(), 0.0);
  EXPECT_EQ(j.at("sigma_forms").at("exact").at("count"), 40);
  EXPECT_TRUE(std::filesystem::exists(dir / "grasp-rate-vs-step.svg"));
  EXPECT_NE(r.output.find("reliability of psi"), std::string::npos) << r.output;
}

// The calibration of psi and sigma_a from saved records that carry psi on the true state.
TEST(CliExperiment, CalibrationAnalysesRecordsWithTheTruth) {
  const auto dir = temp_dir() / "calibration";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  nlohmann::json records = nlohmann::json::array();
  for (int t = 0; t <= 3; ++t) {
    for (int k = 0; k < 8; ++k) {
      // The error of psi grows with t, sigma_a as well but ten times smaller.
      records.push_back({{"seed", 1}, {"step", t}, {"estimated_reward", 0.9}, {"sigma_a", 0.01 * t},
                         {"success", k >= t}, {"objects_left", 20}, {"sigma2_literal", nullptr},
                         {"sigma2_shortcut", nullptr}, {"sigma2_mc", nullptr},
                         {"psi_truth", 0.9 - (k % 2 ? 0.1 : -0.1) * t}});
    }
  }
  std::ofstream(dir / "records.json") << records.dump();
  const Result r = run("experiment calibration --records " + (dir / "records.json").string() + " --json --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_EQ(j["experiment"], "calibration");
  const auto& sigma = j.at("sigma_calibration");
  EXPECT_EQ(sigma["count"], 24);
  EXPECT_NEAR(sigma["all"]["within_1sigma"].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(sigma["by_step"].size(), 4u);
  EXPECT_NEAR(sigma["by_step"][2]["rms_error"].get<double>(), 0.2, 1e-9);
  EXPECT_NE(r.output.find("sigma_a against the error of psi"), std::string::npos) << r.output;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "result.json"))["experiment"], "calibration");
  std::filesystem::remove_all(dir);
}

// Fig. 7's command resumes from OUT/partial.json: the episodes kept there are not run again, and the
// records come out as those of an uninterrupted run.
TEST(CliExperiment, GraspRateVsStepResumesFromItsPartialFile) {
  const auto dir = temp_dir() / "fig7-resume";
  std::filesystem::remove_all(dir);
  const std::string models = PICKAHEAD_MODELS_DIR;
  const std::string command = "experiment grasp-rate-vs-step --model " + models + "/manipulation.pt --transition " + models +
                              "/transition-bicycle.pt --count 8 --episodes 2 --grasps 2 --max-horizon 2 --samples 4 "
                              "--no-sigma-forms --seed 7 --out ";
  const Result whole = run(command + (dir / "whole").string());
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "whole" / "partial.json"));  // gone once finished
  const auto records = nlohmann::json::parse(std::ifstream(dir / "whole" / "records.json"));
  // As if stopped after the first episode: its records, and a marker value to see they were kept.
  nlohmann::json first = nlohmann::json::array();
  for (const auto& r : records) {
    if (r["seed"] == 7) first.push_back(r);
  }
  ASSERT_FALSE(first.empty());
  ASSERT_LT(first.size(), records.size());
  first[0]["estimated_reward"] = 0.123;  // kept, not run again
  nlohmann::json expected = records;
  expected[0]["estimated_reward"] = 0.123;
  std::filesystem::create_directories(dir / "resumed");
  const nlohmann::json key = {{"seed", 7}, {"episodes", 2}, {"grasps", 2}, {"max_actions", 60}, {"objects", "mixed"},
                              {"count", 8}, {"model", models + "/manipulation.pt"},
                              {"transition", models + "/transition-bicycle.pt"}, {"alpha", 1.0}, {"samples", 4},
                              {"horizons", {1, 2}}, {"sigma_forms", false}, {"truth", false}, {"policy_config", ""}};
  const nlohmann::json episode0 = {{"actions", 0}, {"images", 0}, {"shifts", 0}, {"physics_resets", 0}, {"records", first}};
  std::ofstream(dir / "resumed" / "partial.json") << nlohmann::json{{"settings", key}, {"items", {{"0", episode0}}}}.dump();
  const Result resumed = run(command + (dir / "resumed").string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resuming after 1 of 2 episodes"), std::string::npos) << resumed.output;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "resumed" / "records.json")), expected);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
