#pragma once
// The subcommands of `pickahead`: each file adds one (or one family) to the app, with its options in a
// struct of its own and the body as a function over that struct.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace pickahead::cli {

// What every command may want to know about how it was started.
struct Invocation {
  std::string command_line;  // the whole command line, for the metadata of files it writes
};

struct Command {
  CLI::App* app = nullptr;  // parsed() tells whether this command was chosen
  std::function<int(const Invocation&)> run;
};
using Commands = std::vector<Command>;

void add_render_command(CLI::App& app, Commands& commands);
void add_run_command(CLI::App& app, Commands& commands);
void add_collect_command(CLI::App& app, Commands& commands);
void add_train_commands(CLI::App& app, Commands& commands);      // train manipulation | transition
void add_dataset_commands(CLI::App& app, Commands& commands);    // dataset info | curve | export
void add_eval_commands(CLI::App& app, Commands& commands);       // eval grasp-rate | transition
void add_predict_command(CLI::App& app, Commands& commands);
void add_experiment_commands(CLI::App& app, Commands& commands);  // experiment grasp-rate-vs-step | planning
void add_plan_command(CLI::App& app, Commands& commands);
void add_report_command(CLI::App& app, Commands& commands);  // report --in DIR --out DIR
void add_launch_command(CLI::App& app, Commands& commands);  // launch -n W -- train ... (data parallel)
void add_config_command(CLI::App& app, Commands& commands);  // config [--markdown | --update FILE]
// experiment planning and box-and-blocks, added by add_experiment_commands to its `experiment` command.
void add_planning_experiment(CLI::App& experiment, Commands& commands);
void add_box_and_blocks_experiment(CLI::App& experiment, Commands& commands);
void add_generalisation_experiment(CLI::App& experiment, Commands& commands);
void add_timing_experiment(CLI::App& experiment, Commands& commands);
void add_physics_experiment(CLI::App& experiment, Commands& commands);  // experiment physics
void add_experiment_list(CLI::App& experiment, Commands& commands);  // experiment list [--reproduce] [--json]
// Every `experiment` subcommand that the registry knows described by its entry (experiments/registry.hpp).
void describe_registered_experiments(CLI::App& experiment);
// `eval transition`, and as `experiment transition` (experiment = true) the same with result.json in --out.
void add_transition_evaluation(CLI::App& parent, Commands& commands, bool experiment);

}  // namespace pickahead::cli
