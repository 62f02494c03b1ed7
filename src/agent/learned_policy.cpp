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
constexpr double max_lcb_alpha = 100.0;

}  // namespace

const NamedValues<GraspObjective>& grasp_objective_names() {
  static const NamedValues<GraspObjective> names("grasp objective",
                                                 {{GraspObjective::single, "single"}, {GraspObjective::multiple, "multiple"}});
  return names;
}

const NamedValues<ActionSelection>& action_selection_names() {
  static const NamedValues<ActionSelection> names("action selection", {{ActionSelection::greedy, "greedy"},
                                                                       {ActionSelection::top_n, "top_n"},
                                                                       {ActionSelection::epsilon_greedy, "epsilon_greedy"}});
  return names;
}

const NamedValues<NeighbourhoodStatistic>& neighbourhood_statistic_names() {
  static const NamedValues<NeighbourhoodStatistic> names(
      "neighbourhood statistic", {{NeighbourhoodStatistic::mean, "mean"}, {NeighbourhoodStatistic::min, "min"}});
  return names;
}

std::string to_string(GraspObjective objective) { return grasp_objective_names().name(objective); }
std::string to_string(ActionSelection selection) { return action_selection_names().name(selection); }
std::string to_string(NeighbourhoodStatistic statistic) { return neighbourhood_statistic_names().name(statistic); }
GraspObjective grasp_objective_from_string(const std::string& name) { return grasp_objective_names().parse(name); }
ActionSelection action_selection_from_string(const std::string& name) { return action_selection_names().parse(name); }
NeighbourhoodStatistic neighbourhood_statistic_from_string(const std::string& name) {
  return neighbourhood_statistic_names().parse(name);
}

const ConfigSchema<LearnedPolicyConfig>& LearnedPolicyConfig::schema() {
  using C = LearnedPolicyConfig;
  static const auto schema =
      ConfigSchema<C>()
          .choice("objective", &C::objective, grasp_objective_names(),
                  "single: the most probable grasp; multiple: the most expected objects")
          .choice("selection", &C::selection, action_selection_names(), "how the action is chosen among the rewards")
          .field("top_n", &C::top_n, 1, max_top_n, "top_n: choose uniformly among this many best actions")
          .field("epsilon", &C::epsilon, 0.0, 1.0, "epsilon_greedy: probability of a random action")
          .field("shifts", &C::shifts, "consider the two shift primitives")
          .field("shift_below_grasp_reward", &C::shift_below_grasp_reward, 0.0, 1.0,
                 "shift when the best grasp reward is below this")
          .field("empty_below_reward", &C::empty_below_reward, 0.0, 1.0,
                 "empty when neither the best grasp nor the best shift reaches this")
          .field("multiple_min_grasp_reward", &C::multiple_min_grasp_reward, 0.0, 1.0,
                 "multiple: a grasp counts as succeeding from this reward on")
          .field("wall_margin_m", &C::wall_margin_m, 0.0, 0.05, "margin of the fingers' wall check (m)")
          .field("max_height_evaluations", &C::max_height_evaluations, 0, max_height_evaluations_limit,
                 "action-height evaluations per decision for candidates reaching over a wall")
          .field("random_attempts", &C::random_attempts, 1, max_attempts,
                 "epsilon_greedy: draws to find a valid random action before going greedy")
          .field("failed_grasp_radius_m", &C::failed_grasp_radius_m, 0.0, 0.1,
                 "a grasp this close to a failed one (and turned at most failed_grasp_angle_rad) is not repeated; 0: off")
          .field("failed_grasp_angle_rad", &C::failed_grasp_angle_rad, 0.0, std::numbers::pi / 2,
                 "see failed_grasp_radius_m (rad)")
          .field("remembered_failures", &C::remembered_failures, 0, max_remembered_failures,
                 "the most recent failed grasps kept per bin")
          .field("grasp_neighbourhood_cells", &C::grasp_neighbourhood_cells, 0, max_neighbourhood_cells,
                 "k: a grasp cell scores its primitive's rewards over the (2k + 1)^2 cells around it; 0: its own")
          .choice("grasp_neighbourhood_statistic", &C::grasp_neighbourhood_statistic, neighbourhood_statistic_names(),
                  "the statistic of that neighbourhood")
          .field("only_primitive", &C::only_primitive, -1, primitive_count - 1,
                 "the collection's exploration: this primitive only; -1: every primitive")
          .field("lcb_alpha", &C::lcb_alpha, 0.0, max_lcb_alpha,
                 "alpha of the lower confidence bound psi - alpha sigma_a on predicted states (eq. 8)")
          .field("lcb_initial_candidates", &C::lcb_initial_candidates, 1, max_top_n,
                 "sigma_a of this many candidates first, doubled as needed")
          .object("maps", &C::maps, RewardMapConfig::schema(), "M's reward maps")
          .object("height", &C::height, ActionHeightRule::schema(), "the robot's rule for the action's z");
  return schema;
}

void LearnedPolicyConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json LearnedPolicyConfig::to_json() const { return schema().to_json(*this); }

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
