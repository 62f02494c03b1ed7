#include "pickahead/agent/learned_policy.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "pickahead/rewards/reward_uncertainty.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {

namespace {

constexpr int max_top_n = 10000;
constexpr int max_attempts = 1000000;
constexpr int max_height_evaluations_limit = 1000000;
constexpr int max_remembered_failures = 1000;
constexpr int max_neighbourhood_cells = 8;
constexpr double max_lcb_alpha = 100.0;

struct Candidate {
  float score = 0.0f;
  float tie = 0.0f;       // secondary key
  std::uint32_t flat = 0; // offset into maps.rewards: ((r * 6 + primitive) * rows + v) * cols + u
};

// Heap order: larger score first, then larger tie, then the smaller offset (deterministic).
bool heap_less(const Candidate& a, const Candidate& b) {
  if (a.score != b.score) return a.score < b.score;
  if (a.tie != b.tie) return a.tie < b.tie;
  return a.flat > b.flat;
}

MapIndex index_of_offset(const RewardMapGeometry& g, std::uint32_t flat) {
  MapIndex index;
  index.u = static_cast<int>(flat % static_cast<std::uint32_t>(g.cols));
  flat /= static_cast<std::uint32_t>(g.cols);
  index.v = static_cast<int>(flat % static_cast<std::uint32_t>(g.rows));
  flat /= static_cast<std::uint32_t>(g.rows);
  index.primitive = primitive_from_index(static_cast<int>(flat % primitive_count));
  index.rotation = static_cast<int>(flat / primitive_count);
  return index;
}

// Validity of map actions (header comment, step 1), with a bounded number of height evaluations.
class Validator {
 public:
  Validator(const RewardMaps& maps, const OrthographicImage& image, const BinGeometry& bin, int bin_index,
            const LearnedPolicyConfig& config, const std::vector<Action>& failed_grasps)
      : maps_(maps), image_(image), bin_(bin), bin_index_(bin_index), config_(config), failed_grasps_(failed_grasps) {
    const auto& g = maps.geometry;
    inside_.assign(static_cast<std::size_t>(g.rotations()) * g.rows * g.cols, 0);
    // Only computed cells can be valid (maps computed on the bin's cells hold every inside cell); maps
    // that do not say which cells they hold hold all.
    const CellBlocks blocks = maps.computed.empty() ? all_cell_blocks(g) : maps.computed;
    for (int r = 0; r < g.rotations() && r < static_cast<int>(blocks.size()); ++r) {
      const CellBlock& block = blocks[static_cast<std::size_t>(r)];
      for (int v = block.v_begin; v < block.v_end; ++v) {
        for (int u = block.u_begin; u < block.u_end; ++u) {
          const Pose p = g.pose(image, r, v, u);
          inside_[cell(r, v, u)] = bin.contains_xy(p.x, p.y) ? 1 : 0;
        }
      }
    }
  }

  bool inside(int r, int v, int u) const { return inside_[cell(r, v, u)] != 0; }

  // The action when valid, with z from action_height.
  std::optional<Action> valid_action(const MapIndex& index) {
    if (!inside(index.rotation, index.v, index.u)) return std::nullopt;
    Action action;
    action.pose = maps_.geometry.pose(image_, index.rotation, index.v, index.u);
    action.primitive = index.primitive;
    action.bin = bin_index_;
    action.pose.z = 0.0;  // below the wall tops: the geometric check alone
    if (repeats_failed_grasp(action, failed_grasps_, config_)) return std::nullopt;
    if (fingers_hit_wall(action, bin_, config_.wall_margin_m)) {
      if (height_evaluations_ >= config_.max_height_evaluations) return std::nullopt;
      ++height_evaluations_;
      action.pose.z = height_of(action);
      if (fingers_hit_wall(action, bin_, config_.wall_margin_m)) return std::nullopt;
      return action;
    }
    action.pose.z = height_of(action);
    return action;
  }

 private:
  std::size_t cell(int r, int v, int u) const {
    const auto& g = maps_.geometry;
    return (static_cast<std::size_t>(r) * g.rows + static_cast<std::size_t>(v)) * g.cols + static_cast<std::size_t>(u);
  }
  double height_of(const Action& action) const {
    return action_height(image_, action.pose.x, action.pose.y, action.pose.a, action.primitive, config_.height);
  }

