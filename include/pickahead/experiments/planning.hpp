#pragma once
// The planning experiment (paper IV-D): empty a bin in as few actions as possible, greedy against planning
// with T and planning with the simulator as the perfect model, and the picture of one plan (predicted
// against true images). LibTorch-free header.

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/named_values.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/planning/planner.hpp"
#include "pickahead/prediction/prediction_config.hpp"
#include "pickahead/image/rgb_image.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/robot/robot.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

// How each decision is made.
enum class PlanningVariant : std::uint8_t { greedy, transition, simulator };
const NamedValues<PlanningVariant>& planning_variant_names();  // greedy, planned, simulator
std::string to_string(PlanningVariant variant);

// One plan made from the robot's current scene and its best path executed on a saved copy of the
// simulation (the robot ends as it began), for the picture: per step the predicted state the action was
// chosen on, the true state, and the predicted sigma.
struct PlanSequence {
  Plan plan;
  std::vector<OrthographicImage> truths;  // before each best-path action, and after the last (measured)
  std::vector<double> true_rewards;       // of each best-path action, simulated
  // Columns: the best path's states (the root first), each with its action drawn in (grasp: the jaws'
  // closing line in green; shift: its motion in magenta). Rows: predicted state, true state, |error|
  // 0-20 mm, sqrt(Sigma^2) (blue-red, 0 to the path's max).
  RgbImage picture() const;
  nlohmann::json to_json() const;
};

// Plans once on an image of `bin` and, when the robot can save its state, executes the best path to
// compare (then restores the robot).
PlanSequence plan_and_compare(Robot& robot, Planner& planner, int bin, std::mt19937_64& rng);

struct PlanningEpisode {
  std::uint64_t seed = 0;
  int actions = 0;       // executed (grasps and shifts, failed grasps included)
  int grasps = 0;
  int shifts = 0;
  int images = 0;
  bool emptied = false;  // the true bin is empty at the end (within the action limit)
  int decisions = 0;     // plans made (greedy: decisions)
  double plan_time_s = 0.0;  // total over the decisions
  std::vector<std::string> sequence;  // "shift" / "grasp+" / "grasp-" per action
  nlohmann::json to_json() const;
  // Throws nlohmann::json exceptions naming a missing or mistyped field.
  static PlanningEpisode from_json(const nlohmann::json& json);
};

struct PlanningVariantResult {
  PlanningVariant variant = PlanningVariant::greedy;
  std::vector<PlanningEpisode> episodes;
  // Over the episodes that emptied the bin (as the paper).
  double mean_actions() const;
  double mean_actions_stderr() const;
  double success_rate() const;
  double plan_time_per_decision_s() const;
  // Episodes by action count (emptied ones; failures under "failed").
  nlohmann::json action_histogram() const;
  nlohmann::json to_json() const;  // the fields, the histogram and the episodes

 private:
  stats::MeanStderr emptied_actions() const;
};

struct PlanningExperimentConfig {
  int episodes_greedy = 30;
  int episodes_transition = 30;
  int episodes_simulator = 10;
  std::uint64_t seed = 1000;     // episode k uses scene seed seed + k
  int max_actions = 10;          // an episode that has not emptied the bin by then failed
  LearnedPolicyConfig policy;    // M's policy (greedy) and the planners' proposer
  CandidateSpread spread;
  PlannerConfig planner;         // with T
  PlannerConfig simulator_planner;  // with the simulator
  // T for the planner (a model file) and its samples; predict_between_images: the loop predicts the state
  // after each action as in "Picking without looking" (prediction config) instead of taking an image.
  PredictionConfig prediction;
  bool predict_between_images = false;
  // Resume: an episode this returns (of an interrupted run's checkpoint) is taken as it is, not run again.
  std::function<std::optional<PlanningEpisode>(PlanningVariant, std::uint64_t seed)> finished;
};

struct PlanningExperimentResult {
  std::vector<PlanningVariantResult> variants;  // greedy, transition, simulator (those with episodes)
  nlohmann::json to_json() const;  // {"greedy": {...}, "planned": {...}, "simulator": {...}, "config": ...}
  std::string table() const;
};

// Progress: variant, episode done, episodes of the variant, the episode.
using PlanningProgress = std::function<void(PlanningVariant, int, int, const PlanningEpisode&)>;

// One episode of a variant on a fresh scene of `robots` (seed).
PlanningEpisode run_planning_episode(const RobotFactory& robots, std::uint64_t seed, PlanningVariant variant,
                                     const ManipulationModelHandle& manipulation, const PlanningExperimentConfig& config);

PlanningExperimentResult run_planning_experiment(const RobotFactory& robots, const ManipulationModelHandle& manipulation,
                                                 const PlanningExperimentConfig& config,
                                                 const PlanningProgress& progress = {});

}  // namespace pickahead
