#pragma once
// The collection's policy: epsilon-greedy around the greedy learned policy. Internal to src/learning.

#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/learning/collector.hpp"

namespace pickahead::collection {

// epsilon-greedy around the greedy learned policy, with the collection's own random actions (over the
// whole bin, shifts among them), epsilon from the schedule at the current action count.
class ExploringPolicy final : public Policy {
 public:
  ExploringPolicy(LearnedPolicy& greedy, const CollectConfig& config, const std::int64_t& actions, double& policy_s)
      : greedy_(greedy), config_(config), actions_(actions), policy_s_(policy_s) {}
  std::string name() const override { return "epsilon_greedy"; }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override;
  // Random actions too: a failed grasp is not repeated by the greedy one (learned_policy.hpp).
  void observe(const Action& action, const Outcome& outcome) override { greedy_.observe(action, outcome); }
  void reset() override { greedy_.reset(); }

  double epsilon() const { return config_.epsilon_at(actions_); }
  bool last_was_random() const { return last_was_random_; }
  bool last_explored_primitive() const { return last_explored_primitive_; }

 private:
  LearnedPolicy& greedy_;
  const CollectConfig& config_;
  const std::int64_t& actions_;
  double& policy_s_;
  bool last_was_random_ = false;
  bool last_explored_primitive_ = false;
};

}  // namespace pickahead::collection
