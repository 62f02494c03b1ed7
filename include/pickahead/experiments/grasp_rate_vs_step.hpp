#pragma once
// The threshold sigma_image^2 from data, as the paper derives it (IV-B, Fig. 7, eq. 9): grasp `grasps`
// objects out of a bin of `count` without replacement (bin 0 only), acting several times per image. After
// each measured image a horizon H is drawn uniformly from [min_horizon, max_horizon]; the robot acts on
// the image (t = 0), then H more times on states predicted by the transition model T (t = 1 .. H), then
// takes a new image. The learned policy (`single` by default) ranks by the lower confidence bound
// psi - alpha sigma_a on predicted states; T is conditioned on the grasp outcome the gripper measured
// (PredictionRule::condition_on_outcome; shifts on M's estimate). A step is the t of the state an
// action was chosen on; shifts advance t but are not grasp attempts.
//
// For every grasp chosen on a predicted state it also measures sigma_a^2 in the other forms
// (prediction_step_analysis.hpp): eq. 8 as written, the original's shortcut, and a Monte-Carlo
// reference: N particle images are kept beside the most probable state, particle i patched at each step
// with T's sample i (sample 0 is the most probable, i.e. the state itself), and the reference is the
// mean over the N - 1 random particles of (psi_i - psi_0)^2 at the chosen action, the analogue of eq. 5
// one level up. The particles' windows are T's samples for the most probable state's window (T is not
// run again on each particle), so the reference propagates T's sigma_s, not the drift of the particles.
// LibTorch-free header.

#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/experiments/prediction_step_analysis.hpp"
#include "pickahead/experiments/random_horizon.hpp"
#include "pickahead/models/transition_model_handle.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

struct GraspRateVsStepConfig {
  int grasps = 15;         // successful grasps per episode (the paper's 15 of 25)
  int max_actions = 60;    // executed per episode, so that an episode that never succeeds ends
  int episodes = 20;
  std::uint64_t seed = 0;  // episode e uses scene seed + e
  // Resume: episodes before this one are not run (each episode depends on its seed alone, so the rest
  // gives the records an uninterrupted run would have).
  int first_episode = 0;
  int object_count = 25;   // objects in bin 0 at the start, for the objects left per step
  int min_horizon = 1;     // H uniform in [min_horizon, max_horizon] (the 1 - 11)
  int max_horizon = 11;
  int samples = 20;        // N of eq. 5, also the Monte-Carlo particles
  bool sigma_forms = true; // measure the other sigma_a forms and the Monte-Carlo reference
  // psi of every grasp on the true state too (Robot::ground_truth_image: the simulation's depth image
  // without the sensor model, no robot time, the scene untouched), for the calibration of sigma_a
  // (sigma_calibration); on measured states it shows what the sensor model alone changes.
  bool record_truth = false;
  LearnedPolicyConfig policy;  // `single`, greedy, lower confidence bound with policy.lcb_alpha
  StepAnalysisConfig analysis; // its alpha is set from policy.lcb_alpha
};

struct GraspRateVsStepResult;

struct GraspRateVsStepProgress {
  int episode = 0;  // done (counting those before first_episode)
  int episodes = 0;
  int attempts = 0;  // grasp attempts so far (this run)
  double elapsed_s = 0.0;
  const GraspRateVsStepResult* so_far = nullptr;  // the records and counts of this run so far (no analysis yet)
};

struct GraspRateVsStepResult {
  std::vector<StepRecord> records;  // every executed grasp
  int episodes = 0, actions = 0, images = 0, shifts = 0, physics_resets = 0;
  PredictionStepAnalysis analysis;
  // analysis.to_json() with the counts above.
  nlohmann::json to_json() const;
};

// Runs the episodes on fresh robots of `robots`; `on_episode` (optional) after each.
GraspRateVsStepResult run_grasp_rate_vs_step(const RobotFactory& robots, const ManipulationModelHandle& manipulation,
                                             const TransitionModelHandle& transition,
                                             const GraspRateVsStepConfig& config,
                                             const std::function<void(const GraspRateVsStepProgress&)>& on_episode = {});

}  // namespace pickahead
