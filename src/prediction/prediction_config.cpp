#include "pickahead/prediction/prediction_config.hpp"

#include <cmath>
#include <filesystem>

#include "pickahead/prediction/baseline_predictors.hpp"
#include "pickahead/prediction/transition_predictor.hpp"

namespace pickahead {

namespace {

constexpr int max_samples = 1000;
constexpr double max_sigma_image2 = 1e6;
constexpr int max_horizon = 1000000;

// The loop's predictor owning the TransitionPredictor it uses.
class OwningTransitionStatePredictor final : public ObservationPredictor {
 public:
  OwningTransitionStatePredictor(TransitionPredictor predictor, PredictionRule rule)
      : predictor_(std::move(predictor)), state_predictor_(predictor_, rule) {}
  std::optional<Observation> predict(const Observation& before, const Choice& choice, const Outcome& outcome) override {
    return state_predictor_.predict(before, choice, outcome);
  }

 private:
  TransitionPredictor predictor_;
  TransitionStatePredictor state_predictor_;
};

}  // namespace

const ConfigSchema<PredictionConfig>& PredictionConfig::schema() {
  using C = PredictionConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("transition", &C::transition,
                 "a transition model file (relative to the config file), or a baseline: nothing | removed")
          .field("samples", &C::samples, 2, max_samples, "N latent samples of T (eq. 5; the paper's 20)")
          .threshold("sigma_image2", &C::sigma_image2, 0.0, max_sigma_image2,
                     "a new image when the chosen action's sigma_a^2 (reward^2) exceeds this (absent: never)")
          .field("horizon", &C::horizon, 0, max_horizon,
                 "K: at most this many actions on predicted states after each image; 0: no limit")
          .field("condition_on_outcome", &C::condition_on_outcome, "T predicts the state for the measured outcome")
          .field("image_after_failed_blind_grasp", &C::image_after_failed_blind_grasp,
                 "a new image after a grasp on a predicted state failed")
          .field("seed", &C::seed, 0, std::numeric_limits<std::uint64_t>::max(),
                 "of T's latent samples (the run's seed is mixed in)");
  return schema;
}

void PredictionConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json PredictionConfig::to_json() const { return schema().to_json(*this); }

PredictionRule PredictionConfig::rule() const {
  PredictionRule rule;
  if (horizon > 0) rule.max_predicted_steps = horizon;
  rule.condition_on_outcome = condition_on_outcome;
  rule.image_after_failed_blind_grasp = image_after_failed_blind_grasp;
  return rule;
}

bool PredictionConfig::uses_baseline() const { return is_baseline_prediction_name(transition); }

PredictionConfig read_prediction_config(const std::string& path) {
  PredictionConfig config = read_config<PredictionConfig>(read_json_file(path), path);
  if (!config.uses_baseline() && std::filesystem::path(config.transition).is_relative()) {
    config.transition = (std::filesystem::path(path).parent_path() / config.transition).string();
  }
  return config;
}

PredictionConfig read_prediction_config_if_present(const std::string& path) {
  return std::filesystem::exists(path) ? read_prediction_config(path) : PredictionConfig{};
}

std::unique_ptr<ObservationPredictor> make_state_predictor(const PredictionConfig& config, std::uint64_t run_seed) {
  if (config.uses_baseline()) {
    if (config.horizon <= 0) {
      throw ConfigError("prediction: the baseline '" + config.transition +
                        "' has no uncertainty to decide when to look again; give it a horizon > 0");
    }
    return std::make_unique<BaselineStatePredictor>(baseline_prediction_from_string(config.transition), config.rule());
  }
  if (!std::filesystem::exists(config.transition)) {
    throw ConfigError("prediction.transition: no such model file '" + config.transition + "'");
  }
  TransitionPredictor predictor(TransitionModelHandle::load(config.transition), config.samples, config.seed ^ run_seed);
  return std::make_unique<OwningTransitionStatePredictor>(std::move(predictor), config.rule());
}

}  // namespace pickahead
