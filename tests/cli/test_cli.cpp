// Runs the real `pickahead` executable as a user would.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "pickahead/image/png_io.hpp"

namespace {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Result run(const std::string& arguments) {
  const std::string command = std::string(PICKAHEAD_EXECUTABLE) + " " + arguments + " 2>&1";
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) r.output += buffer.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string last_line(const std::string& text) {
  std::string s = text;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s.substr(s.find_last_of('\n') + 1);
}

std::filesystem::path temp_dir() {
  auto dir = std::filesystem::temp_directory_path() / ("pickahead_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "render ", "run ", "collect ", "train manipulation ", "train transition ", "dataset info ",
                          "dataset curve ", "dataset export ", "eval grasp-rate ", "eval transition ", "predict ",
                          "experiment grasp-rate-vs-step ", "experiment planning ", "experiment box-and-blocks ", "experiment transition ", "experiment generalisation ",
                          "experiment calibration ", "experiment timing ",
                          "plan ", "report "}) {
    const Result r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.exit_code, 0) << sub << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
  }
  // The policies --help offers are the registry's.
  const Result run_help = run("run --help");
  for (const char* name : {"random", "heuristic", "single", "multiple"}) {
    EXPECT_NE(run_help.output.find(name), std::string::npos) << name << "\n" << run_help.output;
  }
}

// Data-parallel training on this machine: 2 ranks of `train manipulation` on a tiny collection; a rank
// that fails makes launch fail, naming the rank and how to resume.
TEST(Cli, LaunchTrainsWithTwoRanksAndStopsWhenOneFails) {
  const auto dir = temp_dir() / "launch";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "tiny.db").string(), model = (dir / "m.pt").string();
  const std::string tiny = std::string(PICKAHEAD_CONFIGS_DIR) + "/tiny-manipulation.json";
  ASSERT_EQ(run("collect --db " + db + " --actions 12 --retrain-every 10000000 --rotations 2 --epochs 1 "
                "--steps-per-epoch 1 --seed 1 --model-config " + tiny).exit_code, 0);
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

// A rank killed with SIGKILL half way: the other rank stops with an error instead of waiting forever,
// and the same training started again (here through launch) resumes from rank 0's checkpoint.
TEST(Cli, TrainingWithAKilledRankResumesFromTheCheckpoint) {
  const auto dir = temp_dir() / "killed_rank";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "tiny.db").string(), model = (dir / "m.pt").string();
  const std::string tiny = std::string(PICKAHEAD_CONFIGS_DIR) + "/tiny-manipulation.json";
  ASSERT_EQ(run("collect --db " + db + " --actions 16 --retrain-every 10000000 --rotations 2 --epochs 1 "
                "--steps-per-epoch 1 --seed 1 --model-config " + tiny).exit_code, 0);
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

