// `pickahead run`: the Box and Blocks loop with the baseline and learned policies, prediction and planners.
#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

TEST(CliRun, RunPrintsOneJsonObjectLastAndIsReproducible) {
  const std::string arguments = "run --policy heuristic --objects blocks --count 6 --seed 3 --duration 40 --json";
  const Result first = run(arguments);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  auto json = nlohmann::json::parse(last_line(first.output));
  for (const char* key : {"policy", "objects", "count", "seed", "picks", "grasp_attempts", "grasp_rate", "shifts",
                          "images", "robot_time_s", "pph", "wall_time_s"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_EQ(json["policy"], "heuristic");
  EXPECT_EQ(json["count"], 6);
  EXPECT_GT(json["grasp_attempts"].get<int>(), 0);
  EXPECT_LE(json["robot_time_s"].get<double>(), 40.0);

  auto second = nlohmann::json::parse(last_line(run(arguments).output));
  json.erase("wall_time_s");
  second.erase("wall_time_s");
  EXPECT_EQ(json, second);
}

// The learned `multiple` policy (shipped M) in the simulation: it grasps, and the episode's bookkeeping
// holds (robot time from the time model, picks at most the objects there are).
TEST(CliRun, MultipleActsInTheSimulation) {
  const Result r = run(std::string("run --policy multiple --model ") + PICKAHEAD_MODELS_DIR +
                       "/manipulation.pt --objects blocks --count 8 --duration 40 --seed 3 --no-sensor-model --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_EQ(j["policy"], "multiple");
  EXPECT_GT(j["grasp_attempts"].get<int>(), 0);
  EXPECT_GT(j["grasp_successes"].get<int>(), 0) << r.output;
  EXPECT_LE(j["picks"].get<int>() + j["objects_lost"].get<int>(), 8);
  EXPECT_LE(j["robot_time_s"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["robot_time_s"].get<double>(),
                   2.5 * j["images"].get<int>() + 6.5 * j["grasp_attempts"].get<int>() + 4.0 * j["shifts"].get<int>());
}

// Picking without looking with the shipped M and T: fewer images than grasps, the prediction fields in
// the JSON line, and the same episode again from the same seed.
TEST(CliRun, RunWithPredictionGraspsWithoutLookingEveryTime) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const std::string command = "run --policy single --model " + models + "/manipulation.pt --transition " + models +
                              "/transition-bicycle.pt --prediction-config " + models +
                              "/prediction.json --objects blocks --count 10 --duration 30 --seed 2 "
                              "--no-sensor-model --horizon 3 --json";
  const Result r = run(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  const int attempts = j["grasp_attempts"].get<int>(), images = j["images"].get<int>();
  EXPECT_GT(attempts, 0) << r.output;
  EXPECT_LT(images, attempts) << r.output;
  EXPECT_GT(j["blind_grasps"].get<int>(), 0);
  EXPECT_EQ(j["prediction"]["horizon"], 3);
  const auto& by_step = j["grasp_rate_by_step"];
  ASSERT_TRUE(by_step.is_array());
  EXPECT_GE(by_step.size(), 2u);
  EXPECT_LE(by_step.size(), 4u) << "the horizon allows t = 0 to 3 only";
  int sum = 0;
  for (const auto& n : j["grasp_attempts_by_step"]) sum += n.get<int>();
  EXPECT_EQ(sum, attempts);
  EXPECT_EQ(sum - j["grasp_attempts_by_step"][0].get<int>(), j["blind_grasps"].get<int>());
  EXPECT_DOUBLE_EQ(j["robot_time_s"].get<double>(), 2.5 * images + 6.5 * attempts + 4.0 * j["shifts"].get<int>());
  auto again = nlohmann::json::parse(last_line(run(command).output));
  auto first = j;
  again.erase("wall_time_s");
  first.erase("wall_time_s");
  EXPECT_EQ(again, first) << "not reproducible from the seed";
}

TEST(CliRun, RunWithThePphPlanner) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const Result r = run("run --policy single --model " + models + "/manipulation.pt --transition " + models +
                       "/transition-bicycle.pt --prediction-config " + models +
                       "/prediction.json --planner pph --depth 2 --branching 2 --objects blocks --count 6 --duration 25 "
                       "--seed 2 --no-sensor-model --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_EQ(j["planner"]["objective"], "pph");
  EXPECT_GT(j["planner"]["plans"].get<int>(), 0);
  EXPECT_GT(j["grasp_attempts"].get<int>(), 0);
  EXPECT_NE(j["policy"].get<std::string>().find("planned"), std::string::npos);
  EXPECT_EQ(run("run --policy heuristic --planner pph --objects blocks --count 6 --duration 25").exit_code, 2)
      << "a planner needs a learned policy";
}

// Without --transition the loop takes an image after every action and the planner's T is the prediction
// config's (it once came out as an empty file name).
TEST(CliRun, RunWithThePlannerAndNoPredictionUsesTheConfigsTransitionModel) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const Result r = run("run --policy single --model " + models + "/manipulation.pt --prediction-config " + models +
                       "/prediction.json --planner fewest-actions --depth 1 --branching 2 --objects blocks --count 6 "
                       "--duration 15 --seed 3 --no-sensor-model --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_GT(j["planner"]["plans"].get<int>(), 0);
  EXPECT_EQ(j["blind_grasps"], 0) << "no prediction between images";
}

TEST(CliRun, RunWithABaselinePredictorNeedsAHorizon) {
  const std::string base = std::string("run --policy single --model ") + PICKAHEAD_MODELS_DIR +
                           "/manipulation.pt --objects blocks --count 6 --duration 30 --seed 4 --no-sensor-model ";
  const Result without = run(base + "--transition removed");
  EXPECT_NE(without.exit_code, 0);
  EXPECT_NE(without.output.find("horizon"), std::string::npos) << without.output;
  const auto dir = temp_dir() / "diagnose";
  const Result with = run(base + "--transition removed --horizon 2 --diagnose " + dir.string() + " --json");
  ASSERT_EQ(with.exit_code, 0) << with.output;
  const auto j = nlohmann::json::parse(last_line(with.output));
  EXPECT_EQ(j["prediction"]["transition"], "removed");
  EXPECT_LT(j["images"].get<int>(), j["grasp_attempts"].get<int>()) << with.output;
  // Every blind grasp judged against the truth, failures pictured.
  std::ifstream file(dir / "blind-grasps.json");
  ASSERT_TRUE(file) << with.output;
  const auto diagnoses = nlohmann::json::parse(file);
  ASSERT_EQ(diagnoses.size(), 1u);
  EXPECT_EQ(diagnoses[0]["blind_grasps"], j["blind_grasps"]);
  int failures = 0;
  for (const auto& g : diagnoses[0]["grasps"]) {
    EXPECT_GE(g["t"].get<int>(), 1);
    EXPECT_LE(g["t"].get<int>(), 2);
    failures += g["success"].get<bool>() ? 0 : 1;
  }
  EXPECT_EQ(diagnoses[0]["failures"].get<int>(), failures);
  EXPECT_EQ(std::filesystem::exists(dir / "blind-failures-4.png"), failures > 0);
  const Result baseline = run("run --policy heuristic --objects blocks --count 6 --duration 30 --transition removed "
                               "--horizon 2 --diagnose " + dir.string());
  EXPECT_NE(baseline.exit_code, 0);
  EXPECT_NE(baseline.output.find("needs a learned policy"), std::string::npos) << baseline.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
