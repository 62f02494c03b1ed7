#include "model_options.hpp"

namespace pickahead::cli {

void ModelOptions::add_to(CLI::App& app, const ModelOptionSet& set) {
  CLI::App& group = *app.add_option_group("Models and prediction");
  if (set.model) {
    if (set.model_default != nullptr) manipulation = set.model_default;
    auto* option = group.add_option("--model", manipulation, "manipulation model M")->check(CLI::ExistingFile);
    if (set.model_default != nullptr) option->capture_default_str();
  }
  if (set.transition) {
    if (set.transition_default != nullptr) transition = set.transition_default;
    auto* option = group.add_option("--transition", transition, set.transition_help);
    if (set.transition_is_file) option->check(CLI::ExistingFile);
    if (set.transition_default != nullptr) option->capture_default_str();
  }
  reads_prediction_config = set.prediction_config;
  if (set.prediction_config) {
    group.add_option("--prediction-config", prediction_config,
                     "prediction settings (docs/config.md, \"Prediction\"); used when it exists")
        ->capture_default_str();
  }
  if (set.policy_config) {
    group.add_option("--policy-config", policy_config, "JSON file with learned-policy settings (docs/config.md)")
        ->check(CLI::ExistingFile);
  }
  if (set.alpha) policy_fields.add(group, "lcb_alpha", "--alpha");
  if (set.samples) prediction_fields.add(group, "samples", "--samples");
  if (set.prediction_rule) {
    prediction_fields.add(group, "sigma_image2", "--sigma-image2");
    prediction_fields.add(group, "horizon", "--horizon");
    prediction_fields.add(group, "image_after_failed_blind_grasp", "--image-after-failed-blind-grasp",
                          "take a new image after a grasp on a predicted state failed (true/false)");
  }
}

PredictionConfig ModelOptions::prediction() const {
  PredictionConfig config = prediction_fields.apply(
      PredictionConfig::schema(), reads_prediction_config ? read_prediction_config_if_present(prediction_config) : PredictionConfig{});
  if (!transition.empty()) config.transition = transition;
  return config;
}

}  // namespace pickahead::cli
