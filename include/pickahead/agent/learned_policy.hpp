#pragma once
// Learned policies over the reward maps of the manipulation model M (paper III-A and IV-B, Table I rows
// "Single" and "Multiple"). LibTorch-free header.
//
// A decision, on the maps of one image:
//  1. Valid actions: map cells whose centre lies in the bin's inner area, for a primitive whose fingers do
//     not hit a wall (fingers_hit_wall at the action's height; the height is computed only when the
//     finger outline leaves the inner area, where nothing but a height above the wall tops can save it).
//  2. g* = best valid grasp reward over the four grasp channels, s* = best valid shift reward.
//  3. g* >= shift_below_grasp_reward: grasp. Otherwise, with shifts enabled and s* >= empty_below_reward:
//     shift. Otherwise g* >= empty_below_reward: grasp anyway (the best there is). Otherwise the bin is
//     empty (no action).
//  4. Which grasp: `single` scores a grasp by its reward. `multiple` scores a grasp by the expected
//     number of objects it lifts, from the type head: E = p(one) + 2 p(two or more) (two or more counts
//     as two, so E is a lower bound), only where the grasp is predicted to succeed, i.e. its reward is at
//     least multiple_min_grasp_reward (ties by reward; with no such grasp it falls back to `single`).
//     Shifts are scored by their reward.
//     Grasps that failed on this bin since its last successful grasp or shift are not repeated: a cell
//     of the same primitive within failed_grasp_radius_m and failed_grasp_angle_rad (modulo a half turn,
//     the gripper's symmetry) of one counts as invalid. A failed grasp barely changes the image, so
//     greedy would otherwise choose it again and again.
//  5. Selection among the valid actions of that kind: greedy (the best score), top_n (uniformly among the
//     N best), epsilon_greedy (with probability epsilon a uniformly random valid action of any allowed
//     primitive, else greedy; the empty decision of step 3 is made first).
// On an observation that carries a variance Sigma^2 (a predicted state), every reward above is replaced
// by its lower confidence bound psi - alpha sigma_a (eq. 8; sigma_a exact, eq. 6): the thresholds of
// step 3 compare lower bounds, `single` ranks by score - alpha sigma_a, and `multiple` counts a grasp as
// succeeding when its lower bound reaches multiple_min_grasp_reward. sigma_a is computed only for the
// candidates that can still win: candidates come best first by score, which bounds their lower bound
// from above, in blocks that double until the next score is below the N-th best lower bound found.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "pickahead/agent/policy.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/core/config_schema.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

enum class GraspObjective : std::uint8_t { single, multiple };
enum class ActionSelection : std::uint8_t { greedy, top_n, epsilon_greedy };
enum class NeighbourhoodStatistic : std::uint8_t { mean, min };

const NamedValues<GraspObjective>& grasp_objective_names();
const NamedValues<ActionSelection>& action_selection_names();
const NamedValues<NeighbourhoodStatistic>& neighbourhood_statistic_names();
std::string to_string(GraspObjective objective);
std::string to_string(ActionSelection selection);
std::string to_string(NeighbourhoodStatistic statistic);
// Throw std::invalid_argument naming the value for unknown names.
GraspObjective grasp_objective_from_string(const std::string& name);
ActionSelection action_selection_from_string(const std::string& name);
NeighbourhoodStatistic neighbourhood_statistic_from_string(const std::string& name);

