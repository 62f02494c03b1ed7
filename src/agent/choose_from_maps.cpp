// The decision on the maps of one image (learned_policy.hpp's steps 1-5) and the ranked candidates
// that the planner expands.
#include "pickahead/agent/learned_policy.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "map_candidates.hpp"

namespace pickahead {

namespace {

using map_candidates::Candidate;
using map_candidates::Found;
using map_candidates::Validator;
using map_candidates::best_valid;
using map_candidates::collect;
using map_candidates::heap_less;
using map_candidates::index_of_offset;
using map_candidates::neighbourhood_reward;
using map_candidates::settle;
using map_candidates::single_score;

}  // namespace

double expected_objects(double reward, const RewardMaps& maps, int rotation, int v, int u) {
  const double one = maps.type_probability(rotation, GraspType::one_object, v, u);
  const double several = maps.type_probability(rotation, GraspType::two_or_more, v, u);
  const double share = one + several > 0.0 ? several / (one + several) : 0.0;
  return reward * (1.0 + share);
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

}  // namespace pickahead
