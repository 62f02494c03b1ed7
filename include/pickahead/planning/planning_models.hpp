#pragma once
// What the planner (planner.hpp) plans with: M's candidates (LearnedProposer), T's predictions
// (TransitionPlanningModel) or the simulator itself (SimulatorPlanningModel, the perfect transition model,
// as an upper bound). LibTorch-free header.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/planning/planner.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

// M's distinct best actions by lower bound (ranked_actions) on each state. A state predicted from a
// parent reuses the parent's reward maps where the image did not change (RewardMapCache), so a child
// costs the cells its patch touches. Grasps that failed on the real bin are not proposed again (as the
// learned policy).
class LearnedProposer final : public ActionProposer {
 public:
  LearnedProposer(ManipulationModelHandle model, LearnedPolicyConfig config, CandidateSpread spread = {});
  std::vector<Proposal> propose(const std::vector<Request>& requests, int count) override;
  void observe(const Action& action, const Outcome& outcome) override;
  void reset() override { policy_.reset(); }
  const LearnedPolicyConfig& config() const { return policy_.config(); }

 private:
  LearnedPolicy policy_;  // holds the model and config, and remembers the failed grasps (observe)
  CandidateSpread spread_;
};

// T: each child is the parent's state with T's most probable window patched in and its variance added to
// Sigma^2 (TransitionPredictor::apply), all children of a level in one batched pass. Leaves (never planned
// on) get T's fewest samples: their most probable window is the same, and their Sigma^2 is only pictured.
//
// The planner's patch (planning_patch_config): the loop's, and only changed regions at least 3 window pixels
// wide. M's maps of a child are recomputed where its image changed; T's thin lines of blur over the window
// made that nearly the whole window (20 k of 33 k cells for a grasp in 40 cubes), the opening about 10 k,
// which halves a plan's time (BM_Plan).
TransitionPatchConfig planning_patch_config();

class TransitionPlanningModel final : public PlanningModel {
 public:
  explicit TransitionPlanningModel(TransitionPredictor& predictor) : predictor_(predictor) {}
  std::string name() const override { return "transition"; }
  bool simulates_outcomes() const override { return false; }
  std::vector<Result> expand(const std::vector<Request>& requests) override;

 private:
  TransitionPredictor& predictor_;
};

// The simulator as the transition model: each child is simulated from its parent's saved world state and
// seen by the noise-free camera (a measured state, no Sigma^2); the plan ends with the robot back in the
// state it was in (Robot::save_state / restore_state). Throws std::invalid_argument for a robot without
// saved states (a real robot).
class SimulatorPlanningModel final : public PlanningModel {
 public:
  explicit SimulatorPlanningModel(Robot& robot);
  std::string name() const override { return "simulator"; }
  bool simulates_outcomes() const override { return true; }
  std::shared_ptr<const RobotState> root_world() override;
  std::vector<Result> expand(const std::vector<Request>& requests) override;
  void finish() override;
  long long simulated_actions() const { return simulated_actions_; }

 private:
  Robot& robot_;
  std::shared_ptr<const RobotState> root_;
  long long simulated_actions_ = 0;
};

// T for a planner: a model file, N latent samples, the seed of its samples.
struct PlanningTransition {
  std::string model_path;
  int samples = 20;
  std::uint64_t seed = 0;
};

// A planner and what it plans with, made in one place: M's candidates (LearnedProposer) and T from its
// file (with planning_patch_config), or without `transition` the simulation `robot` itself. The planner
// refers to its parts, so a setup stays where it was made (no copy, no move).
class PlanningSetup {
 public:
  PlanningSetup(ManipulationModelHandle manipulation, LearnedPolicyConfig policy,
                const std::optional<PlanningTransition>& transition, Robot& robot, PlannerConfig config,
                CandidateSpread spread = {});
  PlanningSetup(const PlanningSetup&) = delete;
  PlanningSetup& operator=(const PlanningSetup&) = delete;
  Planner& planner() { return planner_; }
  const PlanningModel& model() const { return *model_; }

 private:
  LearnedProposer proposer_;
  std::unique_ptr<TransitionPredictor> predictor_;  // null when planning with the simulator
  std::unique_ptr<PlanningModel> model_;
  Planner planner_;
};

}  // namespace pickahead
