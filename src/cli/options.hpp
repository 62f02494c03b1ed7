#pragma once
// Options that several commands share (the progress line: core/progress.hpp).

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/agent/policy_registry.hpp"
#include "config_options.hpp"
#include "pickahead/experiments/registry.hpp"
#include "model_options.hpp"
#include "pickahead/robot/robot.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::cli {

// The simulated scene of a command: object set, count, seed, settings file, sensor model.
struct SceneOptions {
  std::string objects = "blocks";
  int count = 40;
  std::uint64_t seed = 0;
  std::string config_file;
  bool no_sensor_model = false;

  // --objects, --count, --seed, --config; `sensor_flag` adds --no-sensor-model.
  void add_to(CLI::App& app, const char* default_objects, int default_count, bool sensor_flag = true);
  // Experiments run with the camera's sensor model on (noise, missing pixels at edges) unless told not to.
  sim::SimConfig sim_config(bool sensor_model) const;
  sim::SimConfig sim_config() const { return sim_config(!no_sensor_model); }
  // A fresh simulated scene per seed, with the settings above.
  RobotFactory robot_factory() const;
  // A registered experiment's inputs with this scene (robots, object set, count, seed) and progress
  // lines on stderr; the caller adds the models and the folder.
  ExperimentInputs experiment_inputs() const;
};

// A registered experiment's settings as options into `options` (made from the settings' schema), from
// the schema (registry.hpp), in its order: all of them, or those of the fields `only` (so that a command
// can place them among its other options). options.given() is the JSON its run reads.
void add_settings_options(CLI::App& app, const ExperimentSettings& settings, ConfigOptions& options,
                          const std::vector<std::string>& only = {});

// --policy NAME (from policy_names()) and the models and prediction options (model_options.hpp).
struct PolicyOptions {
  std::string name;
  ModelOptions models;

  void add_to(CLI::App& app, const char* default_name, const ModelOptionSet& set);
  PolicySpec spec() const { return models.policy_spec(); }
};

// The fields every experiment's result.json carries (docs/report.md): "experiment", "command",
// "wall_time_s" (since `start`, when given) and "provenance".
void stamp_experiment(nlohmann::json& result, const std::string& experiment, const std::string& command_line,
                      std::optional<std::chrono::steady_clock::time_point> start);
// `result` into FOLDER/result.json (the folder created when missing), atomically (core/atomic_file.hpp).
void write_result_json(const std::filesystem::path& folder, const nlohmann::json& result);
// The end of an experiment command: stamps `result`, writes it to `out`/result.json (when `out` is not
// empty; says so on stdout) and prints it as the last line with `json`.
void publish_result(nlohmann::json& result, const std::string& experiment, const std::string& command_line,
                    std::chrono::steady_clock::time_point start, const std::string& out, bool json);

// --json: the result as one JSON object on the last line of stdout.
void add_json_flag(CLI::App& app, bool& json);

// A dataset given on the command line: an existing SQLite file (PATH or sqlite:PATH), or a PostgreSQL URI
// (postgresql://..., checked when it is opened).
CLI::Validator existing_dataset();

}  // namespace pickahead::cli
