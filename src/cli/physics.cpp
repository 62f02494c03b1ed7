// pickahead experiment physics: how close the simulated arm and contacts come to a real arm and bin
// (physics_check.hpp), each figure beside its bound.

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "config_options.hpp"
#include "model_options.hpp"
#include "options.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/experiments/physics_check.hpp"
#include "pickahead/experiments/physics_row3.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead::cli {

namespace {

struct PhysicsOptions {
  ConfigOptions fields{PhysicsCheckConfig::schema()};
  std::string sim_config;  // --config: the simulation's settings
  ModelOptions models;     // M for the row3 part
  int row3_scenes = 30;    // 0: no row3 part (and no M needed)
  std::string out;
  bool json = false;
};

int physics_command(const PhysicsOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  PhysicsCheckConfig config;
  if (!o.sim_config.empty()) config.sim = sim::SimConfig::from_json(read_json_file(o.sim_config));
  config = o.fields.apply(PhysicsCheckConfig::schema(), config);
  // One line over both parts: the pile, edge and shift parts (2 per episode and 3), then the row3 scenes.
  const long long first_part = 2LL * config.episodes + 3;
  ProgressOptions progress_options;
  progress_options.what = "parts";
  progress_options.total = first_part + o.row3_scenes;
  progress_options.redraw = stderr_is_terminal();
  ProgressReporter progress(progress_options);
  long long offset = 0;  // parts before the running one
  const auto show = [&](long long done, long long /*total*/, const std::string& detail) { progress.update(offset + done, detail); };
  PhysicsCheck check = run_physics_check(config, show);
  nlohmann::json row3 = nullptr;
  if (o.row3_scenes > 0) {
    offset = first_part;
    Row3PhysicsConfig row3_config;
    row3_config.seed = config.seed;
    row3_config.scenes = o.row3_scenes;
    row3_config.sim = config.sim;
    const Row3Physics result = check_row3_physics(row3_config, ManipulationModelHandle::load(o.models.manipulation),
                                                  o.models.policy(), show);
    for (const PhysicsFigure& f : result.figures()) check.figures.push_back(f);
    row3 = result.to_json();
  }
  progress.finish();

  std::printf("| figure | value | bound | |\n|---|---|---|---|\n");
  for (const PhysicsFigure& f : check.figures) {
    std::printf("| %s | %.3g %s | %s | %s |\n", f.name.c_str(), f.value, f.unit.c_str(), f.bound.c_str(),
                f.bound.empty() ? "" : f.within ? "ok" : "OUT");
  }
  std::printf("%d pile actions, %lld physics steps; %s\n", check.actions, check.physics_steps,
              check.all_within() ? "every figure within its bound" : "some figures out of their bounds");
  nlohmann::json result = check.to_json();
  result["seed"] = config.seed;
  result["settings"] = PhysicsCheckConfig::schema().to_json(config);
  result["row3"] = row3;
  if (o.row3_scenes > 0) result["model"] = o.models.manipulation;
  publish_result(result, "physics", invocation.command_line, start, o.out, o.json);
  return 0;
}

}  // namespace

void add_physics_experiment(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<PhysicsOptions>();
  auto* cmd = experiment.add_subcommand("physics", "fidelity of the simulated arm and contacts, each figure beside its bound");
  o->fields.add(*cmd, "seed", "--seed");
  o->fields.add(*cmd, "episodes", "--episodes");
  o->fields.add(*cmd, "actions", "--actions");
  o->fields.add(*cmd, "shift_share", "--shift-share");
  o->fields.add(*cmd, "edge_trials", "--edge-trials");
  o->fields.add(*cmd, "shift_trials", "--shift-trials");
  cmd->add_option("--config", o->sim_config, "JSON file with simulation settings (see docs/config.md)")
      ->check(CLI::ExistingFile);
  ModelOptionSet models;
  models.transition = models.alpha = models.samples = false;
  o->models.add_to(*cmd, models);
  cmd->add_option("--row3-scenes", o->row3_scenes, "row3 scenes for M's grasps and the shifted middle cube (0: none)")
      ->check(CLI::Range(0, 10000))->capture_default_str();
  cmd->add_option("--out", o->out, "folder for result.json")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return physics_command(*o, invocation); }});
}

}  // namespace pickahead::cli
