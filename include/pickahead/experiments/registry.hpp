#pragma once
// Every experiment of pickahead, registered once: its name (the `experiment NAME` subcommand and
// result.json's "experiment"), what it measures, where it is in the paper, the fields its result.json
// always has, its section in the report and its stage in scripts/reproduce. The CLI, the report,
// scripts/reproduce (`pickahead experiment list --reproduce`) and the tests take the list from here.
// LibTorch-free.

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace pickahead {

struct ExperimentEntry {
  std::string name;     // "box-and-blocks"
  std::string title;    // the report's section title
  std::string what;     // one sentence: what the experiment measures (the report and --help)
  std::string paper;    // where the paper has it, e.g. "Table I"
  // The command that runs it, without the binary (e.g. "experiment box-and-blocks", "dataset curve").
  std::string command;
  // Fields every result.json of it has besides the common ones (experiment, command, provenance).
  std::vector<std::string> result_fields;
  // scripts/reproduce: the stage's place in the pipeline (1, 2, ...; 0: no stage) and its arguments after
  // the command, in shell words with the script's variables ($M models, $D data, $R results, sizes).
  int reproduce_step = 0;
  std::string reproduce_arguments;

  std::string reproduce_stage() const { return "exp-" + name; }
  nlohmann::json to_json() const;
};

// In the paper's order (the report's).
const std::vector<ExperimentEntry>& experiment_registry();
// The entry of `name`, or nullptr.
const ExperimentEntry* find_experiment(std::string_view name);
// The entries with a reproduce stage, in the pipeline's order.
std::vector<const ExperimentEntry*> reproduce_stages();

}  // namespace pickahead