  const RewardMaps& maps_;
  const OrthographicImage& image_;
  const BinGeometry& bin_;
  int bin_index_;
  const LearnedPolicyConfig& config_;
  const std::vector<Action>& failed_grasps_;
  std::vector<std::uint8_t> inside_;
  int height_evaluations_ = 0;
};

struct Found {
  MapIndex index;
  Action action;
  Candidate candidate;
  std::optional<float> sigma;  // sigma_a, settled only with an ActionUncertainty
  double lower_bound = 0.0;    // score - alpha sigma_a (the score without uncertainty)
  double reward_lower_bound = 0.0;  // the cell's own reward - alpha sigma_a (its reward without uncertainty)
};

// Candidates of the given primitives over the cells inside the bin; `score` maps (index, reward) to
// (score, tie) or nothing to skip the candidate.
template <typename Score>
std::vector<Candidate> collect(const RewardMaps& maps, const Validator& validator, int first_primitive,
                               int primitive_end, Score&& score) {
  const auto& g = maps.geometry;
  std::vector<Candidate> candidates;
  for (int r = 0; r < g.rotations(); ++r) {
    for (int v = 0; v < g.rows; ++v) {
      for (int u = 0; u < g.cols; ++u) {
        if (!validator.inside(r, v, u)) continue;
        for (int p = first_primitive; p < primitive_end; ++p) {
          const std::size_t flat = maps.offset(r, p, primitive_count, v, u);
          Candidate c;
          c.flat = static_cast<std::uint32_t>(flat);
          if (!score(r, p, v, u, maps.rewards[flat], c)) continue;
          candidates.push_back(c);
        }
      }
    }
  }
  return candidates;
}

// sigma_a of found[from..] in one call of the uncertainty, and their lower bounds.
void settle(std::vector<Found>& found, std::size_t from, const RewardMaps& maps, const ActionUncertainty& uncertainty) {
  std::vector<MapIndex> cells;
  for (std::size_t i = from; i < found.size(); ++i) cells.push_back(found[i].index);
  if (cells.empty()) return;
  const std::vector<float> variances = uncertainty.variance_of(cells);
  if (variances.size() != cells.size()) {
    throw std::logic_error("ActionUncertainty::variance_of returned " + std::to_string(variances.size()) +
                           " variances for " + std::to_string(cells.size()) + " cells");
  }
  for (std::size_t i = from; i < found.size(); ++i) {
    Found& f = found[i];
    f.sigma = std::sqrt(std::max(0.0f, variances[i - from]));
    f.lower_bound = f.candidate.score - uncertainty.alpha * *f.sigma;
    f.reward_lower_bound = maps.reward(f.index) - uncertainty.alpha * *f.sigma;
  }
}

// Pops candidates best first until `wanted` valid ones are found (the header comment's steps 2 and 4).
// With an uncertainty: until the `wanted` best lower bounds are proven (the next candidate's score, an
// upper bound of its lower bound, is not above the wanted-th best), or, with `accept`, until `wanted`
// candidates that `accept` takes are found (in score order).
std::vector<Found> best_valid(std::vector<Candidate> candidates, const RewardMaps& maps, Validator& validator,
                              int wanted, const ActionUncertainty* uncertainty = nullptr,
                              const std::function<bool(const Found&)>& accept = {}) {
  const auto wanted_count = static_cast<std::size_t>(wanted);
  std::vector<Found> found;
  std::make_heap(candidates.begin(), candidates.end(), heap_less);
  auto end = candidates.end();
  // Pops until `count` valid candidates are found or none are left.
  const auto pop_valid = [&](std::size_t count) {
    while (end != candidates.begin() && found.size() < count) {
      std::pop_heap(candidates.begin(), end, heap_less);
      --end;
      const Candidate& c = *end;
      const MapIndex index = index_of_offset(maps.geometry, c.flat);
      if (auto action = validator.valid_action(index)) {
        const double reward = maps.reward(index);
        found.push_back({index, *action, c, std::nullopt, c.score, reward});
      }
    }
  };
  if (uncertainty == nullptr) {
    pop_valid(wanted_count);
    return found;
  }
  std::size_t block = static_cast<std::size_t>(std::max(1, uncertainty->initial_candidates));
  while (true) {
    const std::size_t from = found.size();
    pop_valid(from + block);
    settle(found, from, maps, *uncertainty);
    if (accept) {
      std::erase_if(found, [&](const Found& f) { return !accept(f); });
      if (found.size() >= wanted_count) break;
    } else {
      // Stable: equal lower bounds keep the order of their scores.
      std::stable_sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.lower_bound > b.lower_bound; });
      if (found.size() >= wanted_count && end != candidates.begin() &&
          candidates.front().score <= found[wanted_count - 1].lower_bound) {
        break;
      }
    }
    if (end == candidates.begin()) break;
    block *= 2;
  }
  if (found.size() > wanted_count) found.resize(wanted_count);
  return found;
}

