#pragma once
// When the acting loop predicts the next state instead of measuring it, and what T is conditioned on:
// shared by every ObservationPredictor (the learned T of transition_predictor.hpp and the non-learned
// baselines of baseline_predictors.hpp), so that they are compared under the same rule.

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/prediction/object_removed.hpp"

namespace pickahead {

struct PredictionRule {
  // t of a predicted state is at most this: with K, the robot takes an image at least every K + 1 actions
  // (K actions on predicted states after each image). The paper's fixed-horizon alternative to
  // LoopSettings::image_above_sigma2.
  int max_predicted_steps = 1000000;
  // T's reward condition for grasps: the outcome the robot measured (the gripper knows whether it holds
  // something) instead of M's estimate. Shifts are always conditioned on M's estimate; a choice without
  // an estimate (a baseline policy) is conditioned on the measured outcome.
  bool condition_on_outcome = true;
  // A grasp chosen on a predicted state that failed says the prediction was wrong there: take a new image
  // instead of predicting on.
  bool image_after_failed_blind_grasp = false;

  // True when the state after `choice`, executed from `before` with `outcome`, is to be predicted.
  bool predicts_after(const Observation& before, const Choice& choice, const Outcome& outcome) const {
    if (before.steps_since_image + 1 > max_predicted_steps) return false;
    const bool failed_blind_grasp = before.is_predicted() && is_grasp(choice.action.primitive) && outcome.reward < success_reward_threshold;
    return !(image_after_failed_blind_grasp && failed_blind_grasp);
  }
  // The reward the prediction is conditioned on (see condition_on_outcome).
  double reward_condition(const Choice& choice, const Outcome& outcome) const {
    const bool measured = condition_on_outcome && is_grasp(choice.action.primitive);
    return measured ? outcome.reward : choice.estimated_reward.value_or(outcome.reward);
  }
};

}  // namespace pickahead
