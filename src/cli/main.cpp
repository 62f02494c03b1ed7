// pickahead: the command-line interface. Every experiment command can print its result as one JSON
// object on the last line of stdout (--json). Each subcommand lives in a file of its own (command.hpp).

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>

#include "command.hpp"
#include "pickahead/core/config.hpp"

int main(int argc, char** argv) {
  using namespace pickahead::cli;
  CLI::App app{"pickahead: uncertainty-aware robotic bin picking in simulation"};
  app.require_subcommand(1);
  Commands commands;
  add_render_command(app, commands);
  add_run_command(app, commands);
  add_collect_command(app, commands);
  add_train_commands(app, commands);
  add_dataset_commands(app, commands);
  add_eval_commands(app, commands);
  add_predict_command(app, commands);
  add_plan_command(app, commands);
  add_experiment_commands(app, commands);
  add_report_command(app, commands);
  add_launch_command(app, commands);
  add_config_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message, which names the argument
    return 2;
  }
  Invocation invocation;
  for (int i = 0; i < argc; ++i) invocation.command_line += (i ? " " : "") + std::string(argv[i]);
  try {
    for (const Command& command : commands) {
      if (command.app->parsed()) return command.run(invocation);
    }
  } catch (const pickahead::ConfigError& e) {
    std::cerr << "pickahead: configuration error: " << e.what() << std::endl;
    return 2;
  } catch (const CLI::ParseError& e) {  // options that do not go together, found by the command
    std::cerr << "pickahead: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pickahead: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
