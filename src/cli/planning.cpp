// Planning ahead (paper III-E, IV-D): `pickahead plan` (one plan from a rendered scene, as pictures),
// `pickahead experiment planning` (greedy vs planning with T vs planning with the simulator) and the
// planner options `run --planner` shares.

#include "planning_options.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/planning/planning_models.hpp"
#include "pickahead/prediction/prediction_config.hpp"
#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/core/resumable_results.hpp"
#include "pickahead/experiments/planning.hpp"
#include "pickahead/experiments/scene_check.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::cli {

void PlannerOptions::add_to(CLI::App& app, bool with_objective_flag) {
  if (with_objective_flag) {
    app.add_option("--planner", objective, "plan ahead for this criterion: fewest-actions | pph | most-objects")
        ->check(CLI::IsMember({"fewest-actions", "pph", "most-objects"}));
  }
  fields.add(app, "depth", "--depth");
  fields.add(app, "branching", "--branching");
  fields.add(app, "candidates", "--candidates");
  fields.add(app, "node_budget", "--node-budget");
  app.add_option("--outcomes", outcomes, "T's condition in the tree: psi (M's estimate) | branch (success and failure)")
      ->check(CLI::IsMember({"psi", "branch"}))
      ->capture_default_str();
  app.add_option("--plan-with", model, "what predicts the children: transition (T) | simulator (the perfect model)")
      ->check(CLI::IsMember({"transition", "simulator"}))
      ->capture_default_str();
}

PlannerConfig PlannerOptions::planner_config() const {
  // The schema's rule refuses --candidates below --branching (a ConfigError naming the fields).
  PlannerConfig c = fields.apply(PlannerConfig::schema(), PlannerConfig{});
  if (!objective.empty()) c.objective = plan_objective_from_string(objective);
  c.outcomes = outcome_branching_from_string(outcomes);
  return c;
}

