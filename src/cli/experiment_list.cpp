// pickahead experiment list: the experiments' registry (experiments/registry.hpp) for people and scripts:
// scripts/reproduce runs the stages `--reproduce` prints.

#include <cstdio>
#include <iostream>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/experiments/registry.hpp"

namespace pickahead::cli {

namespace {

struct ListOptions {
  bool reproduce = false;
  bool fields = false;
  bool json = false;
};

int list_command(const ListOptions& o) {
  if (o.reproduce) {
    // STAGE <tab> COMMAND ARGUMENTS, in the pipeline's order, in scripts/reproduce's variables.
    for (const ExperimentEntry* entry : reproduce_stages()) {
      std::printf("%s\t%s %s\n", entry->reproduce_stage().c_str(), entry->command.c_str(), entry->reproduce_arguments.c_str());
    }
    return 0;
  }
  if (o.fields) {
    // NAME <tab> the fields every result.json of it has, for scripts that check the results.
    for (const ExperimentEntry& entry : experiment_registry()) {
      std::string fields;
      for (const std::string& field : entry.result_fields) fields += (fields.empty() ? "" : " ") + field;
      std::printf("%s\t%s\n", entry.name.c_str(), fields.c_str());
    }
    return 0;
  }
  nlohmann::json all = nlohmann::json::array();
  for (const ExperimentEntry& entry : experiment_registry()) {
    if (!o.json) std::printf("%-20s %-16s %s: pickahead %s\n", entry.name.c_str(), entry.paper.c_str(), entry.title.c_str(), entry.command.c_str());
    all.push_back(entry.to_json());
  }
  if (o.json) std::cout << all.dump() << std::endl;
  return 0;
}

}  // namespace

void add_experiment_list(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<ListOptions>();
  auto* cmd = experiment.add_subcommand("list", "every experiment: name, where in the paper, the command that runs it");
  cmd->add_flag("--reproduce", o->reproduce, "the stages of scripts/reproduce: STAGE<tab>COMMAND ARGUMENTS");
  cmd->add_flag("--fields", o->fields, "the fields of each experiment's result.json: NAME<tab>FIELD ...")->excludes("--reproduce");
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation&) { return list_command(*o); }});
}

void describe_registered_experiments(CLI::App& experiment) {
  for (CLI::App* sub : experiment.get_subcommands([](CLI::App*) { return true; })) {
    const ExperimentEntry* entry = find_experiment(sub->get_name());
    if (entry != nullptr) sub->description(entry->title + ": " + entry->what);
  }
}

}  // namespace pickahead::cli
