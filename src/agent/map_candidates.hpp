#pragma once
// The candidate search over M's reward maps that choose_from_maps and ranked_actions share: which map
// actions are valid, candidates best first, and their sigma_a and lower bounds. Internal to src/agent.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/robot/action_height.hpp"

namespace pickahead::map_candidates {

struct Candidate {
  float score = 0.0f;
  float tie = 0.0f;       // secondary key
  std::uint32_t flat = 0; // offset into maps.rewards: ((r * 6 + primitive) * rows + v) * cols + u
};

// Heap order: larger score first, then larger tie, then the smaller offset (deterministic).
bool heap_less(const Candidate& a, const Candidate& b);

// The cell of an offset into maps.rewards.
MapIndex index_of_offset(const RewardMapGeometry& g, std::uint32_t flat);

// Validity of map actions (header comment, step 1), with a bounded number of height evaluations.
class Validator {
 public:
  Validator(const RewardMaps& maps, const OrthographicImage& image, const BinGeometry& bin, int bin_index,
            const LearnedPolicyConfig& config, const std::vector<Action>& failed_grasps);

  bool inside(int r, int v, int u) const { return inside_[cell(r, v, u)] != 0; }

  // The action when valid, with z from action_height.
  std::optional<Action> valid_action(const MapIndex& index);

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
void settle(std::vector<Found>& found, std::size_t from, const RewardMaps& maps, const ActionUncertainty& uncertainty);

// Pops candidates best first until `wanted` valid ones are found (the header comment's steps 2 and 4).
// With an uncertainty: until the `wanted` best lower bounds are proven (the next candidate's score, an
// upper bound of its lower bound, is not above the wanted-th best), or, with `accept`, until `wanted`
// candidates that `accept` takes are found (in score order).
std::vector<Found> best_valid(std::vector<Candidate> candidates, const RewardMaps& maps, Validator& validator,
                              int wanted, const ActionUncertainty* uncertainty = nullptr,
                              const std::function<bool(const Found&)>& accept = {});

// Scores a candidate by its reward.
bool single_score(int, int, int, int, float reward, Candidate& c);

// The reward statistic over the k-neighbourhood of a cell (clipped at the map's border).
float neighbourhood_reward(const RewardMaps& maps, int r, int p, int v, int u, int k, bool minimum);

}  // namespace pickahead::map_candidates