bool single_score(int, int, int, int, float reward, Candidate& c) {
  c.score = reward;
  return true;
}

// The reward statistic over the k-neighbourhood of a cell (clipped at the map's border).
float neighbourhood_reward(const RewardMaps& maps, int r, int p, int v, int u, int k, bool minimum) {
  const auto& g = maps.geometry;
  float sum = 0.0f, lowest = 1.0f;
  int count = 0;
  for (int dv = -k; dv <= k; ++dv) {
    for (int du = -k; du <= k; ++du) {
      const int vv = v + dv, uu = u + du;
      if (vv < 0 || uu < 0 || vv >= g.rows || uu >= g.cols) continue;
      const float reward = maps.rewards[maps.offset(r, p, primitive_count, vv, uu)];
      sum += reward;
      lowest = std::min(lowest, reward);
      ++count;
    }
  }
  return minimum ? lowest : sum / static_cast<float>(count);
}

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

double expected_objects(double reward, const RewardMaps& maps, int rotation, int v, int u) {
  const double one = maps.type_probability(rotation, GraspType::one_object, v, u);
  const double several = maps.type_probability(rotation, GraspType::two_or_more, v, u);
  const double share = one + several > 0.0 ? several / (one + several) : 0.0;
  return reward * (1.0 + share);
}

bool repeats_failed_grasp(const Action& action, const std::vector<Action>& failed_grasps,
                          const LearnedPolicyConfig& config) {
  if (config.failed_grasp_radius_m <= 0.0 || !is_grasp(action.primitive)) return false;
  for (const Action& failed : failed_grasps) {
    if (failed.bin != action.bin || failed.primitive != action.primitive) continue;
    if (std::hypot(failed.pose.x - action.pose.x, failed.pose.y - action.pose.y) > config.failed_grasp_radius_m) continue;
    // Yaw difference modulo a half turn, in [0, pi / 2].
    const double turn = std::abs(std::remainder(failed.pose.a - action.pose.a, std::numbers::pi));
    if (turn <= config.failed_grasp_angle_rad) return true;
  }
  return false;
}

