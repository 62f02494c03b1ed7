#include "pickahead/planning/planner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pickahead {

namespace {

constexpr int max_depth = 64;
constexpr int max_branching = 1000;
constexpr int max_node_budget = 10000000;

}  // namespace

std::string to_string(PlanObjective objective) {
  switch (objective) {
    case PlanObjective::fewest_actions:
      return "fewest_actions";
    case PlanObjective::pph:
      return "pph";
    case PlanObjective::most_objects:
    default:
      return "most_objects";
  }
}

std::string to_string(OutcomeBranching branching) {
  return branching == OutcomeBranching::expected_reward ? "expected_reward" : "success_and_failure";
}

PlanObjective plan_objective_from_string(const std::string& name) {
  if (name == "fewest_actions" || name == "fewest-actions") return PlanObjective::fewest_actions;
  if (name == "pph") return PlanObjective::pph;
  if (name == "most_objects" || name == "most-objects") return PlanObjective::most_objects;
  throw std::invalid_argument("unknown planning objective \"" + name + "\" (expected fewest-actions, pph or most-objects)");
}

OutcomeBranching outcome_branching_from_string(const std::string& name) {
  if (name == "expected_reward" || name == "expected-reward" || name == "psi") return OutcomeBranching::expected_reward;
  if (name == "success_and_failure" || name == "success-and-failure" || name == "branch") {
    return OutcomeBranching::success_and_failure;
  }
  throw std::invalid_argument("unknown outcome branching \"" + name +
                              "\" (expected expected-reward (psi) or success-and-failure (branch))");
}

void PlannerConfig::read(ConfigReader& reader) {
  reader.read("depth", depth, 1, max_depth);
  reader.read("branching", branching, 1, max_branching);
  reader.read("candidates", candidates, 1, max_branching);
  reader.read("node_budget", node_budget, 1, max_node_budget);
  reader.read_named("objective", objective, plan_objective_from_string);
  reader.read_named("outcomes", outcomes, outcome_branching_from_string);
  reader.read("empty_below_lower_bound", empty_below_lower_bound, -1.0, 1.0);
  reader.read("image_above_sigma2", image_above_sigma2, 0.0, std::numeric_limits<double>::infinity());
  reader.read("max_predicted_steps", max_predicted_steps, 0, 1000000);
  reader.read("min_success_probability", min_success_probability, 1e-6, 1.0);
  if (candidates < branching) {
    throw ConfigError(reader.field_path("candidates") + ": " + std::to_string(candidates) +
                      " is fewer than branching = " + std::to_string(branching));
  }
}

nlohmann::json PlannerConfig::to_json() const {
  nlohmann::json j = {{"depth", depth},
                      {"branching", branching},
                      {"candidates", candidates},
                      {"node_budget", node_budget},
                      {"objective", to_string(objective)},
                      {"outcomes", to_string(outcomes)},
                      {"empty_below_lower_bound", empty_below_lower_bound},
                      {"max_predicted_steps", max_predicted_steps},
                      {"min_success_probability", min_success_probability}};
  if (std::isfinite(image_above_sigma2)) j["image_above_sigma2"] = image_above_sigma2;
  return j;
}

std::optional<Choice> PlanningPolicy::decide(const Observation& observation, std::mt19937_64& rng) {
  last_plan_ = planner_.plan(observation, rng);
  ++plans_;
  plan_time_s_ += last_plan_->plan_time_s;
  return last_plan_->first_choice();
}

void PlanningPolicy::observe(const Action& action, const Outcome& outcome) { planner_.proposer().observe(action, outcome); }

void PlanningPolicy::reset() {
  planner_.proposer().reset();
  last_plan_.reset();
  plans_ = 0;
  plan_time_s_ = 0.0;
}

}  // namespace pickahead
