// pickahead predict and experiment generalisation: the thin adapters of the registered experiments
// "predictions" (Fig. 1 and 6) and "generalisation" (Fig. 8) (experiments/generalisation.hpp): the scene
// and model options, the settings' options from their schema, the tables printed as the parts come.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/experiments/generalisation.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead::cli {

namespace {

// The table of a sequence from its JSON (PredictionSequence::to_json).
void print_sequence(const nlohmann::json& sequence) {
  std::printf("%4s %2s %-10s %9s %8s %7s %10s %12s %14s\n", "step", "t", "primitive", "estimate", "sigma_a", "reward",
              "max sigma", "L1 predicted", "L1 first image");
  for (const nlohmann::json& s : sequence.at("steps")) {
    std::printf("%4d %2d %-10s %9.3f %8.4f %7.0f %7.1f mm %9.2f mm %11.2f mm\n", s["step"].get<int>(),
                s["steps_since_image"].get<int>(), s["primitive"].get<std::string>().c_str(),
                s["estimated_reward"].get<double>(), s["sigma_a"].get<double>(), s["true_reward"].get<double>(),
                s["max_sigma_mm"].get<double>(), s["l1_mm"].get<double>(), s["l1_mm_nothing_changes"].get<double>());
  }
}

// A registered experiment's inputs for the sequences: the scene, M and T loaded, the policy's file and
// options, N, the folder, and each sequence printed as it is done.
struct SequenceInputs {
  ManipulationModelHandle manipulation;
  TransitionModelHandle transition;
  ExperimentInputs inputs;

  SequenceInputs(const SceneOptions& scene, const ModelOptions& models, const std::string& out)
      : manipulation(ManipulationModelHandle::load(models.manipulation)),
        transition(TransitionModelHandle::load(models.transition)),
        inputs(scene.experiment_inputs()) {
    inputs.manipulation = &manipulation;
    inputs.manipulation_path = models.manipulation;
    inputs.transition = &transition;
    inputs.transition_path = models.transition;
    inputs.samples = models.prediction().samples;
    inputs.policy = models.policy_spec();
    inputs.out = out;
    inputs.on_part = [objects = scene.objects, count = scene.count](const std::string& part, const nlohmann::json& value) {
      if (part != "sequence") return;
      std::printf("scene %s x %d, seed %llu:\n", objects.c_str(), count, value["seed"].get<unsigned long long>());
      print_sequence(value);
    };
  }
};

void print_pictures_written(const nlohmann::json& result, const std::string& folder) {
  std::printf("wrote %d pictures in %s (%s)\n", static_cast<int>(result.at("pictures").size()), folder.c_str(),
              sequence_picture_columns);
}

struct PredictOptions {
  SceneOptions scene;
  ModelOptions models;  // M, T, --policy-config, --alpha, --samples
  ConfigOptions settings{PredictionsSettings::schema()};  // --steps, --sequences
  std::string out, out_dir;
  bool json = false;
};

int predict_command(const ExperimentEntry& entry, const PredictOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  const PredictionsSettings settings = o.settings.apply(PredictionsSettings::schema(), PredictionsSettings{});
  if (!o.out_dir.empty()) {
    const SequenceInputs sequences(o.scene, o.models, o.out_dir);
    nlohmann::json result = entry.run(PredictionsSettings::schema().to_json(settings), sequences.inputs);
    print_pictures_written(result, o.out_dir);
    stamp_experiment(result, entry.name, invocation.command_line, start);
    write_result_json(o.out_dir, result);
    if (o.json) std::cout << result.dump() << std::endl;
    return 0;
  }
  const SequenceInputs one(o.scene, o.models, "");
  const auto robot = one.inputs.robots.make(o.scene.seed);
  const PredictionSequence sequence =
      predict_sequence(*robot, one.manipulation, one.transition, prediction_sequence_config(settings.steps, one.inputs));
  print_sequence(sequence.to_json());
  if (!o.out.empty()) {
    write_rgb_png(o.out, sequence.picture());
    std::printf("wrote %s (%s)\n", o.out.c_str(), sequence_picture_columns);
  }
  if (o.json) std::cout << sequence.to_json().dump() << std::endl;
  return 0;
}

struct GeneralisationOptions {
  SceneOptions scene;
  ModelOptions models;  // M, T, --policy-config, --alpha, --samples
  ConfigOptions settings{GeneralisationSettings::schema()};  // --steps, --episodes, --grasps, --sequences
  std::string out = "runs/generalisation";
  bool json = false;
};

int generalisation_command(const ExperimentEntry& entry, const GeneralisationOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  const GeneralisationSettings settings = o.settings.apply(GeneralisationSettings::schema(), GeneralisationSettings{});
  SequenceInputs sequences(o.scene, o.models, o.out);
  const auto print_sequence_part = sequences.inputs.on_part;
  sequences.inputs.on_part = [&](const std::string& part, const nlohmann::json& value) {
    if (part != "grasp_rate") {
      print_sequence_part(part, value);
      return;
    }
    std::printf("single on %s (%d objects, %d grasps without replacement, %d episodes from seed %llu): grasp rate %.1f %% "
                "(%d / %d)\n",
                o.scene.objects.c_str(), o.scene.count, settings.grasps, settings.episodes,
                static_cast<unsigned long long>(o.scene.seed), 100 * value.at("grasp_rate").get<double>(),
                value.at("successes").get<int>(), value.at("attempts").get<int>());
  };
  nlohmann::json result = entry.run(GeneralisationSettings::schema().to_json(settings), sequences.inputs);
  print_pictures_written(result, o.out);
  stamp_experiment(result, entry.name, invocation.command_line, start);
  write_result_json(o.out, result);
  if (o.json) std::cout << result.dump() << std::endl;
  return 0;
}

}  // namespace

void add_predict_command(CLI::App& app, Commands& commands) {
  const ExperimentEntry& entry = *find_experiment("predictions");
  auto o = std::make_shared<PredictOptions>();
  auto* cmd = app.add_subcommand("predict", "several actions ahead from one image: predicted vs true images");
  o->scene.add_to(*cmd, "mixed", 25);
  add_settings_options(*cmd, entry.settings, o->settings, {"steps"});
  o->models.add_to(*cmd);
  cmd->add_option("--out", o->out, "PNG picture of the sequence");
  cmd->add_option("--out-dir", o->out_dir, "instead: --sequences scenes from --seed on, their pictures and result.json here")
      ->excludes("--out");
  add_settings_options(*cmd, entry.settings, o->settings, {"sequences"});
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [&entry, o](const Invocation& invocation) { return predict_command(entry, *o, invocation); }});
}

void add_generalisation_experiment(CLI::App& experiment, Commands& commands) {
  const ExperimentEntry& entry = *find_experiment("generalisation");
  auto o = std::make_shared<GeneralisationOptions>();
  auto* cmd = experiment.add_subcommand(entry.name, entry.title);
  o->scene.add_to(*cmd, "novel", 25);
  add_settings_options(*cmd, entry.settings, o->settings, {"steps"});
  o->models.add_to(*cmd);
  add_settings_options(*cmd, entry.settings, o->settings, {"episodes", "grasps", "sequences"});
  cmd->add_option("--out", o->out, "folder for result.json and the sequences' pictures")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [&entry, o](const Invocation& invocation) { return generalisation_command(entry, *o, invocation); }});
}

}  // namespace pickahead::cli
