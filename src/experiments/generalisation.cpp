#include "pickahead/experiments/generalisation.hpp"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/agent/policy_registry.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead {

const ConfigSchema<PredictionsSettings>& PredictionsSettings::schema() {
  using S = PredictionsSettings;
  static const auto schema =
      ConfigSchema<S>()
          .field("sequences", &S::sequences, 1, 1000, "with --out-dir: scenes (seeds seed, seed + 1, ...)")
          .field("steps", &S::steps, 1, 100, "actions after the one image");
  return schema;
}

const ConfigSchema<GeneralisationSettings>& GeneralisationSettings::schema() {
  using S = GeneralisationSettings;
  static const auto schema =
      ConfigSchema<S>()
          .field("episodes", &S::episodes, 1, 100000, "grasp-rate episodes (seeds seed, seed + 1, ...)")
          .field("grasps", &S::grasps, 1, 500, "objects to take out per episode")
          .field("sequences", &S::sequences, 1, 1000, "prediction sequences (scenes seed, seed + 1, ...)")
          .field("steps", &S::steps, 1, 100, "actions after the one image");
  return schema;
}

PredictionSequenceConfig prediction_sequence_config(int steps, const ExperimentInputs& inputs) {
  PredictionSequenceConfig config;
  config.steps = steps;
  LearnedPolicyConfig greedy;
  greedy.shifts = false;
  config.policy = learned_policy_config(inputs.policy, greedy);
  config.samples = inputs.samples;
  config.seed = inputs.seed;
  return config;
}

nlohmann::json run_prediction_sequences(int sequences, int steps, const ExperimentInputs& inputs) {
  if (inputs.manipulation == nullptr || inputs.transition == nullptr) {
    throw std::invalid_argument("prediction sequences: need M and T");
  }
  const std::filesystem::path& folder = inputs.out;
  std::filesystem::create_directories(folder);
  nlohmann::json all = nlohmann::json::array(), pictures = nlohmann::json::object();
  struct StepSums {
    int n = 0, successes = 0;
    double l1 = 0, l1_nothing = 0, sigma_a = 0, estimate = 0;
  };
  std::vector<StepSums> sums;
  PredictionSequenceConfig config = prediction_sequence_config(steps, inputs);
  for (int k = 0; k < sequences; ++k) {
    const std::uint64_t seed = inputs.seed + static_cast<std::uint64_t>(k);
    const auto robot = inputs.robots.make(seed);
    config.seed = seed;
    const PredictionSequence sequence = predict_sequence(*robot, *inputs.manipulation, *inputs.transition, config);
    nlohmann::json j = sequence.to_json();
    j["seed"] = seed;
    inputs.part("sequence", j);
    const std::string file = "sequence-" + std::to_string(seed) + ".png";
    if (!sequence.steps.empty()) {
      write_rgb_png((folder / file).string(), sequence.picture());
      pictures[file] = "seed " + std::to_string(seed) + ", " + sequence_picture_columns;
    }
    all.push_back(j);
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
  return {{"sequences", all}, {"by_step", by_step}, {"pictures", pictures}};
}

nlohmann::json run_predictions(const PredictionsSettings& settings, const ExperimentInputs& inputs) {
  nlohmann::json result = run_prediction_sequences(settings.sequences, settings.steps, inputs);
  result["objects"] = inputs.objects;
  result["count"] = inputs.count;
  result["seed"] = inputs.seed;
  return result;
}

nlohmann::json run_generalisation(const GeneralisationSettings& settings, const ExperimentInputs& inputs) {
  GraspRateConfig config;
  config.episodes = settings.episodes;
  config.grasps = settings.grasps;
  config.seed = inputs.seed;
  const auto policy = make_policy("single", inputs.policy);
  int done = 0;
  ProgressReporter progress = inputs.counter("episodes", config.episodes);
  config.on_episode = [&](const GraspRateEpisode& e) {
    ++done;
    progress.update(done, "seed " + std::to_string(e.seed) + ": " + std::to_string(e.successes) + " / " +
                              std::to_string(e.attempts) + " grasps");
  };
  const GraspRateResult rate = run_grasp_rate(inputs.robots, *policy, config);
  nlohmann::json result = rate.to_json();
  inputs.part("grasp_rate", result);
  const nlohmann::json sequences = run_prediction_sequences(settings.sequences, settings.steps, inputs);
  for (const auto& [key, value] : sequences.items()) result[key] = value;
  result["objects"] = inputs.objects;
  result["count"] = inputs.count;
  result["grasps"] = config.grasps;
  result["seed"] = inputs.seed;
  result["model"] = inputs.manipulation_path;
  result["transition"] = inputs.transition_path;
  return result;
}

ExperimentEntry predictions_experiment() {
  ExperimentEntry entry{"predictions", "Several actions ahead from one image (Fig. 1 and 6)",
                        "The robot acts on predicted images without a new one; each picture row is one step: the true "
                        "image, the predicted one, their difference and the predicted uncertainty σ (blue low, red high).",
                        "Fig. 1, Fig. 6", "predict", {"sequences", "by_step", "pictures", "seed"}, 0, ""};
  entry.settings = ExperimentSettings::of(PredictionsSettings::schema(), {{"steps", "--steps"}, {"sequences", "--sequences"}});
  entry.run = [](const nlohmann::json& settings, const ExperimentInputs& inputs) {
    return run_predictions(PredictionsSettings::schema().from_json(settings, "predictions"), inputs);
  };
  return entry;
}

ExperimentEntry generalisation_experiment() {
  ExperimentEntry entry{"generalisation", "Objects never seen (Fig. 8)",
                        "The single-object policy's grasp rate on the novel object set (never collected on), and "
                        "prediction sequences on it.",
                        "Fig. 8", "experiment generalisation",
                        {"grasp_rate", "attempts", "successes", "sequences", "by_step", "seed"}, 7,
                        "--model \"$M/manipulation.pt\" --transition \"$M/transition-bicycle.pt\" $generalisation $policy "
                        "--seed 1000 --out \"$R/generalisation\""};
  entry.settings = ExperimentSettings::of(GeneralisationSettings::schema(), {{"steps", "--steps"},
                                                                             {"episodes", "--episodes"},
                                                                             {"grasps", "--grasps"},
                                                                             {"sequences", "--sequences"}});
  entry.run = [](const nlohmann::json& settings, const ExperimentInputs& inputs) {
    return run_generalisation(GeneralisationSettings::schema().from_json(settings, "generalisation"), inputs);
  };
  return entry;
}

}  // namespace pickahead
