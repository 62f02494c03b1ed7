#include "pickahead/prediction/baseline_predictors.hpp"

#include <stdexcept>

#include "pickahead/prediction/object_removed.hpp"
#include "pickahead/models/model_input.hpp"
#include "pickahead/models/transition_config.hpp"

namespace pickahead {

const NamedValues<BaselinePrediction>& baseline_prediction_names() {
  static const NamedValues<BaselinePrediction> names(
      "baseline prediction",
      {{BaselinePrediction::nothing_changes, "nothing"}, {BaselinePrediction::object_removed, "removed"}});
  return names;
}

std::string to_string(BaselinePrediction prediction) { return baseline_prediction_names().name(prediction); }

BaselinePrediction baseline_prediction_from_string(const std::string& name) {
  return baseline_prediction_names().parse(name);
}

bool is_baseline_prediction_name(const std::string& name) { return baseline_prediction_names().contains(name); }

std::optional<Observation> BaselineStatePredictor::predict(const Observation& before, const Choice& choice,
                                                          const Outcome& outcome) {
  if (!rule_.predicts_after(before, choice, outcome)) return std::nullopt;
  Observation after = before;
  if (prediction_ == BaselinePrediction::object_removed) {
    // The same window as T's, so that both are judged on the same pixels.
    const WindowPose pose = action_window_pose(after.image, choice.action.pose);
    const std::vector<float> window = crop_window(after.image, pose, transition_window_side_m, transition_window_px);
    const std::vector<float> removed =
        object_removed_prediction(window, transition_window_px, transition_window_side_m, choice.action.primitive,
                                  rule_.reward_condition(choice, outcome));
    // Only the pixels the heuristic changed: patching the rest would resample (blur) what did not change.
    std::vector<std::uint8_t> changed(removed.size());
    bool any = false;
    for (std::size_t p = 0; p < removed.size(); ++p) {
      changed[p] = removed[p] != window[p];
      any = any || changed[p];
    }
    if (any) {
      patch_window(after.image, after.image.data(), pose, transition_window_side_m, transition_window_px, removed,
                   PatchMode::replace, &changed);
    }
  }
  after.source = ImageSource::predicted;
  ++after.steps_since_image;
  return after;
}

}  // namespace pickahead
