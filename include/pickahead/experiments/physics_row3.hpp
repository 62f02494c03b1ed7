#pragma once
// The row3 part of `experiment physics` (physics_check.hpp), which needs M: in three cubes touching in
// a row against a wall, M's best grasps by psi on the first image should fail (greedy must shift or fail
// first, as in the paper), and once the middle cube is shifted away from the wall, grasping it should
// succeed. Judged by where the cubes end up: evaluation only.

#include <cstdint>
#include <vector>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/experiments/physics_check.hpp"
#include "pickahead/learning/collector.hpp"

namespace pickahead {

struct Row3PhysicsConfig {
  std::uint64_t seed = 2000;
  int scenes = 30;       // row3 scenes, seeds seed, seed + 1, ...
  int top_grasps = 5;    // M's best grasps by psi tried on each first image (from it, the world restored)
  sim::SimConfig sim;    // physics and camera; the scene is row3, the images measured (sensor model on)
  // The shift reward as the collection computes it (CollectConfig's, the one place of its defaults).
  double shift_reward_radius_m = CollectConfig{}.shift_reward_radius_m;
  double shift_reward_noise_margin = CollectConfig{}.shift_reward_noise_margin;
};

struct Row3Physics {
  int top_grasp_trials = 0, top_grasp_successes = 0;  // a success: the grasp held something
  int shifts = 0, grasps_after_shift = 0;             // grasps of the shifted middle cube that carried it off
  std::vector<double> middle_moved_m;                 // how far each shift moved the middle cube away from the wall
  // The change of M's best grasp reward near a shift (shift_reward before its margin and clamp), on
  // measured images: between two images of the unchanged scene (noise alone), for shifts that moved
  // nothing (on the empty floor), and for the middle cube's shift when the grasp after it carried it off.
  std::vector<double> noise_change, nothing_change, freed_change;
  double noise_margin = 0.0;  // the margin the rewards below use

  std::vector<PhysicsFigure> figures() const;
  nlohmann::json to_json() const;
};

// `progress` as in run_physics_check, once per scene.
Row3Physics check_row3_physics(const Row3PhysicsConfig& config, const ManipulationModelHandle& manipulation,
                               const LearnedPolicyConfig& policy, const PhysicsProgress& progress = {});

}  // namespace pickahead