namespace {

// What `plan` and `experiment planning` share: M, T (default: the prediction config's), their settings.
ModelOptionSet planning_models() {
  ModelOptionSet set;
  set.transition_default = nullptr;
  set.transition_help = "transition model T (default: the prediction config's)";
  set.prediction_config = true;
  set.samples = false;
  return set;
}

struct PlanOptions {
  SceneOptions scene;
  ModelOptions models;
  PlannerOptions planner;
  std::string out = "plan";
  bool json = false;
};

int plan_command(const PlanOptions& o, const Invocation& invocation) {
  const RobotFactory robots = o.scene.robot_factory();
  const std::unique_ptr<Robot> robot = robots.make(o.scene.seed);
  const PredictionConfig prediction = o.models.prediction();
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(o.models.manipulation);
  PlannerConfig config = o.planner.planner_config();
  if (o.planner.objective.empty()) config.objective = PlanObjective::fewest_actions;
  std::optional<PlanningTransition> transition;
  if (o.planner.model != "simulator") {
    transition = PlanningTransition{prediction.transition, prediction.samples, prediction.seed ^ o.scene.seed};
  }
  PlanningSetup setup(manipulation, o.models.policy(), transition, *robot, config);
  Planner& planner = setup.planner();
  const PlanningModel& model = setup.model();
  std::mt19937_64 rng(o.scene.seed ^ 0x5bd1e995ULL);
  const PlanSequence sequence = plan_and_compare(*robot, planner, 0, rng);
  const Plan& plan = sequence.plan;

  std::printf("plan from one image of %s x %d (seed %llu) with %s: %zu nodes, %d levels, %.2f s, value %.3f (%s)%s\n",
              o.scene.objects.c_str(), o.scene.count, static_cast<unsigned long long>(o.scene.seed), model.name().c_str(),
              plan.nodes.size(), plan.levels, plan.plan_time_s, plan.value, to_string(config.objective).c_str(),
              plan.budget_exhausted ? " (node budget reached)" : "");
  std::printf("%4s %-10s %8s %8s %8s %8s %8s %7s %6s %10s\n", "step", "action", "x mm", "y mm", "yaw deg", "psi",
              "sigma_a", "lcb", "true", "L1 mm");
  const nlohmann::json j = sequence.to_json();
  for (std::size_t k = 0; k < j["best_path"].size(); ++k) {
    const auto& s = j["best_path"][k];
    const double l1 = k + 1 < j["l1_mm_predicted_vs_true"].size() ? j["l1_mm_predicted_vs_true"][k + 1].get<double>() : 0.0;
    std::printf("%4zu %-10s %8.1f %8.1f %8.1f %8.3f %8.3f %7.3f %6.0f %10.2f%s\n", k + 1,
                s["primitive"].get<std::string>().c_str(), 1000 * s["x_m"].get<double>(), 1000 * s["y_m"].get<double>(),
                s["yaw_rad"].get<double>() * 180 / 3.14159265358979, s["psi"].get<double>(), s["sigma_a"].get<double>(),
                s["lower_bound"].get<double>(), k < sequence.true_rewards.size() ? sequence.true_rewards[k] : 0.0, l1,
                s["empty"].get<bool>() ? "  (predicted empty)" : "");
  }
  std::filesystem::create_directories(o.out);
  const std::string png = (std::filesystem::path(o.out) / "plan.png").string();
  write_rgb_png(png, sequence.picture());
  nlohmann::json out = j;
  out["config"] = config.to_json();
  out["model"] = model.name();
  out["objects"] = o.scene.objects;
  out["seed"] = o.scene.seed;
  out["command"] = invocation.command_line;
  write_file_atomically(std::filesystem::path(o.out) / "plan.json", out.dump(1) + "\n");
  std::printf("wrote %s (columns: the best path's states; rows: predicted with the action, true, |error| 0-20 mm, "
              "sigma) and plan.json\n", png.c_str());
  if (o.json) std::cout << out.dump() << std::endl;
  return 0;
}

// --check-scene (experiments/scene_check.hpp): what single actions from the start take out of the bin.
int check_scene(const SceneOptions& scene, const ManipulationModelHandle& manipulation, const LearnedPolicyConfig& policy,
                const SceneCheckConfig& check, bool json) {
  sim::SimRobot robot(scene.sim_config());
  const auto objects = [&robot] {
    std::vector<ObjectPlace> places;
    for (const sim::ObjectState& o : robot.objects()) places.push_back({o.x, o.y, o.bin});
    return places;
  };
  const SceneCheck result = check_single_actions(robot, objects, manipulation, policy, check);
  std::printf("scene %s, seed %llu: %d single actions from the start (%d of M's best, every %d-th cell of every "
              "rotation and primitive), each on the restored scene\n", scene.objects.c_str(),
              static_cast<unsigned long long>(scene.seed), result.actions, check.top, check.grid_stride);
  for (const auto& [kind, n] : result.counts) std::printf("  %-40s %6d\n", kind.c_str(), n);
  if (json) {
    nlohmann::json out = {{"objects", scene.objects}, {"seed", scene.seed}, {"actions", result.actions},
                          {"counts", result.counts}, {"removing", result.removing}, {"middle_object", result.middle_object}};
    std::cout << out.dump() << std::endl;
  }
  return 0;
}

struct PlanningExperimentOptions {
  SceneOptions scene;
  ModelOptions models;
  PlannerOptions planner;
  PlanningExperimentConfig config;
  int episodes = 30;
  std::optional<int> episodes_simulator;
  std::vector<std::string> variants = {"greedy", "planned", "simulator"};
  int simulator_depth = 4, simulator_branching = 3;
  std::string out;
  bool check = false;
  SceneCheckConfig check_options;
  bool json = false;
};

int planning_experiment_command(const PlanningExperimentOptions& o, const Invocation& invocation) {
  if (o.check) {
    const PredictionConfig prediction = o.models.prediction();
    return check_scene(o.scene, ManipulationModelHandle::load(o.models.manipulation), o.models.policy(),
                       o.check_options, o.json);
  }
  PlanningExperimentConfig config = o.config;
  config.seed = o.scene.seed;
  config.prediction = o.models.prediction();
  config.policy = o.models.policy();
  config.planner = o.planner.planner_config();
  if (o.planner.objective.empty()) config.planner.objective = PlanObjective::fewest_actions;
  config.simulator_planner = config.planner;
  config.simulator_planner.depth = o.simulator_depth;
  config.simulator_planner.branching = o.simulator_branching;
  config.simulator_planner.candidates = std::max(config.simulator_planner.candidates, o.simulator_branching);
  const auto chosen = [&](const char* name) { return std::find(o.variants.begin(), o.variants.end(), name) != o.variants.end(); };
  config.episodes_greedy = chosen("greedy") ? o.episodes : 0;
  config.episodes_transition = chosen("planned") ? o.episodes : 0;
  config.episodes_simulator = chosen("simulator") ? o.episodes_simulator.value_or(std::max(1, o.episodes / 3)) : 0;
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(o.models.manipulation);
  const RobotFactory robots = o.scene.robot_factory();
  const auto start = std::chrono::steady_clock::now();
  const int total = config.episodes_greedy + config.episodes_transition + config.episodes_simulator;
  int done = 0;
  ProgressReporter progress({"episodes", total, 0, stderr_is_terminal()});
  // The prediction settings as the results report them, with the alpha of the policy's lower bound.
  nlohmann::json prediction_json = config.prediction.to_json();
  prediction_json["lcb_alpha"] = config.policy.lcb_alpha;
  // Resume: finished episodes of an interrupted run with the same settings are kept in OUT/partial.json
  // (items "VARIANT/SEED"). The key: the settings as result.json has them.
  const nlohmann::json key = {{"objects", o.scene.objects}, {"count", o.scene.count}, {"seed", config.seed},
                              {"model", o.models.manipulation}, {"max_actions", config.max_actions},
                              {"planner", config.planner.to_json()}, {"simulator_planner", config.simulator_planner.to_json()},
                              {"prediction", prediction_json},
                              {"predict_between_images", config.predict_between_images}};
  ResumableResults store(o.out.empty() ? std::filesystem::path() : std::filesystem::path(o.out) / "partial.json", key);
  if (store.opened() == ResumableResults::Opened::resumed) {
    std::fprintf(stderr, "resuming with %zu finished episodes (%s)\n", store.size(), store.file().c_str());
  } else if (store.opened() == ResumableResults::Opened::other_settings) {
    std::fprintf(stderr, "%s holds a run of other settings: starting over\n", store.file().c_str());
  } else if (store.opened() == ResumableResults::Opened::unreadable) {
    std::fprintf(stderr, "%s cannot be read: starting over\n", store.file().c_str());
  }
  const auto item_id = [](PlanningVariant variant, std::uint64_t seed) { return to_string(variant) + "/" + std::to_string(seed); };
  config.finished = [&store, &item_id](PlanningVariant variant, std::uint64_t seed) -> std::optional<PlanningEpisode> {
    const nlohmann::json* kept = store.find(item_id(variant, seed));
    if (!kept) return std::nullopt;
    return PlanningEpisode::from_json(*kept);
  };
  const auto checkpoint = [&](PlanningVariant variant, int episode, int episodes, const PlanningEpisode& e) {
    ++done;
    char per_decision[48];
    std::snprintf(per_decision, sizeof per_decision, "%.1f s per decision", e.decisions ? e.plan_time_s / e.decisions : 0.0);
    progress.update(done, to_string(variant) + " " + std::to_string(episode) + "/" + std::to_string(episodes) + " seed " +
                              std::to_string(e.seed) + ": " + std::to_string(e.actions) + " actions" +
                              (e.emptied ? "" : " (not emptied)") + " (" + nlohmann::json(e.sequence).dump() + "), " +
                              per_decision);
    store.add(item_id(variant, e.seed), e.to_json());
  };
  const PlanningExperimentResult result = run_planning_experiment(robots, manipulation, config, checkpoint);
  std::printf("planning on %s, seeds %llu.., at most %d actions; planner %s\n%s", o.scene.objects.c_str(),
              static_cast<unsigned long long>(config.seed), config.max_actions, config.planner.to_json().dump().c_str(),
              result.table().c_str());
  nlohmann::json out = result.to_json();
  for (const auto& [field, value] : key.items()) out[field] = value;
  out["objects"] = o.scene.objects;
  out["seed"] = config.seed;
  out["max_actions"] = config.max_actions;
  out["planner"] = config.planner.to_json();
  out["simulator_planner"] = config.simulator_planner.to_json();
  out["prediction"] = prediction_json;
  out["predict_between_images"] = config.predict_between_images;
  stamp_experiment(out, "planning", invocation.command_line, start);
  if (!o.out.empty()) {
    write_result_json(o.out, out);
    // The picture: one plan with T on the first seed, predicted against true images.
    const std::unique_ptr<Robot> robot = robots.make(config.seed);
    PlanningSetup setup(manipulation, config.policy,
                        PlanningTransition{config.prediction.transition, config.prediction.samples,
                                           config.prediction.seed ^ config.seed},
                        *robot, config.planner, config.spread);
    Planner& planner = setup.planner();
    std::mt19937_64 rng(config.seed ^ 0x5bd1e995ULL);
    const PlanSequence sequence = plan_and_compare(*robot, planner, 0, rng);
    const std::string png = (std::filesystem::path(o.out) / "plan.png").string();
    write_rgb_png(png, sequence.picture());
    write_file_atomically(std::filesystem::path(o.out) / "plan.json", sequence.to_json().dump(1) + "\n");
    std::printf("wrote result.json, plan.png and plan.json in %s\n", o.out.c_str());
    store.remove_file();
  }
  if (o.json) std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace

void add_plan_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<PlanOptions>();
  auto* cmd = app.add_subcommand("plan", "plan ahead once from an image of a scene; the best path as pictures");
  o->scene.add_to(*cmd, "row3", 3);
  o->models.add_to(*cmd, planning_models());
  o->planner.add_to(*cmd, true);
  cmd->add_option("--out", o->out, "folder for plan.png and plan.json")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return plan_command(*o, invocation); }});
}

