#pragma once
// Picking without looking (paper III-E): which predictor the acting loop uses instead of measuring, and
// when it takes a new image. The shipped defaults, derived from data (eq. 9), are in
// models/prediction.json with the command that made them. LibTorch-free header.

#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/prediction/prediction_rule.hpp"
#include "pickahead/core/config_schema.hpp"

namespace pickahead {

struct PredictionConfig {
  // A transition model file (BicycleGAN, Pix2Pix or VAE), or a baseline: "nothing" | "removed"
  // (baseline_predictors.hpp). A relative file name in a config file is relative to that file.
  std::string transition = "transition-bicycle.pt";
  int samples = 20;            // N latent samples of T (eq. 5; the paper's 20)
  // A new image when the chosen action's sigma_a^2 (reward^2) exceeds this (the paper's sigma_image^2).
  double sigma_image2 = std::numeric_limits<double>::infinity();
  // At most this many actions on predicted states after each image (the fixed horizon K); 0: no limit
  // besides sigma_image2. The baselines, which have no sigma, need one.
  int horizon = 0;
  bool condition_on_outcome = true;             // PredictionRule::condition_on_outcome
  // PredictionRule::image_after_failed_blind_grasp: on by default, it raised the blind grasp rate on development
  // seeds (README, "Picking without looking").
  bool image_after_failed_blind_grasp = true;
  std::uint64_t seed = 0;                       // of T's latent samples (the run's seed is mixed in)

  // The fields above; an absent sigma_image2 means no threshold (to_json leaves it out then). The lower
  // confidence bound's alpha is the learned policy's (LearnedPolicyConfig::lcb_alpha).
  static const ConfigSchema<PredictionConfig>& schema();
  void read(ConfigReader& reader);
  nlohmann::json to_json() const;
  PredictionRule rule() const;
  bool uses_baseline() const;
};

// The config in a JSON file, `transition` resolved against the file's folder. Throws ConfigError naming
// the field.
PredictionConfig read_prediction_config(const std::string& path);
// The same when the file exists, else the defaults (the commands' --prediction-config is optional).
PredictionConfig read_prediction_config_if_present(const std::string& path);

// The loop's predictor for `config` (T loaded from its file, or a baseline), with T's samples seeded by
// config.seed ^ run_seed. Throws ConfigError for a baseline without a horizon (it would never look again
// on its own) and for a missing model file.
std::unique_ptr<ObservationPredictor> make_state_predictor(const PredictionConfig& config, std::uint64_t run_seed);

}  // namespace pickahead