struct LearnedPolicyConfig {
  GraspObjective objective = GraspObjective::single;
  ActionSelection selection = ActionSelection::greedy;
  int top_n = 5;            // top_n: choose uniformly among this many best actions (the original's Top5)
  double epsilon = 0.1;     // epsilon_greedy: probability of a random action
  bool shifts = true;       // consider the two shift primitives
  // The collection's exploration: 0-3 grasps of this opening only (no shifts), 4-5 shifts of this
  // direction only (no grasps); -1: every primitive.
  int only_primitive = -1;
  double shift_below_grasp_reward = 0.6;   // shift when the best grasp reward is below this
  double empty_below_reward = 0.3;         // empty when neither best grasp nor best shift reaches this
  double multiple_min_grasp_reward = 0.6;  // `multiple`: a grasp counts as succeeding from this reward on
  double wall_margin_m = 0.001;            // margin of fingers_hit_wall
  // Bound on action_height evaluations per decision for candidates whose fingers reach over a wall;
  // beyond it such candidates are treated as hitting the wall (keeps a decision cheap for any network).
  int max_height_evaluations = 256;
  int random_attempts = 1000;  // epsilon_greedy: draws to find a valid random action before going greedy
  // Not repeating failed grasps (step 4 of the header comment); radius 0 turns it off.
  double failed_grasp_radius_m = 0.01;
  double failed_grasp_angle_rad = 0.3;
  int remembered_failures = 8;  // the most recent failed grasps kept per bin
  // Robust grasp scores: a grasp cell scores the mean (or min) reward of its primitive over the
  // (2k + 1) x (2k + 1) cells around it at its rotation (k = grasp_neighbourhood_cells; 0: its own
  // reward), so that grasps whose success hangs on a few millimetres rank below broad optima.
  int grasp_neighbourhood_cells = 0;
  NeighbourhoodStatistic grasp_neighbourhood_statistic = NeighbourhoodStatistic::mean;
  // The lower confidence bound on observations with a variance (header comment): psi - alpha sigma_a.
  double lcb_alpha = 1.0;
  int lcb_initial_candidates = 16;  // sigma_a of this many candidates first, doubled as needed
  RewardMapConfig maps;
  ActionHeightRule height;  // the robot's rule for z (action_height.hpp); JSON "height" with its fields

  static const ConfigSchema<LearnedPolicyConfig>& schema();  // every field with its JSON name, range and comment
  void read(ConfigReader& reader);
  nlohmann::json to_json() const;
};

struct PolicyDecision {
  MapIndex index;
  Action action;            // world pose with z from action_height
  double estimated_reward = 0.0;  // M's reward of the chosen primitive at the chosen cell
  double score = 0.0;       // what was maximised (reward, or E for `multiple` grasps)
  double best_grasp_reward = 0.0;  // g*
  double best_shift_reward = 0.0;  // s* (0 without shifts)
  bool explored = false;    // a random action of epsilon_greedy
  // With an ActionUncertainty: sigma_a of the chosen cell and its lower bound estimated_reward - alpha sigma_a.
  std::optional<double> sigma;
  double lower_bound = 0.0;
};

// sigma_a of map cells of the state the maps were computed on, for the lower confidence bound.
struct ActionUncertainty {
  double alpha = 1.0;
  int initial_candidates = 16;
  // sigma_a^2 (reward^2) of each cell, in order (e.g. reward_variance_exact on the maps' geometry).
  std::function<std::vector<float>(const std::vector<MapIndex>&)> variance_of;
};

// The maps a learned policy decides on for `observation`: the cells whose centre is in its bin (grown
// by grasp_neighbourhood_cells), through `cache` (recomputed only where the image changed).
const RewardMaps& policy_maps(RewardMapCache& cache, const ManipulationModelHandle& model, const Observation& observation,
                              const LearnedPolicyConfig& config);
// The exact sigma_a of eq. 6 on `maps` of `observation`, for the lower confidence bound with the config's
// alpha; nothing on an observation without variance (a measured image). Refers to its arguments.
std::optional<ActionUncertainty> exact_uncertainty(const ManipulationModelHandle& model, const RewardMaps& maps,
                                                   const Observation& observation, const LearnedPolicyConfig& config);

// Expected number of objects of a grasp with reward (success probability) `reward` at a cell:
// reward x (1 + q), q = p(two or more) / (p(one) + p(two or more)), the type head's share of several
// objects among successful grasps there. The type head has no primitive input, so the primitive enters
// through its reward (before issue 13: p(one) + 2 p(two or more), the same for all four openings).
double expected_objects(double reward, const RewardMaps& maps, int rotation, int v, int u);

