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

const NamedValues<PlanObjective>& plan_objective_names() {
  static const NamedValues<PlanObjective> names(
      "planning objective",
      {{PlanObjective::fewest_actions, "fewest_actions"}, {PlanObjective::pph, "pph"},
       {PlanObjective::most_objects, "most_objects"}},
      {{"fewest-actions", PlanObjective::fewest_actions}, {"most-objects", PlanObjective::most_objects}});
  return names;
}

const NamedValues<OutcomeBranching>& outcome_branching_names() {
  static const NamedValues<OutcomeBranching> names(
      "outcome branching",
      {{OutcomeBranching::expected_reward, "expected_reward"}, {OutcomeBranching::success_and_failure, "success_and_failure"}},
      {{"expected-reward", OutcomeBranching::expected_reward}, {"psi", OutcomeBranching::expected_reward},
       {"success-and-failure", OutcomeBranching::success_and_failure}, {"branch", OutcomeBranching::success_and_failure}});
  return names;
}

std::string to_string(PlanObjective objective) { return plan_objective_names().name(objective); }
std::string to_string(OutcomeBranching branching) { return outcome_branching_names().name(branching); }
PlanObjective plan_objective_from_string(const std::string& name) { return plan_objective_names().parse(name); }
OutcomeBranching outcome_branching_from_string(const std::string& name) { return outcome_branching_names().parse(name); }

const ConfigSchema<PlannerConfig>& PlannerConfig::schema() {
  using C = PlannerConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("depth", &C::depth, 1, max_depth, "D: actions ahead of the root")
          .field("branching", &C::branching, 1, max_branching, "b: actions tried per node")
          .field("candidates", &C::candidates, 1, max_branching,
                 "N: the actions are drawn from the N best by lower bound (the paper's 5); at least branching")
          .field("node_budget", &C::node_budget, 1, max_node_budget, "nodes in the tree, root included")
          .choice("objective", &C::objective, plan_objective_names(), "what a path is scored by")
          .choice("outcomes", &C::outcomes, outcome_branching_names(),
                  "T's condition in the tree: M's psi, or two children per grasp (success and failure)")
          .field("empty_below_lower_bound", &C::empty_below_lower_bound, -1.0, 1.0,
                 "predicted empty when no candidate's lower bound reaches this")
          .threshold("image_above_sigma2", &C::image_above_sigma2, 0.0, 1e6,
                     "a path pays an image where an action's sigma_a^2 passes this (absent: never)")
          .field("max_predicted_steps", &C::max_predicted_steps, 0, 1000000, "K: an image K actions after the last one")
          .field("min_success_probability", &C::min_success_probability, 1e-6, 1.0,
                 "1 / p of a grasp is at most 1 / this (fewest_actions on an expected-reward tree)")
          .rule([](const C& c, const auto& path) {
            if (c.candidates < c.branching) {
              throw ConfigError(path("candidates") + ": " + std::to_string(c.candidates) +
                                " is fewer than branching = " + std::to_string(c.branching));
            }
          });
  return schema;
}

void PlannerConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json PlannerConfig::to_json() const { return schema().to_json(*this); }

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
