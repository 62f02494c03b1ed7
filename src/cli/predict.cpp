// pickahead predict: several actions ahead from one image, predicted vs. true images (Fig. 1 and 6);
// and experiment generalisation: the grasp rate on objects never seen and such sequences on them (Fig. 8).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/experiments/prediction_sequence.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead::cli {

namespace {

struct SequenceOptions {
  ModelOptions models;  // M, T, --policy-config, --alpha, --samples
  PredictionSequenceConfig config;
  int sequences = 3;  // --out-dir: scenes seed, seed + 1, ...

  void add_to(CLI::App& cmd) {
    cmd.add_option("--steps", config.steps, "actions after the one image")->check(CLI::Range(1, 100))->capture_default_str();
    models.add_to(cmd);
  }
  // The sequences' settings: greedy `single` without shifts, the policy file and options over it.
  PredictionSequenceConfig sequence_config() const {
    PredictionSequenceConfig c = config;
    LearnedPolicyConfig defaults;
    defaults.shifts = false;
    c.policy = models.policy(defaults);
    c.samples = models.prediction().samples;
    return c;
  }
};

void print_sequence(const PredictionSequence& sequence) {
  std::printf("%4s %2s %-10s %9s %8s %7s %10s %12s %14s\n", "step", "t", "primitive", "estimate", "sigma_a", "reward",
              "max sigma", "L1 predicted", "L1 first image");
  for (std::size_t k = 0; k < sequence.steps.size(); ++k) {
    const PredictionStep& s = sequence.steps[k];
    std::printf("%4zu %2d %-10s %9.3f %8.4f %7.0f %7.1f mm %9.2f mm %11.2f mm\n", k + 1, s.steps_since_image,
                std::string(to_string(s.action.primitive)).c_str(), s.estimated_reward, s.sigma_a, s.true_reward,
                1000 * s.max_sigma_m, s.l1_mm, s.l1_mm_nothing_changes);
  }
}

constexpr const char* picture_columns = "rows: steps; columns: true image | predicted image | |error| 0-20 mm | sigma";

// Sequences on the scenes seed, seed + 1, ...: a picture of each (sequence-SEED.png in `folder`) and the
// mean figures by step, as {"sequences", "by_step", "pictures"}.
nlohmann::json prediction_sequences(const SceneOptions& scene, const SequenceOptions& o, const std::filesystem::path& folder) {
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(o.models.manipulation);
  const TransitionModelHandle transition = TransitionModelHandle::load(o.models.transition);
  std::filesystem::create_directories(folder);
  const RobotFactory robots = scene.robot_factory();
  nlohmann::json sequences = nlohmann::json::array(), pictures = nlohmann::json::object();
  struct StepSums {
    int n = 0, successes = 0;
    double l1 = 0, l1_nothing = 0, sigma_a = 0, estimate = 0;
  };
  std::vector<StepSums> sums;
  PredictionSequenceConfig config = o.sequence_config();
  for (int k = 0; k < o.sequences; ++k) {
    const std::uint64_t seed = scene.seed + static_cast<std::uint64_t>(k);
    const auto robot = robots.make(seed);
    config.seed = seed;
    const PredictionSequence sequence = predict_sequence(*robot, manipulation, transition, config);
    std::printf("scene %s x %d, seed %llu:\n", scene.objects.c_str(), scene.count, static_cast<unsigned long long>(seed));
    print_sequence(sequence);
    const std::string file = "sequence-" + std::to_string(seed) + ".png";
    if (!sequence.steps.empty()) {
      write_rgb_png((folder / file).string(), sequence.picture());
      pictures[file] = "seed " + std::to_string(seed) + ", " + picture_columns;
    }
    nlohmann::json j = sequence.to_json();
    j["seed"] = seed;
    sequences.push_back(j);
    for (std::size_t t = 0; t < sequence.steps.size(); ++t) {
      if (sums.size() <= t) sums.resize(t + 1);
      const PredictionStep& s = sequence.steps[t];
      StepSums& sum = sums[t];
      ++sum.n;
      sum.successes += s.true_reward > 0.5;
      sum.l1 += s.l1_mm;
      sum.l1_nothing += s.l1_mm_nothing_changes;
      sum.sigma_a += s.sigma_a;
      sum.estimate += s.estimated_reward;
    }
  }
  nlohmann::json by_step = nlohmann::json::array();
  for (std::size_t t = 0; t < sums.size(); ++t) {
    const StepSums& s = sums[t];
    by_step.push_back({{"step", t + 1},
                       {"sequences", s.n},
                       {"l1_mm_predicted", s.l1 / s.n},
                       {"l1_mm_first_image", s.l1_nothing / s.n},
                       {"estimated_reward", s.estimate / s.n},
                       {"sigma_a", s.sigma_a / s.n},
                       {"grasp_success_rate", static_cast<double>(s.successes) / s.n}});
  }
  std::printf("wrote %d pictures in %s (%s)\n", static_cast<int>(pictures.size()), folder.string().c_str(), picture_columns);
  return {{"sequences", sequences}, {"by_step", by_step}, {"pictures", pictures}};
}

struct PredictOptions {
  SceneOptions scene;
  SequenceOptions sequence;
  std::string out, out_dir;
  bool json = false;
};

int predict_command(const PredictOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  if (!o.out_dir.empty()) {
    nlohmann::json result = prediction_sequences(o.scene, o.sequence, o.out_dir);
    result["objects"] = o.scene.objects;
    result["count"] = o.scene.count;
    result["seed"] = o.scene.seed;
    stamp_experiment(result, "predictions", invocation.command_line, start);
    write_result_json(o.out_dir, result);
    if (o.json) std::cout << result.dump() << std::endl;
    return 0;
  }
  const auto robot = o.scene.robot_factory().make(o.scene.seed);
  PredictionSequenceConfig config = o.sequence.sequence_config();
  config.seed = o.scene.seed;
  const PredictionSequence sequence = predict_sequence(*robot, ManipulationModelHandle::load(o.sequence.models.manipulation),
                                                       TransitionModelHandle::load(o.sequence.models.transition), config);
  print_sequence(sequence);
  if (!o.out.empty()) {
    write_rgb_png(o.out, sequence.picture());
    std::printf("wrote %s (%s)\n", o.out.c_str(), picture_columns);
  }
  if (o.json) std::cout << sequence.to_json().dump() << std::endl;
  return 0;
}

struct GeneralisationOptions {
  SceneOptions scene;
  SequenceOptions sequence;
  GraspRateConfig grasp_rate;
  std::string out = "runs/generalisation";
  bool json = false;
};

int generalisation_command(const GeneralisationOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  GraspRateConfig config = o.grasp_rate;
  config.seed = o.scene.seed;
  const auto policy = make_policy("single", o.sequence.models.policy_spec());
  int done = 0;
  ProgressReporter progress({"episodes", config.episodes, 0, stderr_is_terminal()});
  config.on_episode = [&](const GraspRateEpisode& e) {
    ++done;
    progress.update(done, "seed " + std::to_string(e.seed) + ": " + std::to_string(e.successes) + " / " +
                              std::to_string(e.attempts) + " grasps");
  };
  const GraspRateResult rate = run_grasp_rate(o.scene.robot_factory(), *policy, config);
  nlohmann::json result = rate.to_json();
  std::printf("single on %s (%d objects, %d grasps without replacement, %d episodes from seed %llu): grasp rate %.1f %% "
              "(%d / %d)\n",
              o.scene.objects.c_str(), o.scene.count, config.grasps, config.episodes,
              static_cast<unsigned long long>(config.seed), 100 * rate.grasp_rate(), rate.successes(), rate.attempts());
  const nlohmann::json sequences = prediction_sequences(o.scene, o.sequence, o.out);
  for (const auto& [key, value] : sequences.items()) result[key] = value;
  result["objects"] = o.scene.objects;
  result["count"] = o.scene.count;
  result["grasps"] = config.grasps;
  result["seed"] = o.scene.seed;
  result["model"] = o.sequence.models.manipulation;
  result["transition"] = o.sequence.models.transition;
  stamp_experiment(result, "generalisation", invocation.command_line, start);
  write_result_json(o.out, result);
  if (o.json) std::cout << result.dump() << std::endl;
  return 0;
}

}  // namespace