// The decision of the header comment on given maps; nothing when the bin looks empty (or no action is
// valid). failed_grasps: grasps not to repeat (step 4). uncertainty: rank by lower confidence bounds
// (header comment); null: by the rewards.
std::optional<PolicyDecision> choose_from_maps(const RewardMaps& maps, const OrthographicImage& image,
                                               const BinGeometry& bin, int bin_index,
                                               const LearnedPolicyConfig& config, std::mt19937_64& rng,
                                               const std::vector<Action>& failed_grasps = {},
                                               const ActionUncertainty* uncertainty = nullptr);

// Distinct good actions of the maps for the planner (planner.hpp): grasps and shifts together (grasps
// only without shifts), best first by reward (the grasp score of the config), near-duplicates suppressed
// (an action of the same kind, grasp or shift, within min_distance_m and min_angle_rad modulo a half
// turn of a better one is skipped; a wider or narrower grasp at the same place counts as the same), until
// pool_factor x count are found or the rewards fall below the config's empty_below_reward; then, with an
// uncertainty, sigma_a of those and the order by lower bound. At most `count` are returned.
struct CandidateSpread {
  double min_distance_m = 0.012;  // about half a 2.5 cm cube: another object, or another side of one
  double min_angle_rad = 0.35;
  int pool_factor = 3;            // candidates found by reward per one returned by lower bound
};
struct RankedAction {
  MapIndex index;
  Action action;
  double reward = 0.0;       // psi
  double sigma = 0.0;        // sigma_a (0 without an uncertainty)
  double lower_bound = 0.0;  // psi - alpha sigma_a
};
std::vector<RankedAction> ranked_actions(const RewardMaps& maps, const OrthographicImage& image, const BinGeometry& bin,
                                         int bin_index, const LearnedPolicyConfig& config, int count,
                                         const CandidateSpread& spread = {},
                                         const std::vector<Action>& failed_grasps = {},
                                         const ActionUncertainty* uncertainty = nullptr);

// True when `action` repeats one of `failed_grasps` in the sense of step 4 (same bin and primitive, near
// in position and yaw modulo a half turn).
bool repeats_failed_grasp(const Action& action, const std::vector<Action>& failed_grasps,
                          const LearnedPolicyConfig& config);

class LearnedPolicy final : public Policy {
 public:
  LearnedPolicy(ManipulationModelHandle model, LearnedPolicyConfig config = {});
  // "single" or "multiple", with "_top_n" or "_epsilon_greedy" appended for those selections.
  std::string name() const override;
  // On the reward maps of the observed image; with the lower confidence bound when it carries a variance.
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override;
  // Remembers failed grasps (forgotten at a successful grasp or a shift in the same bin).
  void observe(const Action& action, const Outcome& outcome) override;
  void reset() override { failed_grasps_.clear(); }
  // The grasps not to repeat (step 4), of every bin, most recent last.
  const std::vector<Action>& failed_grasps() const { return failed_grasps_; }

  const ManipulationModelHandle& model() const { return model_; }
  const LearnedPolicyConfig& config() const { return config_; }
  LearnedPolicyConfig& config() { return config_; }  // e.g. to lower epsilon during collection
  // The last decision (nothing if the last call found the bin empty) and the maps it was made on.
  const std::optional<PolicyDecision>& last_decision() const { return last_decision_; }
  // Only the cells that can matter are computed (cells_in_bin, grown by grasp_neighbourhood_cells); the
  // others are 0.
  const RewardMaps& last_maps() const;
  // What the last decision's maps cost: computed from scratch, or the cells updated.
  RewardMapCache::Update last_map_update() const;

 private:
  ManipulationModelHandle model_;
  LearnedPolicyConfig config_;
  std::optional<PolicyDecision> last_decision_;
  // Per bin the maps of its last state, updated where the next state differs (RewardMapCache).
  std::map<int, RewardMapCache> map_caches_;
  int last_bin_ = -1;
  std::vector<Action> failed_grasps_;  // of every bin, most recent last
};

}  // namespace pickahead
