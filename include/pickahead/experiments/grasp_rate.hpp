#pragma once
// The paper's grasp-rate experiment (IV-B): grasp `grasps` objects out of a bin with `count` objects
// without replacement (grasped objects go to the other bin and stay there); grasp rate = successful
// grasps / grasp attempts. Shifts are allowed and counted, but are not attempts.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/policy.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead {

struct GraspRateConfig {
  int grasps = 15;        // objects to take out per episode
  int max_actions = 40;   // per episode, so that a policy that never succeeds ends
  int episodes = 20;
  std::uint64_t seed = 0; // episode e uses seed + e
  sim::SimConfig sim;     // object set, count and sensor model come from here
};

struct GraspRateEpisode {
  std::uint64_t seed = 0;
  int attempts = 0;
  int successes = 0;
  int shifts = 0;
  int picks = 0;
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

GraspRateResult run_grasp_rate(Policy& policy, const GraspRateConfig& config);

}  // namespace pickahead
