#include "options.hpp"
#include "pickahead/core/provenance.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/sim/arranged_scenes.hpp"
#include "pickahead/sim/robot_factory.hpp"

namespace pickahead::cli {

void SceneOptions::add_to(CLI::App& app, const char* default_objects, int default_count, bool sensor_flag) {
  objects = default_objects;
  count = default_count;
  app.add_option("--objects", objects, "object set, or the arranged scene row3 (three cubes at a wall; no --count)")
      ->check(CLI::IsMember(std::vector<std::string>{"blocks", "mixed", "novel", std::string(sim::row3_scene_name)}))
      ->capture_default_str();
  app.add_option("--count", count, "objects dropped into bin 0")->check(CLI::Range(0, 500))->capture_default_str();
  app.add_option("--seed", seed, "random seed: the same seed gives bit-identical results")->capture_default_str();
  app.add_option("--config", config_file, "JSON file with simulation settings (see docs/config.md)")
      ->check(CLI::ExistingFile);
  if (sensor_flag) {
    app.add_flag("--no-sensor-model", no_sensor_model, "ideal depth images (no noise, no missing pixels)");
  }
}

sim::SimConfig SceneOptions::sim_config(bool sensor_model) const {
  sim::SimConfig config = config_file.empty() ? sim::SimConfig{} : sim::SimConfig::from_json(read_json_file(config_file));
  config.scene.object_set = objects;
  // An arranged scene has its own objects: say so in the config (and the results' metadata).
  config.scene.object_count = objects == sim::row3_scene_name ? sim::row3_cube_count : count;
  config.seed = seed;
  config.camera.sensor_model = sensor_model;
  return config;
}

RobotFactory SceneOptions::robot_factory() const { return sim::sim_robot_factory(sim_config()); }

ExperimentInputs SceneOptions::experiment_inputs() const {
  ExperimentInputs inputs;
  inputs.robots = robot_factory();
  inputs.objects = objects;
  inputs.count = count;
  inputs.seed = seed;
  inputs.progress_sink = stderr_sink();
  inputs.progress_redraws = stderr_is_terminal();
  return inputs;
}

void add_settings_options(CLI::App& app, const ExperimentSettings& settings, ConfigOptions& options,
                          const std::vector<std::string>& only) {
  for (const ExperimentSettings::Option& option : settings.options) {
    if (only.empty() || std::find(only.begin(), only.end(), option.field) != only.end()) {
      options.add(app, option.field, option.option);
    }
  }
}

void PolicyOptions::add_to(CLI::App& app, const char* default_name, const ModelOptionSet& set) {
  name = default_name;
  app.add_option("--policy", name, "policy")->check(CLI::IsMember(policy_names()))->capture_default_str();
  models.add_to(app, set);
}

void add_json_flag(CLI::App& app, bool& json) {
  app.add_flag("--json", json, "print the result as one JSON object on the last line");
}

void stamp_experiment(nlohmann::json& result, const std::string& experiment, const std::string& command_line,
                      std::optional<std::chrono::steady_clock::time_point> start) {
  result["experiment"] = experiment;
  result["command"] = command_line;
  if (start) result["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - *start).count();
  result["provenance"] = provenance();
}

void write_result_json(const std::filesystem::path& folder, const nlohmann::json& result) {
  write_file_atomically(folder / "result.json", result.dump(1) + "\n");
}

void publish_result(nlohmann::json& result, const std::string& experiment, const std::string& command_line,
                    std::chrono::steady_clock::time_point start, const std::string& out, bool json) {
  stamp_experiment(result, experiment, command_line, start);
  if (!out.empty()) {
    write_result_json(out, result);
    std::printf("wrote %s/result.json\n", out.c_str());
  }
  if (json) std::cout << result.dump() << std::endl;
}

CLI::Validator existing_dataset() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        DatasetLocation location;
        try {
          location = DatasetLocation::parse(value);
        } catch (const std::invalid_argument& error) {
          return error.what();
        }
        if (location.engine != DatasetEngine::sqlite) return "";
        std::error_code error;
        return std::filesystem::is_regular_file(location.target, error) ? "" : "no dataset file: " + location.target;
      },
      "DATASET (a SQLite file or postgresql://...)");
}

}  // namespace pickahead::cli
