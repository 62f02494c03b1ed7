// pickahead experiment timing: the thin adapter of the registered experiment (experiments/timing.hpp):
// the scene and model options, the settings' options from their schema, the table printed.

#include <chrono>
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/experiments/timing.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead::cli {

namespace {

struct TimingOptions {
  SceneOptions scene;
  ModelOptions models;  // M, T, --samples
  ConfigOptions settings{TimingSettings::schema()};  // --repeats, --plan-depth
  std::string out = "runs/timing";
  bool json = false;
};

void print_rows(const nlohmann::json& result) {
  std::printf("| what | median (ms) | range (ms) | repeats |\n|---|---|---|---|\n");
  for (const nlohmann::json& j : result.at("rows")) {
    std::printf("| %s | %.1f | %.1f - %.1f | %d |\n", j["name"].get<std::string>().c_str(), j["median_ms"].get<double>(),
                j["min_ms"].get<double>(), j["max_ms"].get<double>(), j["repeats"].get<int>());
  }
}

int timing_command(const ExperimentEntry& entry, const TimingOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  ExperimentInputs inputs = o.scene.experiment_inputs();
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(o.models.manipulation);
  const TransitionModelHandle transition = TransitionModelHandle::load(o.models.transition);
  inputs.manipulation = &manipulation;
  inputs.manipulation_path = o.models.manipulation;
  inputs.transition = &transition;
  inputs.transition_path = o.models.transition;
  inputs.samples = o.models.prediction().samples;
  nlohmann::json result = entry.run(o.settings.given(), inputs);
  print_rows(result);
  publish_result(result, entry.name, invocation.command_line, start, o.out, o.json);
  return 0;
}

}  // namespace

void add_timing_experiment(CLI::App& experiment, Commands& commands) {
  const ExperimentEntry& entry = *find_experiment("timing");
  auto o = std::make_shared<TimingOptions>();
  auto* cmd = experiment.add_subcommand(entry.name, entry.title);
  o->scene.add_to(*cmd, "blocks", 40);
  o->scene.seed = 1000;
  ModelOptionSet models;
  models.policy_config = models.alpha = false;
  o->models.add_to(*cmd, models);
  add_settings_options(*cmd, entry.settings, o->settings);
  cmd->add_option("--out", o->out, "folder for result.json")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [&entry, o](const Invocation& invocation) { return timing_command(entry, *o, invocation); }});
}

}  // namespace pickahead::cli
