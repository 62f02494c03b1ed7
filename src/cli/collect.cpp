// pickahead collect: self-supervised collection with periodic retraining of M (resumable).

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/collector.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::cli {

namespace {

struct CollectOptions {
  SceneOptions scene;
  std::vector<std::string> also_objects;  // scenes that alternate with --objects, episode by episode
  std::vector<int> also_counts;
  ConfigOptions fields{CollectConfig::schema()};
  std::string model_config;
  bool json = false;
};

// The config: its defaults, the options given for its fields, the scene options, --also-objects with
// --also-count as the alternate scenes and --model-config's architecture.
CollectConfig collect_config(const CollectOptions& o) {
  if (o.also_objects.size() != o.also_counts.size()) {
    throw CLI::ValidationError("--also-count", "give one count per --also-objects set (" +
                               std::to_string(o.also_objects.size()) + " sets, " + std::to_string(o.also_counts.size()) +
                               " counts)");
  }
  CollectConfig config = o.fields.apply(CollectConfig::schema(), CollectConfig{});
  config.object_set = o.scene.objects;
  config.object_count = o.scene.count;
  config.seed = o.scene.seed;
  for (std::size_t k = 0; k < o.also_objects.size(); ++k) config.alternate_scenes.push_back({o.also_objects[k], o.also_counts[k]});
  if (!o.model_config.empty()) config.model = ManipulationModelConfig::from_json(read_json_file(o.model_config));
  return config;
}

int collect_command(const CollectOptions& o) {
  const CollectConfig config = collect_config(o);
  std::vector<RobotFactory> robots = {o.scene.robot_factory()};
  for (const CollectScene& alternate : config.alternate_scenes) {
    SceneOptions scene = o.scene;
    scene.objects = alternate.object_set;
    scene.count = alternate.object_count;
    robots.push_back(scene.robot_factory());
  }
  const std::string shown = redact_dataset_location(config.db_path);
  if (config.worker) {
    std::fprintf(stderr, "worker %d collecting into %s until it holds %d actions (%d random, epsilon 0 at %d), "
                 "acting with the newest M a trainer publishes there\n",
                 *config.worker, shown.c_str(), config.actions, config.scaled_random_actions(),
                 config.scaled_epsilon_zero_at());
  } else {
    std::fprintf(stderr, "collecting into %s: %d actions (%d random, epsilon 0 at %d), retraining every %d (%s)\n",
                 shown.c_str(), config.actions, config.scaled_random_actions(), config.scaled_epsilon_zero_at(),
                 config.retrain_every, config.background_training ? "beside the collection" : "inline");
  }
  const bool tty = stderr_is_terminal();
  ProgressReporter progress({"actions", config.actions, 0, tty});
  const CollectSummary summary = collect(robots, config, [&](const CollectProgress& p) {
    if (!p.event.empty()) progress.message("[" + std::to_string(p.actions) + "] " + p.event);
    if (tty || p.actions % 100 == 0 || p.actions == p.target) {
      char detail[96];
      std::snprintf(detail, sizeof detail, "grasp rate (last 200) %.1f %%  eps %.2f", 100 * p.recent_grasp_rate, p.epsilon);
      progress.show(p.progress, detail);
    }
  });
  progress.finish();
  std::printf(config.worker ? "collected %lld -> %lld actions in %.1f s, %d published models picked up, grasp rate of this run %.1f %%\n"
                            : "collected %lld -> %lld actions in %.1f s, %d retrainings, grasp rate of this run %.1f %%\n",
              static_cast<long long>(summary.actions_before), static_cast<long long>(summary.actions_after),
              summary.wall_time_s, summary.retrainings, 100 * summary.grasp_rate);
  const CollectTiming& t = summary.timing;
  std::printf("time: policy %.1f s, robot (simulation) %.1f s, shift rewards %.1f s, dataset %.1f s, retraining %.1f s "
              "(%s)\n",
              t.policy_s, t.robot_s, t.shift_reward_s, t.dataset_s, t.retraining_s,
              config.background_training ? "waiting at the swaps" : "inline");
  if (o.json) std::cout << summary.to_json().dump() << std::endl;
  return 0;
}

}  // namespace

void add_collect_command(CLI::App& app, Commands& commands) {
  auto options = std::make_shared<CollectOptions>();
  ConfigOptions& fields = options->fields;
  auto* cmd = app.add_subcommand("collect", "self-supervised data collection with periodic retraining of M");
  options->scene.add_to(*cmd, "mixed", 25);
  cmd->add_option("--also-objects", options->also_objects,
                  "object sets whose scenes alternate with --objects, episode by episode (e.g. blocks)")
      ->check(CLI::IsMember(sim::object_set_names().names()));
  cmd->add_option("--also-count", options->also_counts, "objects per --also-objects scene, one per set")
      ->check(field_range(CollectScene::schema(), "object_count"));
  fields.add(*cmd, "also_train_on", "--also-train-on")->check(existing_dataset());
  fields.add(*cmd, "primitive_epsilon", "--primitive-epsilon");
  fields.add(*cmd, "actions", "--actions");
  fields.add(*cmd, "db_path", "--db")->required();
  fields.add(*cmd, "model_path", "--model-out");
  fields.add(*cmd, "worker", "--worker");
  fields.add(*cmd, "retrain_every", "--retrain-every");
  fields.add(*cmd, "random_actions", "--random-actions");
  fields.add(*cmd, "epsilon_zero_at", "--epsilon-zero-at");
  fields.add(*cmd, "random_shift_probability", "--random-shift-probability");
  fields.add(*cmd, "episode_actions", "--episode-actions");
  fields.add(*cmd, "episode_failure_limit", "--episode-failure-limit");
  fields.add(*cmd, "training.max_epochs", "--epochs", "at most this many epochs per retraining");
  fields.add(*cmd, "training.learning_rate", "--lr", "Adam learning rate of the retraining");
  fields.add(*cmd, "training.max_steps_per_epoch", "--steps-per-epoch", "cap per epoch (0: full pass)");
  fields.add_flag(*cmd, "background_training", "--inline-training", false,
                  "retrain between actions (the robot waits) instead of beside the collection, one interval behind");
  cmd->add_option("--model-config", options->model_config, "JSON file with the architecture of M (widths)")
      ->check(CLI::ExistingFile);
  fields.add(*cmd, "policy.objective", "--objective",
             "what the greedy part maximises: single (reward) or multiple (expected objects, for multi-object grasps)");
  fields.add(*cmd, "policy.maps.rotations", "--rotations", "rotations of the reward maps");
  cmd->add_flag("--json", options->json, "print the summary as one JSON object on the last line");
  commands.push_back({cmd, [options](const Invocation&) { return collect_command(*options); }});
}

}  // namespace pickahead::cli