// A PostgreSQL dataset that cannot be reached: exit 1, the URI named without its password.
TEST(Cli, UnreachableDatasetServerIsAnErrorWithoutThePassword) {
  const Result r = run("dataset info postgresql://robot:s3cret@127.0.0.1:1/bins?connect_timeout=2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("postgresql://robot@127.0.0.1:1/bins"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("s3cret"), std::string::npos) << r.output;
  // A SQLite path that does not exist is still refused by the argument check.
  EXPECT_EQ(run("dataset info /no/such/dataset.db").exit_code, 2);
}

TEST(Cli, BadArgumentsExitTwoNamingTheArgument) {
  const std::pair<const char*, const char*> cases[] = {
      {"run --objects bananas", "--objects"},
      {"run --count -3", "--count"},
      {"run --policy greedy", "--policy"},
      {"run --duration abc", "--duration"},
      {"render --objects blocks", "--out"},
      {"", "subcommand"},
      // Options that stand for config fields take their ranges from the config's schema.
      {"train manipulation --db /etc/hostname --out /dev/null --batch 1", "--batch"},
      {"collect --db /dev/null --rotations 0", "--rotations"},
      {"eval grasp-rate --policy greedy", "--policy"},
  };
  for (const auto& [arguments, named] : cases) {
    const Result r = run(arguments);
    EXPECT_EQ(r.exit_code, 2) << arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << arguments << "\n" << r.output;
  }
}

TEST(Cli, BadConfigFileNamesTheField) {
  const auto path = temp_dir() / "bad.json";
  std::ofstream(path) << R"({"camera": {"pixel_densty": 500}})";
  const Result r = run("render --count 1 --out /dev/null --config " + path.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("camera.pixel_densty"), std::string::npos) << r.output;

  // Learned-policy settings: named before the model file is even read.
  const auto policy = temp_dir() / "policy.json";
  std::ofstream(policy) << R"({"failed_grasp_radius_m": -1})";
  const Result p = run("eval grasp-rate --policy single --model " + policy.string() + " --policy-config " + policy.string());
  EXPECT_EQ(p.exit_code, 2) << p.output;
  EXPECT_NE(p.output.find("failed_grasp_radius_m"), std::string::npos) << p.output;
  const Result baseline = run("run --policy heuristic --policy-config " + policy.string());
  EXPECT_EQ(baseline.exit_code, 2) << baseline.output;
  EXPECT_NE(baseline.output.find("--policy-config"), std::string::npos) << baseline.output;
}

TEST(Cli, RunPrintsOneJsonObjectLastAndIsReproducible) {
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

TEST(Cli, GraspRateFailuresArePicturedAndListed) {
  const auto dir = temp_dir() / "failures";
  const Result r = run("eval grasp-rate --policy random --objects blocks --count 4 --grasps 2 --episodes 1 --seed 3 "
                       "--no-sensor-model --json --failures " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(last_line(r.output));
  const int failed = summary["attempts"].get<int>() - summary["successes"].get<int>();
  ASSERT_GT(failed, 0) << "random grasps on 4 blocks should fail some of the time";
  std::ifstream list_file(dir / "failures.json");
  const auto list = nlohmann::json::parse(list_file);
  ASSERT_EQ(static_cast<int>(list.size()), failed);
  for (const auto& f : list) {
    EXPECT_TRUE(std::filesystem::exists(dir / f["picture"].get<std::string>())) << f.dump();
    EXPECT_TRUE(f.contains("z_m") && f.contains("physics_reset")) << f.dump();
  }
  const auto grid = pickahead::read_rgb_png((dir / "failures.png").string());
  const auto one = pickahead::read_rgb_png((dir / list.front()["picture"].get<std::string>()).string());
  EXPECT_GE(grid.width, 8 * one.width);  // rows of eight
  std::filesystem::remove_all(dir);
}

// The learned `multiple` policy (shipped M) in the simulation: it grasps, and the episode's bookkeeping
// holds (robot time from the time model, picks at most the objects there are).
TEST(Cli, MultipleActsInTheSimulation) {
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
TEST(Cli, RunWithPredictionGraspsWithoutLookingEveryTime) {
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

// One plan on row3 with the shipped models: its picture, its JSON, and the simulation back as it was (the
// true images after the path came from a saved copy).
TEST(Cli, PlanWritesThePathAsPicturesAndJson) {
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

// The planning experiment's JSON has the issue's fields for every variant, from two short episodes each.
TEST(Cli, PlanningExperimentReportsEveryVariant) {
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

TEST(Cli, RunWithThePphPlanner) {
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
TEST(Cli, RunWithThePlannerAndNoPredictionUsesTheConfigsTransitionModel) {
  const std::string models = PICKAHEAD_MODELS_DIR;
  const Result r = run("run --policy single --model " + models + "/manipulation.pt --prediction-config " + models +
                       "/prediction.json --planner fewest-actions --depth 1 --branching 2 --objects blocks --count 6 "
                       "--duration 15 --seed 3 --no-sensor-model --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_GT(j["planner"]["plans"].get<int>(), 0);
  EXPECT_EQ(j["blind_grasps"], 0) << "no prediction between images";
}

TEST(Cli, RunWithABaselinePredictorNeedsAHorizon) {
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

TEST(Cli, RenderWritesASixteenBitDepthImage) {
  const auto dir = temp_dir();
  const auto depth = dir / "depth.png", color = dir / "color.png";
  const Result r = run("render --objects mixed --count 5 --seed 2 --out " + depth.string() + " --color " + color.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto image = pickahead::read_depth_png(depth.string());
  EXPECT_EQ(image.width(), 196);
  EXPECT_EQ(image.height(), 305);
  EXPECT_DOUBLE_EQ(image.pixel_density(), 1000.0);
  const auto picture = pickahead::read_rgb_png(color.string());
  EXPECT_EQ(picture.width, image.width());
  std::filesystem::remove_all(dir);
}

// The grasp-rate-over-step analysis again from saved records (no models needed): the JSON and the plot.
TEST(Cli, GraspRateVsStepAnalysesSavedRecords) {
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

// Table I's command on two baseline rows at toy sizes: the table, its files, resuming from the rows that
// are done, refusing rows of another setting, and the report over its folder.
TEST(Cli, BoxAndBlocksExperimentResumesAndFeedsTheReport) {
  const auto dir = temp_dir() / "experiments";
  std::filesystem::remove_all(dir);
  const auto out = dir / "box-and-blocks";
  const std::string command = "experiment box-and-blocks --rows '^(random|heuristic)$' --count 6 --duration 20 "
                              "--episodes 2 --seed 1000 --json --out " + out.string();
  const Result first = run(command);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto j = nlohmann::json::parse(last_line(first.output));
  EXPECT_EQ(j["experiment"], "box-and-blocks");
  ASSERT_EQ(j.at("rows").size(), 2u);
  EXPECT_EQ(j["rows"][0]["name"], "random");  // the paper's order
  EXPECT_EQ(j["rows"][1]["name"], "heuristic");
  EXPECT_EQ(j["rows"][1]["paper"]["pph"], 324.0);
  EXPECT_EQ(j["rows"][1]["summary"]["seeds"], nlohmann::json::array({1000, 1001}));
  EXPECT_TRUE(j.at("provenance").contains("commit"));
  for (const char* file : {"result.json", "pph.svg", "rows/random.json", "rows/heuristic.json", "rows/random.log"}) {
    EXPECT_TRUE(std::filesystem::exists(out / file)) << file;
  }

  // Resume: a finished row is read back, not run again (its changed figure shows up in the table).
  nlohmann::json heuristic = nlohmann::json::parse(std::ifstream(out / "rows/heuristic.json"));
  heuristic["pph"] = 12345.0;
  std::ofstream(out / "rows/heuristic.json") << heuristic.dump() << "\n";
  const Result again = run(command);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("2 rows (2 done before)"), std::string::npos) << again.output;
  EXPECT_EQ(nlohmann::json::parse(last_line(again.output))["rows"][1]["summary"]["pph"], 12345.0);

  // Rows of another setting in the folder are an error, not a silent mix.
  const Result other = run("experiment box-and-blocks --rows '^random$' --count 6 --duration 20 --episodes 3 --out " +
                           out.string());
  EXPECT_EQ(other.exit_code, 1) << other.output;
  EXPECT_NE(other.output.find("another setting"), std::string::npos) << other.output;

  const Result report = run("report --in " + dir.string() + " --out " + (dir / "report").string());
  ASSERT_EQ(report.exit_code, 0) << report.output;
  std::ifstream page(dir / "report" / "index.html");
  const std::string html{std::istreambuf_iterator<char>(page), std::istreambuf_iterator<char>()};
  EXPECT_NE(html.find("Table I (simulation)"), std::string::npos);
  EXPECT_NE(html.find("80 % / 324"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// Objects never seen with the shipped models at toy sizes: the grasp rate, a sequence's picture and the
// figures by step in result.json, which the report shows.
TEST(Cli, GeneralisationWritesGraspRateAndSequences) {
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

// The calibration of psi and sigma_a from saved records that carry psi on the true state.
TEST(Cli, CalibrationAnalysesRecordsWithTheTruth) {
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
TEST(Cli, GraspRateVsStepResumesFromItsPartialFile) {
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

// The planning experiment resumes from OUT/partial.json: a finished episode kept there is not run again.
TEST(Cli, PlanningExperimentResumesFromItsPartialFile) {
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
