#pragma once
// The planner's options, shared by `plan`, `experiment planning` and `run --planner`.

#include <CLI/CLI.hpp>

#include <string>

#include "config_options.hpp"
#include "pickahead/planning/planner.hpp"

namespace pickahead::cli {

struct PlannerOptions {
  std::string objective;           // --planner; empty: no planning (run) or fewest-actions (plan, experiment)
  std::string outcomes = "psi";    // --outcomes
  std::string model = "transition";  // --plan-with
  ConfigOptions fields{PlannerConfig::schema()};  // --depth, --branching, --candidates, --node-budget

  // with_objective_flag: --planner too.
  void add_to(CLI::App& app, bool with_objective_flag);
  bool enabled() const { return !objective.empty(); }
  // The options as a config; throws ConfigError for candidates < branching.
  PlannerConfig planner_config() const;
};

}  // namespace pickahead::cli
