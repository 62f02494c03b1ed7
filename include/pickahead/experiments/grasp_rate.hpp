#pragma once
// The paper's grasp-rate experiment (IV-B): grasp `grasps` objects out of a bin with `count` objects
// without replacement (grasped objects go to the other bin and stay there); grasp rate = successful
// grasps / grasp attempts. Shifts are allowed and counted, but are not attempts. Each episode is the
// acting loop (agent/acting_loop.hpp) on bin 0 of a fresh robot.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/agent/policy.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

// One executed grasp of the experiment, for logging and pictures of what went wrong.
struct GraspAttempt {
  std::uint64_t episode_seed = 0;
  int action_index = 0;                   // executed actions (grasps and shifts) before it in the episode
  const OrthographicImage* image = nullptr;  // the image the policy chose from
  Action action;
  Outcome outcome;
  std::optional<double> estimated_reward;  // the policy's, when it has one
};

struct GraspRateEpisode;

struct GraspRateConfig {
  int grasps = 15;        // objects to take out per episode
  int max_actions = 40;   // executed per episode, so that a policy that never succeeds ends
  int episodes = 20;
  std::uint64_t seed = 0; // episode e uses a robot made for scene seed + e
  std::function<void(const GraspAttempt&)> on_grasp;  // optional: called after every executed grasp
  std::function<void(const GraspRateEpisode&)> on_episode;  // optional: after every episode (progress)
};

struct GraspRateEpisode {
  std::uint64_t seed = 0;
  int attempts = 0;
  int successes = 0;
  int shifts = 0;
  int picks = 0;
  int physics_resets = 0;  // actions after which the simulation was restored (counted as they came)
  double grasp_rate() const { return attempts ? static_cast<double>(successes) / attempts : 0.0; }
};

struct GraspRateResult {
  std::string policy;
  std::vector<GraspRateEpisode> episodes;
  int attempts() const;
  int successes() const;
  double grasp_rate() const;  // pooled over all attempts
  nlohmann::json to_json() const;  // includes the per-episode mean and standard error
};

// The paper's grasp-rate setting in the acting loop: bin 0 only (without replacement: the grasped
// objects stay in the other bin), stop after `grasps` successes or `max_actions` executed actions.
LoopSettings grasp_rate_loop_settings(int grasps, int max_actions);

// The object set, count and camera come with the robots.
GraspRateResult run_grasp_rate(const RobotFactory& robots, Policy& policy, const GraspRateConfig& config);

// A picture of a grasp: the depth image around it, turned so that the fingers close horizontally, in
// grey, with the two fingers at the pre-shaped opening drawn as red outlines and the gripper centre in
// green. `side_m` square, `size_px` pixels.
RgbImage grasp_picture(const OrthographicImage& image, const Action& grasp, double side_m = 0.12, int size_px = 120);

}  // namespace pickahead
