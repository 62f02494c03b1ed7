#pragma once
// The non-learned prediction "object removed": what a successful grasp should leave in a depth window.
// A baseline for the transition model T, in its evaluation (experiments/transition_metrics.hpp) and in
// the acting loop (prediction/baseline_predictors.hpp).

#include <vector>

#include "pickahead/core/types.hpp"

namespace pickahead {

// A reward at or above this is a successful grasp (rewards are 0 or 1 for grasps).
inline constexpr double success_reward_threshold = 0.5;

// Baseline "object removed" (a depth heuristic, not a model): what a successful grasp should leave.
// For a failed grasp (reward < success_reward_threshold) or a shift it returns the before window
// unchanged. For a successful grasp it removes the object between the jaws: starting from the nearest
// (smallest depth) valid pixel among the window's central pixels, it grows a region over 4-neighbours
// whose depth differs from their grown neighbour by less than object_continuity_step_m and that lie
// between the pre-shaped jaws (|x| <= opening/2 + finger thickness) and within object_half_length_m
// along y; the region is filled with the deepest valid depth on its outer boundary ring (what lies
// below the object) or, when the ring has none, the window's deepest depth.
// before_window_m: size_px x size_px, side side_m. Throws std::invalid_argument naming the sizes when
// the window does not have size_px^2 values, and naming the value for size_px < 1 or side_m <= 0.
std::vector<float> object_removed_prediction(const std::vector<float>& before_window_m, int size_px, double side_m,
                                             Primitive primitive, double reward);

// The heuristic's limits, exposed so that tests and captions can name them.
inline constexpr double object_continuity_step_m = 0.004;  // larger depth steps are the object's edge
inline constexpr double object_half_length_m = 0.035;      // along gripper y, from the window centre

}  // namespace pickahead