std::optional<PolicyDecision> choose_from_maps(const RewardMaps& maps, const OrthographicImage& image,
                                               const BinGeometry& bin, int bin_index,
                                               const LearnedPolicyConfig& config, std::mt19937_64& rng,
                                               const std::vector<Action>& failed_grasps,
                                               const ActionUncertainty* uncertainty) {
  const auto& g = maps.geometry;
  if (g.rotations() == 0 || g.rows == 0 || g.cols == 0) return std::nullopt;
  Validator validator(maps, image, bin, bin_index, config, failed_grasps);
  const int wanted = config.selection == ActionSelection::top_n ? std::max(1, config.top_n) : 1;

  // Step 2: the best valid grasp (by reward, or its neighbourhood's) and shift.
  const int k = config.grasp_neighbourhood_cells;
  const bool minimum = config.grasp_neighbourhood_statistic == NeighbourhoodStatistic::min;
  const auto grasp_score = [&](int r, int p, int v, int u, float reward, Candidate& c) {
    c.score = k > 0 ? neighbourhood_reward(maps, r, p, v, u, k, minimum) : reward;
    c.tie = reward;
    return true;
  };
  // The primitive indices [begin, end) looked at: all (shifts if enabled), or only_primitive alone.
  const int only = config.only_primitive;
  const bool only_grasp = only >= 0 && only < grasp_primitive_count;
  const bool only_shift = only >= grasp_primitive_count;
  const int grasp_begin = only_grasp ? only : 0;
  const int grasp_end = only_grasp ? only + 1 : only_shift ? 0 : grasp_primitive_count;
  const int shift_begin = only_shift ? only : grasp_primitive_count;
  const int shift_end = only_shift ? only + 1 : (config.shifts && !only_grasp) ? primitive_count : grasp_primitive_count;
  std::vector<Candidate> grasps;
  if (grasp_begin < grasp_end) grasps = collect(maps, validator, grasp_begin, grasp_end, grasp_score);
  const auto best_grasps =
      best_valid(grasps, maps, validator, config.objective == GraspObjective::single ? wanted : 1, uncertainty);
  std::vector<Found> best_shifts;
  if (shift_begin < shift_end) {
    best_shifts = best_valid(collect(maps, validator, shift_begin, shift_end, single_score), maps, validator, wanted,
                             uncertainty);
  }
  // The thresholds below compare rewards (lower bounds with an uncertainty): the best-ranked grasp's own.
  const double g_best = best_grasps.empty() ? 0.0 : best_grasps.front().reward_lower_bound;
  const double s_best = best_shifts.empty() ? 0.0 : best_shifts.front().reward_lower_bound;

  // Step 3: grasp, shift or empty.
  bool shift = false;
  if (best_grasps.empty() && best_shifts.empty()) return std::nullopt;
  if (best_grasps.empty() || g_best < config.shift_below_grasp_reward) {
    if (!best_shifts.empty() && s_best >= config.empty_below_reward) {
      shift = true;
    } else if (best_grasps.empty() || g_best < config.empty_below_reward) {
      return std::nullopt;
    }
  }

  // Step 4: the candidates of the chosen kind, best first.
  std::vector<Found> ranked;
  if (shift) {
    ranked = best_shifts;
  } else if (config.objective == GraspObjective::multiple) {
    const auto multiple_score = [&](int r, int, int v, int u, float reward, Candidate& c) {
      if (reward < config.multiple_min_grasp_reward) return false;
      c.score = static_cast<float>(expected_objects(reward, maps, r, v, u));
      c.tie = reward;
      return true;
    };
    // With an uncertainty a grasp counts as succeeding when its lower bound reaches the threshold.
    const auto succeeds = [&](const Found& f) { return f.reward_lower_bound >= config.multiple_min_grasp_reward; };
    ranked = best_valid(collect(maps, validator, grasp_begin, grasp_end, multiple_score), maps, validator, wanted,
                        uncertainty, uncertainty ? std::function<bool(const Found&)>(succeeds) : nullptr);
    if (ranked.empty()) ranked = best_valid(grasps, maps, validator, wanted, uncertainty);
  } else {
    ranked = best_grasps;
  }
  if (ranked.empty()) return std::nullopt;

  // Step 5: selection.
  PolicyDecision decision;
  decision.best_grasp_reward = g_best;
  decision.best_shift_reward = s_best;
  const Found* chosen = &ranked.front();
  std::optional<Found> random_choice;
  if (config.selection == ActionSelection::top_n) {
    std::uniform_int_distribution<std::size_t> pick(0, ranked.size() - 1);
    chosen = &ranked[pick(rng)];
  } else if (config.selection == ActionSelection::epsilon_greedy) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (unit(rng) < config.epsilon) {
      const int primitives = config.shifts ? primitive_count : grasp_primitive_count;
      std::uniform_int_distribution<int> rotation(0, g.rotations() - 1), row(0, g.rows - 1), col(0, g.cols - 1),
          primitive(0, primitives - 1);
      for (int attempt = 0; attempt < config.random_attempts && !random_choice; ++attempt) {
        MapIndex index;
        index.rotation = rotation(rng);
        index.v = row(rng);
        index.u = col(rng);
        index.primitive = primitive_from_index(primitive(rng));
        if (!validator.inside(index.rotation, index.v, index.u)) continue;
        if (auto action = validator.valid_action(index)) {
          Candidate c;
          c.score = maps.reward(index);
          c.flat = static_cast<std::uint32_t>(
              maps.offset(index.rotation, index_of(index.primitive), primitive_count, index.v, index.u));
          random_choice = Found{index, *action, c, std::nullopt, c.score, c.score};
        }
      }
      if (random_choice) {
        chosen = &*random_choice;
        decision.explored = true;
      }
    }
  }
  if (uncertainty != nullptr && !chosen->sigma) {  // an explored action: its sigma_a too
    std::vector<Found> one{*chosen};
    settle(one, 0, maps, *uncertainty);
    random_choice = one.front();
    chosen = &*random_choice;
  }
  decision.index = chosen->index;
  decision.action = chosen->action;
  decision.estimated_reward = maps.reward(chosen->index);
  decision.score = chosen->candidate.score;
  if (chosen->sigma) decision.sigma = *chosen->sigma;
  decision.lower_bound = chosen->reward_lower_bound;
  return decision;
}

