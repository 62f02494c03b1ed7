#pragma once
// Non-learned predictors of the next state for the acting loop, to measure what a learned transition
// model T is worth in the closed loop rather than assume it:
//  - nothing_changes: the state after an action is the state before it (the image is not touched);
//  - object_removed: a successful grasp removes the object between the jaws (object_removed.hpp) from
//    the action's 64 x 64 window; failed grasps and shifts change nothing.
// Both predict no variance (Sigma^2 stays as it was: zero), so sigma_a is 0 and the loop's
// image_above_sigma2 never triggers: they run with the fixed horizon of their PredictionRule.
// LibTorch-free header.

#include <optional>
#include <string>

#include "pickahead/core/named_values.hpp"
#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/prediction/prediction_rule.hpp"

namespace pickahead {

enum class BaselinePrediction : std::uint8_t { nothing_changes, object_removed };

// "nothing" and "removed" (the CLI's --transition names); throw std::invalid_argument naming the value.
const NamedValues<BaselinePrediction>& baseline_prediction_names();
std::string to_string(BaselinePrediction prediction);
BaselinePrediction baseline_prediction_from_string(const std::string& name);
bool is_baseline_prediction_name(const std::string& name);

class BaselineStatePredictor final : public ObservationPredictor {
 public:
  BaselineStatePredictor(BaselinePrediction prediction, PredictionRule rule) : prediction_(prediction), rule_(rule) {}
  std::optional<Observation> predict(const Observation& before, const Choice& choice, const Outcome& outcome) override;

 private:
  BaselinePrediction prediction_;
  PredictionRule rule_;
};

}  // namespace pickahead