void add_planning_experiment(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<PlanningExperimentOptions>();
  auto* cmd = experiment.add_subcommand(
      "planning", "empty a bin in the fewest actions: greedy vs planning with T vs with the simulator (IV-D)");
  o->scene.add_to(*cmd, "row3", 3);
  cmd->add_option("--scene", o->scene.objects, "the scene (alias of --objects)");
  o->models.add_to(*cmd, planning_models());
  o->planner.add_to(*cmd, true);
  cmd->add_option("--episodes", o->episodes, "episodes of greedy and of planning with T (seeds seed, seed+1, ...)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--episodes-simulator", o->episodes_simulator, "episodes of planning with the simulator (default episodes / 3)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--variants", o->variants, "which to run: greedy, planned (with T), simulator")
      ->check(CLI::IsMember({"greedy", "planned", "simulator"}))
      ->capture_default_str();
  cmd->add_option("--simulator-depth", o->simulator_depth, "depth of the simulator's plans")->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--simulator-branching", o->simulator_branching, "branching of the simulator's plans")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--max-actions", o->config.max_actions, "an episode fails when the bin is not empty after this many")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--predict-between-images", o->config.predict_between_images,
                "predict the state after each action (picking without looking) instead of an image after every one");
  cmd->add_option("--out", o->out, "folder for result.json and a picture of one plan");
  cmd->add_flag("--check-scene", o->check,
                "instead: execute M's best actions and a coarse grid of all others from the start of the scene (seed), "
                "each on the restored simulation, and count which objects each removes");
  cmd->add_option("--check-top", o->check_options.top, "--check-scene: M's best actions")->capture_default_str();
  cmd->add_option("--check-stride", o->check_options.grid_stride, "--check-scene: every this many cells")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return planning_experiment_command(*o, invocation); }});
}

}  // namespace pickahead::cli
