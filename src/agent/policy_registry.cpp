#include "pickahead/agent/policy_registry.hpp"

#include <algorithm>
#include <stdexcept>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/core/config.hpp"

namespace pickahead {

const std::vector<std::string>& policy_names() {
  static const std::vector<std::string> names = {"random", "heuristic", "single", "multiple"};
  return names;
}

namespace {
bool is_learned(const std::string& name) { return name == "single" || name == "multiple"; }
}  // namespace

LearnedPolicyConfig learned_policy_config(const PolicySpec& spec, LearnedPolicyConfig defaults) {
  LearnedPolicyConfig config = std::move(defaults);
  if (!spec.policy_config_path.empty()) config = read_config(read_json_file(spec.policy_config_path), spec.policy_config_path, config);
  if (!spec.policy_overrides.empty()) config = read_config(spec.policy_overrides, "command line", config);
  return config;
}

std::unique_ptr<Policy> make_policy(const std::string& name, const PolicySpec& spec) {
  const auto& names = policy_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown policy \"" + name + "\" (expected one of " + known + ")");
  }
  if (is_learned(name)) {
    if (spec.model_path.empty()) throw ConfigError("policy " + name + " needs a manipulation model (--model FILE)");
    LearnedPolicyConfig config = learned_policy_config(spec);
    config.objective = grasp_objective_from_string(name);  // the name wins over the file
    return std::make_unique<LearnedPolicy>(ManipulationModelHandle::load(spec.model_path), config);
  }
  if (!spec.policy_config_path.empty()) {
    throw ConfigError("a policy config file (--policy-config) is for the learned policies (single, multiple), not " + name);
  }
  if (name == "random") return std::make_unique<RandomPolicy>();
  return std::make_unique<HeuristicPolicy>();
}

}  // namespace pickahead