void add_predict_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<PredictOptions>();
  auto* cmd = app.add_subcommand("predict", "several actions ahead from one image: predicted vs true images");
  o->scene.add_to(*cmd, "mixed", 25);
  o->sequence.add_to(*cmd);
  cmd->add_option("--out", o->out, "PNG picture of the sequence");
  cmd->add_option("--out-dir", o->out_dir, "instead: --sequences scenes from --seed on, their pictures and result.json here")
      ->excludes("--out");
  cmd->add_option("--sequences", o->sequence.sequences, "with --out-dir: scenes (seeds seed, seed + 1, ...)")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return predict_command(*o, invocation); }});
}

void add_generalisation_experiment(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<GeneralisationOptions>();
  auto* cmd = experiment.add_subcommand(
      "generalisation", "objects never seen (novel): single's grasp rate, and prediction sequences on them (Fig. 8)");
  o->scene.add_to(*cmd, "novel", 25);
  o->sequence.add_to(*cmd);
  cmd->add_option("--episodes", o->grasp_rate.episodes, "grasp-rate episodes (seeds seed, seed + 1, ...)")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--grasps", o->grasp_rate.grasps, "objects to take out per episode")->check(CLI::Range(1, 500))->capture_default_str();
  cmd->add_option("--sequences", o->sequence.sequences, "prediction sequences (scenes seed, seed + 1, ...)")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--out", o->out, "folder for result.json and the sequences' pictures")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return generalisation_command(*o, invocation); }});
}

}  // namespace pickahead::cli
