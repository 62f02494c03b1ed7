#include "pickahead/agent/learned_policy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "pickahead/rewards/reward_uncertainty.hpp"

namespace pickahead {

namespace {

constexpr int max_top_n = 10000;
constexpr int max_attempts = 1000000;
constexpr int max_height_evaluations_limit = 1000000;
constexpr int max_remembered_failures = 1000;
constexpr int max_neighbourhood_cells = 8;
constexpr double max_lcb_alpha = 1000.0;

}  // namespace

std::string to_string(GraspObjective objective) {
  return objective == GraspObjective::single ? "single" : "multiple";
}

std::string to_string(ActionSelection selection) {
  switch (selection) {
    case ActionSelection::greedy:
      return "greedy";
    case ActionSelection::top_n:
      return "top_n";
    case ActionSelection::epsilon_greedy:
    default:
      return "epsilon_greedy";
  }
}

std::string to_string(NeighbourhoodStatistic statistic) {
  return statistic == NeighbourhoodStatistic::mean ? "mean" : "min";
}

GraspObjective grasp_objective_from_string(const std::string& name) {
  if (name == "single") return GraspObjective::single;
  if (name == "multiple") return GraspObjective::multiple;
  throw std::invalid_argument("unknown grasp objective \"" + name + "\" (expected single or multiple)");
}

NeighbourhoodStatistic neighbourhood_statistic_from_string(const std::string& name) {
  if (name == "mean") return NeighbourhoodStatistic::mean;
  if (name == "min") return NeighbourhoodStatistic::min;
  throw std::invalid_argument("unknown neighbourhood statistic \"" + name + "\" (expected mean or min)");
}

ActionSelection action_selection_from_string(const std::string& name) {
  if (name == "greedy") return ActionSelection::greedy;
  if (name == "top_n") return ActionSelection::top_n;
  if (name == "epsilon_greedy") return ActionSelection::epsilon_greedy;
  throw std::invalid_argument("unknown action selection \"" + name + "\" (expected greedy, top_n or epsilon_greedy)");
}

void LearnedPolicyConfig::read(ConfigReader& reader) {
  reader.read_named("objective", objective, grasp_objective_from_string);
  reader.read_named("selection", selection, action_selection_from_string);
  reader.read("top_n", top_n, 1, max_top_n);
  reader.read("epsilon", epsilon, 0.0, 1.0);
  reader.read("shifts", shifts);
  reader.read("shift_below_grasp_reward", shift_below_grasp_reward, 0.0, 1.0);
  reader.read("empty_below_reward", empty_below_reward, 0.0, 1.0);
  reader.read("multiple_min_grasp_reward", multiple_min_grasp_reward, 0.0, 1.0);
  reader.read("wall_margin_m", wall_margin_m, 0.0, 0.05);
  reader.read("max_height_evaluations", max_height_evaluations, 0, max_height_evaluations_limit);
  reader.read("random_attempts", random_attempts, 1, max_attempts);
  reader.read("failed_grasp_radius_m", failed_grasp_radius_m, 0.0, 0.1);
  reader.read("failed_grasp_angle_rad", failed_grasp_angle_rad, 0.0, std::numbers::pi / 2);
  reader.read("remembered_failures", remembered_failures, 0, max_remembered_failures);
  reader.read("grasp_neighbourhood_cells", grasp_neighbourhood_cells, 0, max_neighbourhood_cells);
  reader.read_named("grasp_neighbourhood_statistic", grasp_neighbourhood_statistic, neighbourhood_statistic_from_string);
  reader.read("only_primitive", only_primitive, -1, primitive_count - 1);
  reader.read("lcb_alpha", lcb_alpha, 0.0, max_lcb_alpha);
  reader.read("lcb_initial_candidates", lcb_initial_candidates, 1, max_top_n);
  reader.read_object("maps", [&](ConfigReader& r) { maps.read(r); });
  reader.read_object("height", [&](ConfigReader& r) {
    constexpr double max_offset_m = 0.05;
    r.read("grasp_below_center_m", height.grasp_below_center_m, -max_offset_m, max_offset_m);
    r.read("grasp_above_jaw_m", height.grasp_above_jaw_m, -max_offset_m, max_offset_m);
    r.read("shift_above_deepest_m", height.shift_above_deepest_m, -max_offset_m, max_offset_m);
    r.read("min_height_m", height.min_height_m, 0.0, max_offset_m);
  });
}

LearnedPolicy::LearnedPolicy(ManipulationModelHandle model, LearnedPolicyConfig config)
    : model_(std::move(model)), config_(std::move(config)) {
  if (model_.empty()) throw std::invalid_argument("LearnedPolicy: empty model handle");
}

std::string LearnedPolicy::name() const {
  const std::string base = to_string(config_.objective);
  return config_.selection == ActionSelection::greedy ? base : base + "_" + to_string(config_.selection);
}

const RewardMaps& LearnedPolicy::last_maps() const {
  static const RewardMaps none;
  const auto found = map_caches_.find(last_bin_);
  return found == map_caches_.end() ? none : found->second.maps();
}

RewardMapCache::Update LearnedPolicy::last_map_update() const {
  const auto found = map_caches_.find(last_bin_);
  return found == map_caches_.end() ? RewardMapCache::Update{} : found->second.last_update();
}

const RewardMaps& policy_maps(RewardMapCache& cache, const ManipulationModelHandle& model, const Observation& observation,
                              const LearnedPolicyConfig& config) {
  const RewardMapGeometry geometry = reward_map_geometry(observation.image, model.config(), config.maps);
  const CellBlocks region =
      cells_in_bin(geometry, observation.image, observation.bin_geometry, config.grasp_neighbourhood_cells);
  return cache.compute(model, observation.image, config.maps, region);
}

std::optional<ActionUncertainty> exact_uncertainty(const ManipulationModelHandle& model, const RewardMaps& maps,
                                                   const Observation& observation, const LearnedPolicyConfig& config) {
  if (!observation.has_variance()) return std::nullopt;
  // Pointers, not references to the reference parameters: the lambda outlives this call.
  return ActionUncertainty{config.lcb_alpha, config.lcb_initial_candidates,
                           [m = &model, g = &maps.geometry, o = &observation, c = &config](const std::vector<MapIndex>& cells) {
                             return reward_variance_exact(*m, *g, o->image, o->variance_m2, c->maps, cells);
                           }};
}

std::optional<Choice> LearnedPolicy::decide(const Observation& observation, std::mt19937_64& rng) {
  // Step 1 looks only at cells whose centre is in the bin (and the grasp score at their neighbours).
  last_bin_ = observation.bin;
  const RewardMaps& maps = policy_maps(map_caches_[observation.bin], model_, observation, config_);
  const std::optional<ActionUncertainty> uncertainty = exact_uncertainty(model_, maps, observation, config_);
  last_decision_ = choose_from_maps(maps, observation.image, observation.bin_geometry, observation.bin, config_, rng,
                                    failed_grasps_, uncertainty ? &*uncertainty : nullptr);
  if (!last_decision_) return std::nullopt;
  Choice choice{last_decision_->action, last_decision_->estimated_reward, std::nullopt};
  // A measured image has no variance: sigma_a is 0, not unknown.
  choice.estimated_sigma = last_decision_->sigma.value_or(0.0);
  return choice;
}

void LearnedPolicy::observe(const Action& action, const Outcome& outcome) {
  if (outcome.refused_collision) return;
  // A grasp after which the simulation was restored left the scene as it was: a failure not to repeat
  // (choosing it again on the same scene would blow up the same way, and did, 33 times in a row).
  if (is_grasp(action.primitive) && (outcome.reward <= 0.0 || outcome.physics_reset)) {
    failed_grasps_.push_back(action);
    // Forget the oldest failure of this bin beyond the limit.
    const auto in_bin = std::count_if(failed_grasps_.begin(), failed_grasps_.end(),
                                      [&](const Action& a) { return a.bin == action.bin; });
    if (in_bin > config_.remembered_failures) {
      failed_grasps_.erase(std::find_if(failed_grasps_.begin(), failed_grasps_.end(),
                                        [&](const Action& a) { return a.bin == action.bin; }));
    }
    return;
  }
  if (outcome.physics_reset) return;  // a shift undone by the restore changed nothing
  // A success or a shift changed the scene.
  std::erase_if(failed_grasps_, [&](const Action& a) { return a.bin == action.bin; });
}

}  // namespace pickahead
