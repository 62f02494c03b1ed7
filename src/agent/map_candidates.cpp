#include "map_candidates.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "pickahead/robot/gripper.hpp"

namespace pickahead {

namespace map_candidates {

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

Validator::Validator(const RewardMaps& maps, const OrthographicImage& image, const BinGeometry& bin, int bin_index,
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

std::optional<Action> Validator::valid_action(const MapIndex& index) {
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
                              int wanted, const ActionUncertainty* uncertainty,
                              const std::function<bool(const Found&)>& accept) {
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

}  // namespace map_candidates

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

}  // namespace pickahead
