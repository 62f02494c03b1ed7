#pragma once
// Every experiment of pickahead, registered once: its name (the `experiment NAME` subcommand and
// result.json's "experiment"), what it measures, where it is in the paper, the fields its result.json
// always has, its section in the report, its stage in scripts/reproduce and, for the experiments that
// are one unit (settings and run in src/experiments), its settings' fields and its run. The CLI, the
// report, scripts/reproduce (`pickahead experiment list --reproduce`) and the tests take the list from
// here. The header is LibTorch-free; the list is in pickahead::experiments_learned, beside the runs.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/policy_registry.hpp"
#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

class TransitionModelHandle;

// What an experiment's run gets from its caller (the CLI): the scene, the models already loaded and
// where to write.
struct ExperimentInputs {
  RobotFactory robots;  // a fresh scene per seed
  std::string objects;  // the scene's object set, count and seed, for the result
  int count = 0;
  std::uint64_t seed = 0;
  const ManipulationModelHandle* manipulation = nullptr;  // M
  std::string manipulation_path;
  const TransitionModelHandle* transition = nullptr;  // T
  std::string transition_path;
  int samples = 0;             // T's latent samples N (the prediction config's)
  PolicySpec policy;           // the learned policy's file and overrides (--policy-config, --alpha)
  std::filesystem::path out;   // the folder for pictures; empty: none
  // Progress for the user (the CLI: stderr, redrawn on a terminal): single lines through report(),
  // counted steps through a ProgressReporter over the sink.
  ProgressSink progress_sink;  // empty: none
  bool progress_redraws = false;
  // Each part of the result as soon as it is known (e.g. "grasp_rate", "sequence"), for the caller to
  // print; the result's JSON holds them too.
  std::function<void(const std::string& part, const nlohmann::json& value)> on_part;

  void report(const std::string& line) const {
    if (progress_sink) progress_sink(line + "\n");
  }
  void part(const std::string& name, const nlohmann::json& value) const {
    if (on_part) on_part(name, value);
  }
  ProgressReporter counter(const std::string& what, long long total) const {
    return ProgressReporter({what, total, 0, progress_redraws}, progress_sink ? progress_sink : [](std::string_view) {});
  }
};

// An experiment's own settings: the fields of its settings struct's schema, their defaults, and the
// command-line option of each (e.g. {"plan_depth", "--plan-depth"}), in the order of --help.
struct ExperimentSettings {
  struct Option {
    std::string field;
    std::string option;
  };
  std::vector<FieldInfo> fields;
  nlohmann::json defaults;
  std::vector<Option> options;

  template <typename Settings>
  static ExperimentSettings of(const ConfigSchema<Settings>& schema, std::vector<Option> options) {
    return {schema.fields(), schema.to_json(Settings{}), std::move(options)};
  }
};

// The run: settings (JSON of the settings struct, read by its schema) and inputs to result.json's fields
// (without the common ones, which the caller stamps).
using ExperimentRun = std::function<nlohmann::json(const nlohmann::json& settings, const ExperimentInputs& inputs)>;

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
  // The experiments that are one unit: their settings and run (empty: the CLI still runs it itself).
  ExperimentSettings settings = {};
  ExperimentRun run = nullptr;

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
