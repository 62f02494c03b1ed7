#pragma once
// Every policy by name, for the commands and their --help: the baselines ("random", "heuristic") and
// the learned policies over a manipulation model ("single", "multiple"; learned_policy.hpp).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/agent/policy.hpp"

namespace pickahead {

// What a policy needs besides its name.
struct PolicySpec {
  std::string model_path;          // manipulation model file (learned policies only)
  std::string policy_config_path;  // LearnedPolicyConfig JSON (learned policies only, optional)
  // Fields read over the file's (e.g. {"lcb_alpha": 2} from the command line), by the config's schema
  // (learned policies; baselines ignore them).
  nlohmann::json policy_overrides = nlohmann::json::object();
};

// The learned policies' config for `spec`: `defaults`, the policy config file's fields over them, then
// the overrides. Throws ConfigError naming the field.
LearnedPolicyConfig learned_policy_config(const PolicySpec& spec, LearnedPolicyConfig defaults = {});

// The names make_policy knows, baselines first.
const std::vector<std::string>& policy_names();

// Throws std::invalid_argument naming the value and the known names for an unknown name, and ConfigError
// for a learned policy without a model or a baseline given a policy config file (or a bad config file).
std::unique_ptr<Policy> make_policy(const std::string& name, const PolicySpec& spec = {});

}  // namespace pickahead