std::vector<RankedAction> ranked_actions(const RewardMaps& maps, const OrthographicImage& image, const BinGeometry& bin,
                                         int bin_index, const LearnedPolicyConfig& config, int count,
                                         const CandidateSpread& spread, const std::vector<Action>& failed_grasps,
                                         const ActionUncertainty* uncertainty) {
  const auto& g = maps.geometry;
  if (count <= 0 || g.rotations() == 0 || g.rows == 0 || g.cols == 0) return {};
  Validator validator(maps, image, bin, bin_index, config, failed_grasps);
  const int k = config.grasp_neighbourhood_cells;
  const bool minimum = config.grasp_neighbourhood_statistic == NeighbourhoodStatistic::min;
  std::vector<Candidate> candidates = collect(maps, validator, 0, config.shifts ? primitive_count : grasp_primitive_count,
                                              [&](int r, int p, int v, int u, float reward, Candidate& c) {
                                                c.score = p < grasp_primitive_count && k > 0
                                                              ? neighbourhood_reward(maps, r, p, v, u, k, minimum)
                                                              : reward;
                                                c.tie = reward;
                                                return c.score >= config.empty_below_reward;
                                              });
  const auto near = [&](const Found& a, const Action& b) {
    if (is_grasp(a.action.primitive) != is_grasp(b.primitive)) return false;
    if (std::hypot(a.action.pose.x - b.pose.x, a.action.pose.y - b.pose.y) > spread.min_distance_m) return false;
    return std::abs(std::remainder(a.action.pose.a - b.pose.a, std::numbers::pi)) <= spread.min_angle_rad;
  };
  const std::size_t pool = static_cast<std::size_t>(count) * static_cast<std::size_t>(std::max(1, spread.pool_factor));
  std::vector<Found> found;
  std::make_heap(candidates.begin(), candidates.end(), heap_less);
  for (auto end = candidates.end(); end != candidates.begin() && found.size() < pool;) {
    std::pop_heap(candidates.begin(), end, heap_less);
    --end;
    const Candidate& c = *end;
    const MapIndex index = index_of_offset(g, c.flat);
    const auto action = validator.valid_action(index);
    if (!action) continue;
    if (std::any_of(found.begin(), found.end(), [&](const Found& f) { return near(f, *action); })) continue;
    const double reward = maps.reward(index);
    found.push_back({index, *action, c, std::nullopt, c.score, reward});
  }
  if (uncertainty != nullptr) {
    settle(found, 0, maps, *uncertainty);
    std::stable_sort(found.begin(), found.end(),
                     [](const Found& a, const Found& b) { return a.reward_lower_bound > b.reward_lower_bound; });
  }
  if (found.size() > static_cast<std::size_t>(count)) found.resize(static_cast<std::size_t>(count));
  std::vector<RankedAction> ranked;
  for (const Found& f : found) {
    ranked.push_back({f.index, f.action, maps.reward(f.index), f.sigma.value_or(0.0f), f.reward_lower_bound});
  }
  return ranked;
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
