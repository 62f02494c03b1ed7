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

namespace pickahead::cli {

namespace {

struct CollectOptions {
  SceneOptions scene;
  std::vector<std::string> also_objects;  // scenes that alternate with --objects, episode by episode
  std::vector<int> also_counts;
  CollectConfig config;
  bool inline_training = false;
  std::string model_config;
  std::string objective = "single";
  int worker = -1;  // -1: not a worker
  bool json = false;
};

int collect_command(const CollectOptions& o) {
  CollectConfig config = o.config;
  config.object_set = o.scene.objects;
  config.object_count = o.scene.count;
  config.seed = o.scene.seed;
  if (o.also_objects.size() != o.also_counts.size()) {
    throw CLI::ValidationError("--also-count", "give one count per --also-objects set (" +
                               std::to_string(o.also_objects.size()) + " sets, " + std::to_string(o.also_counts.size()) +
                               " counts)");
  }
  std::vector<RobotFactory> robots = {o.scene.robot_factory()};
  for (std::size_t k = 0; k < o.also_objects.size(); ++k) {
    config.alternate_scenes.push_back({o.also_objects[k], o.also_counts[k]});
    SceneOptions scene = o.scene;
    scene.objects = o.also_objects[k];
    scene.count = o.also_counts[k];
    robots.push_back(scene.robot_factory());
  }
  config.background_training = !o.inline_training;
  if (o.worker >= 0) config.worker = o.worker;
  config.policy.objective = grasp_objective_from_string(o.objective);
  if (!o.model_config.empty()) config.model = ManipulationModelConfig::from_json(read_json_file(o.model_config));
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
  CollectConfig& c = options->config;
  c.training.max_epochs = 8;  // periodic retraining warm-starts: fewer epochs suffice
  auto* cmd = app.add_subcommand("collect", "self-supervised data collection with periodic retraining of M");
  options->scene.add_to(*cmd, "mixed", 25);
  cmd->add_option("--also-objects", options->also_objects,
                  "object sets whose scenes alternate with --objects, episode by episode (e.g. blocks)")
      ->check(CLI::IsMember(std::vector<std::string>{"blocks", "mixed", "novel"}));
  cmd->add_option("--also-count", options->also_counts, "objects per --also-objects scene, one per set")
      ->check(CLI::Range(1, 500));
  cmd->add_option("--also-train-on", c.also_train_on,
                  "datasets whose windows every retraining uses beside the collection's own (e.g. earlier collections)")
      ->check(existing_dataset());
  cmd->add_option("--primitive-epsilon", c.primitive_epsilon,
                  "share of non-random actions that are the best action of a uniformly drawn primitive (4 openings, 2 shifts)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--actions", c.actions, "actions in the dataset when done")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--db", c.db_path,
                  "dataset, created or resumed: a SQLite file (PATH or sqlite:PATH) or postgresql://USER@HOST:PORT/DB")
      ->required();
  cmd->add_option("--model-out", c.model_path, "checkpoint of M (default: DB.model.pt for a SQLite file)");
  cmd->add_option("--worker", options->worker,
                  "run as collector K of several on one dataset: own scenes, no retraining, acting with the newest M "
                  "that `train manipulation --follow` publishes into the dataset")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--retrain-every", c.retrain_every, "actions between retrainings")
      ->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--random-actions", c.random_actions, "random actions first (at 30000 actions; scaled)")
      ->check(CLI::Range(0, 10000000))->capture_default_str();
  cmd->add_option("--epsilon-zero-at", c.epsilon_zero_at, "epsilon reaches 0 here (at 30000 actions; scaled)")
      ->check(CLI::Range(0, 10000000))->capture_default_str();
  cmd->add_option("--random-shift-probability", c.random_shift_probability, "share of shifts among the random actions")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  cmd->add_option("--episode-actions", c.episode_actions, "actions per scene")
      ->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--episode-failure-limit", c.episode_failure_limit,
                  "a fresh scene after this many failed grasps in a row (0: never)")
      ->check(CLI::Range(0, 10000000))->capture_default_str();
  const auto& training = ManipulationTrainingConfig::schema();
  cmd->add_option("--epochs", c.training.max_epochs, "at most this many epochs per retraining")
      ->check(field_range(training, "max_epochs"))->capture_default_str();
  cmd->add_option("--lr", c.training.learning_rate, "Adam learning rate of the retraining")
      ->check(field_range(training, "learning_rate"))->capture_default_str();
  cmd->add_option("--steps-per-epoch", c.training.max_steps_per_epoch, "cap per epoch (0: full pass)")
      ->check(field_range(training, "max_steps_per_epoch"))->capture_default_str();
  cmd->add_flag("--inline-training", options->inline_training,
                "retrain between actions (the robot waits) instead of beside the collection, one interval behind");
  cmd->add_option("--model-config", options->model_config, "JSON file with the architecture of M (widths)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--objective", options->objective,
                  "what the greedy part maximises: single (reward) or multiple (expected objects, for multi-object grasps)")
      ->check(CLI::IsMember(std::vector<std::string>{"single", "multiple"}))
      ->capture_default_str();
  cmd->add_option("--rotations", c.policy.maps.rotations, "rotations of the reward maps")
      ->check(field_range(RewardMapConfig::schema(), "rotations"))->capture_default_str();
  cmd->add_flag("--json", options->json, "print the summary as one JSON object on the last line");
  commands.push_back({cmd, [options](const Invocation&) { return collect_command(*options); }});
}

}  // namespace pickahead::cli
