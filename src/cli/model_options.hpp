#pragma once
// The models and the prediction settings: one option group ("Models and prediction") for every command
// that acts with M, T or both, and the shipped models' files named once.

#include <CLI/CLI.hpp>

#include <string>

#include "config_options.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/agent/policy_registry.hpp"
#include "pickahead/prediction/prediction_config.hpp"

namespace pickahead::cli {

// The shipped models (models/*.md say how each was made) and prediction settings.
inline constexpr const char* default_manipulation_model = "models/manipulation.pt";
inline constexpr const char* default_multiple_manipulation_model = "models/manipulation-multiple.pt";
inline constexpr const char* default_transition_model = "models/transition-bicycle.pt";
inline constexpr const char* default_pix2pix_model = "models/transition-pix2pix.pt";
inline constexpr const char* default_vae_model = "models/transition-vae.pt";
inline constexpr const char* default_prediction_config = "models/prediction.json";

// Which options of the group a command has.
struct ModelOptionSet {
  bool model = true;               // --model FILE (M)
  const char* model_default = default_manipulation_model;  // nullptr: none (e.g. the baselines need none)
  bool transition = true;          // --transition FILE (T)
  const char* transition_default = default_transition_model;  // nullptr: the prediction config's
  const char* transition_help = "transition model T";
  bool transition_is_file = true;  // false: also the baselines' names (run)
  bool prediction_config = false;  // --prediction-config FILE (used when it exists)
  bool policy_config = true;       // --policy-config FILE
  bool alpha = true;               // --alpha: the learned policy's lcb_alpha
  bool samples = true;             // --samples: the prediction config's samples
  // --sigma-image2, --horizon, --image-after-failed-blind-grasp: the prediction config's fields.
  bool prediction_rule = false;
};

struct ModelOptions {
  std::string manipulation;  // --model
  std::string transition;    // --transition; empty: the prediction config's (or no prediction, for `run`)
  std::string policy_config; // --policy-config: LearnedPolicyConfig JSON over the command's defaults
  std::string prediction_config = default_prediction_config;  // --prediction-config
  ConfigOptions policy_fields{LearnedPolicyConfig::schema()};
  ConfigOptions prediction_fields{PredictionConfig::schema()};
  bool reads_prediction_config = false;  // the command has --prediction-config

  void add_to(CLI::App& app, const ModelOptionSet& set = {});

  // M, the --policy-config file and the options given for the policy's fields (--alpha).
  PolicySpec policy_spec() const { return {manipulation, policy_config, policy_fields.given()}; }
  // The command's defaults, the --policy-config file over them, then the options given (--alpha).
  LearnedPolicyConfig policy(LearnedPolicyConfig defaults = {}) const { return learned_policy_config(policy_spec(), std::move(defaults)); }
  // The prediction config file (when the command has --prediction-config and the file exists; its
  // transition relative to it) or the defaults, the options given over it, and --transition when given.
  PredictionConfig prediction() const;
};

}  // namespace pickahead::cli
