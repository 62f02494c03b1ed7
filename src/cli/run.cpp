// pickahead run: the Box and Blocks Test, one episode or several with consecutive seeds.

#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

#include "command.hpp"
#include "options.hpp"
#include "planning_options.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/prediction/baseline_predictors.hpp"
#include "pickahead/planning/planning_models.hpp"
#include "pickahead/prediction/prediction_config.hpp"
#include "pickahead/experiments/blind_grasp_diagnosis.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/core/atomic_file.hpp"

namespace pickahead::cli {

namespace {

// Picking without looking: --transition and the options over the prediction config file.
PredictionConfig prediction_config(const ModelOptions& models) {
  PredictionConfig config = models.prediction();
  // A fixed horizon given on the command line replaces the file's threshold unless one is given too.
  if (models.prediction_fields.was_given("horizon") && !models.prediction_fields.was_given("sigma_image2")) {
    config.sigma_image2 = std::numeric_limits<double>::infinity();
  }
  return config;
}

// The prediction settings as the results report them, with the lower confidence bound's alpha that the
// policy used on the predicted states.
nlohmann::json prediction_json(const PredictionConfig& prediction, const ModelOptions& models) {
  nlohmann::json j = prediction.to_json();
  j["lcb_alpha"] = models.policy().lcb_alpha;
  return j;
}

struct RunOptions {
  SceneOptions scene;
  PolicyOptions policy;  // with the models and prediction options; --transition turns prediction on
  PlannerOptions planner;
  double duration_s = 120.0;
  int repeat = 1;
  bool paired = false;  // each seed without and with prediction, and the paired gain
  std::string diagnose_dir;  // pictures and a list of the blind grasps, judged against the truth
  bool json = false;
};

int run(const RunOptions& o) {
  const RobotFactory robots = o.scene.robot_factory();
  std::optional<PredictionConfig> prediction;
  const PolicySpec spec = o.policy.spec();
  if (!o.policy.models.transition.empty()) {
    prediction = prediction_config(o.policy.models);
  } else if (o.paired) {
    throw CLI::ValidationError("--paired", "compares with and without prediction: give --transition too");
  }
  const auto policy = make_policy(o.policy.name, spec);  // the loop resets it for each episode
  const auto* learned = dynamic_cast<const LearnedPolicy*>(policy.get());
  if (!o.diagnose_dir.empty()) {
    if (!learned || !prediction) {
      throw CLI::ValidationError("--diagnose", "judges blind grasps: needs a learned policy and --transition");
    }
    std::filesystem::create_directories(o.diagnose_dir);
  }
  std::optional<PlannerConfig> planner_config;
  std::string planner_transition;  // T's file for the planner
  if (o.planner.enabled()) {
    if (!learned) throw CLI::ValidationError("--planner", "plans with M's candidates: needs a learned policy");
    planner_config = o.planner.planner_config();
    // The path's images as the loop takes them: by the prediction's threshold and horizon, or after every action.
    planner_config->image_above_sigma2 = prediction ? prediction->sigma_image2 : std::numeric_limits<double>::infinity();
    planner_config->max_predicted_steps = !prediction ? 0 : prediction->horizon > 0 ? prediction->horizon : 1000000;
    if (o.planner.model == "transition") {
      // Without --transition (an image after every action) the planner's T is the prediction config's.
      planner_transition = prediction ? prediction->transition : o.policy.models.prediction().transition;
      if (is_baseline_prediction_name(planner_transition)) {
        throw CLI::ValidationError("--plan-with", "plans with a transition model file, not the baseline " + planner_transition);
      }
    }
  }
  double plan_time_s = 0.0;
  int plans = 0;
  nlohmann::json diagnoses = nlohmann::json::array();
  const int total = o.repeat * (o.paired ? 2 : 1);
  int done = 0;
  ProgressReporter progress({"episodes", total, 0, stderr_is_terminal()});
  // The episodes of every seed, with or without the predictor.
  const auto episodes_of = [&](bool predict) {
    std::vector<EpisodeResult> episodes;
    for (int r = 0; r < o.repeat; ++r) {
      const std::uint64_t seed = o.scene.seed + static_cast<std::uint64_t>(r);
      const auto robot = robots.make(seed);
      std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
      EpisodeLimits limits;
      limits.duration_s = o.duration_s;
      std::unique_ptr<ObservationPredictor> predictor;
      if (predict) {
        predictor = make_state_predictor(*prediction, seed);
        limits.image_above_sigma2 = prediction->sigma_image2;
      }
      std::optional<BlindGraspDiagnosis> diagnosis;
      if (predict && !o.diagnose_dir.empty()) diagnosis.emplace(*robot, *learned);
      // With --planner the loop acts on the plans of M's candidates with T (or the simulator).
      Policy* acting = policy.get();
      std::unique_ptr<PlanningSetup> setup;
      std::unique_ptr<PlanningPolicy> planning;
      if (planner_config) {
        std::optional<PlanningTransition> transition;
        if (o.planner.model != "simulator") {
          transition = PlanningTransition{planner_transition, prediction ? prediction->samples : 20, seed};
        }
        setup = std::make_unique<PlanningSetup>(learned->model(), learned->config(), transition, *robot, *planner_config);
        planning = std::make_unique<PlanningPolicy>(policy->name() + "_planned", setup->planner());
        acting = planning.get();
      }
      EpisodeResult result = run_episode(*robot, *acting, limits, rng, predictor.get(), diagnosis ? &*diagnosis : nullptr);
      if (planning) {
        plan_time_s += planning->plan_time_s();
        plans += planning->plans();
      }
      if (diagnosis) {
        nlohmann::json d = diagnosis->to_json();
        d["seed"] = seed;
        diagnoses.push_back(d);
        const RgbImage picture = diagnosis->picture();
        if (picture.width > 0) {
          write_rgb_png((std::filesystem::path(o.diagnose_dir) / ("blind-failures-" + std::to_string(seed) + ".png")).string(),
                        picture);
        }
        std::fprintf(stderr, "seed %llu: %d blind grasps, %d failed, %d of them with psi >= %.1f on the truth\n",
                     static_cast<unsigned long long>(seed), d["blind_grasps"].get<int>(), d["failures"].get<int>(),
                     d["failures_good_on_truth"].get<int>(), good_grasp_psi);
      }
      result.prediction = predict ? prediction->transition : "";
      result.objects = o.scene.objects;
      result.count = o.scene.count;
      result.seed = seed;
      episodes.push_back(result);
      if (total > 1) {
        ++done;
        char detail[160];
        std::snprintf(detail, sizeof detail, "seed %llu%s: %d picks, %.1f%% grasp rate, %d images",
                      static_cast<unsigned long long>(seed), predict ? " (prediction)" : "", result.picks,
                      100 * result.grasp_rate(), result.images);
        progress.update(done, detail);
      }
    }
    return episodes;
  };

  const auto write_diagnoses = [&] {
    if (o.diagnose_dir.empty()) return;
    const auto path = std::filesystem::path(o.diagnose_dir) / "blind-grasps.json";
    write_file_atomically(path, diagnoses.dump(1) + "\n");
    std::printf("wrote %s and blind-failures-SEED.png (rows: failed blind grasps; columns: predicted | true | "
                "|difference| 0-20 mm | psi predicted | psi true)\n", path.string().c_str());
  };
  const auto planner_json = [&] {
    if (!planner_config) return nlohmann::json();
    nlohmann::json j = planner_config->to_json();
    j["plan_with"] = o.planner.model;
    j["plans"] = plans;
    j["plan_time_per_decision_s"] = plans ? plan_time_s / plans : 0.0;
    std::printf("planner: %d plans, %.2f s per decision\n", plans, plans ? plan_time_s / plans : 0.0);
    return j;
  };
  if (o.paired) {
    const std::vector<EpisodeResult> without = episodes_of(false);
    const std::vector<EpisodeResult> with = episodes_of(true);
    std::cout << prediction_gain_table(without, with);
    write_diagnoses();
    if (o.json) {
      nlohmann::json summary = prediction_gain_json(without, with);
      summary["prediction"] = prediction_json(*prediction, o.policy.models);
      summary["planner"] = planner_json();
      std::cout << summary.dump() << std::endl;
    }
    return 0;
  }
  const std::vector<EpisodeResult> episodes = episodes_of(prediction.has_value());
  std::cout << summary_table(episodes);
  write_diagnoses();
  if (o.json) {
    nlohmann::json summary = summary_json(episodes);
    summary["prediction"] = prediction ? prediction_json(*prediction, o.policy.models) : nlohmann::json();
    summary["planner"] = planner_json();
    std::cout << summary.dump() << std::endl;
  }
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app, Commands& commands) {
  auto options = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "Box and Blocks loop: image, action, ... for a fixed robot time");
  options->scene.add_to(*cmd, "blocks", 40);
  ModelOptionSet models;
  models.model_default = nullptr;  // the baselines need no M
  models.transition_default = nullptr;
  models.transition_is_file = false;
  models.transition_help =
      "predict the state after each action instead of measuring it (picking without looking): a "
      "transition model file, or the baselines 'nothing' / 'removed' (they need --horizon)";
  models.prediction_config = true;
  models.prediction_rule = true;
  options->policy.add_to(*cmd, "heuristic", models);
  cmd->add_option("--duration", options->duration_s, "robot time in seconds")->check(CLI::Range(1.0, 1e7))->capture_default_str();
  cmd->add_option("--repeat", options->repeat, "episodes with seeds seed, seed+1, ...; prints mean +- standard error")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--diagnose", options->diagnose_dir,
                  "folder for pictures and a list of the grasps on predicted states, judged against the true "
                  "state (simulation only)");
  cmd->add_flag("--paired", options->paired,
                "run every seed without and with prediction and print the paired PPH gain (needs --transition)");
  options->planner.add_to(*cmd, true);
  add_json_flag(*cmd, options->json);
  commands.push_back({cmd, [options](const Invocation&) { return run(*options); }});
}

}  // namespace pickahead::cli
