#pragma once
// Self-supervised data collection (paper IV-A): random actions first, then epsilon-greedy with epsilon
// falling linearly to zero, M retrained periodically on all data so far (warm start), every action
// stored with its before and after images. Each scene is the acting loop (agent/acting_loop.hpp) on a
// fresh robot from a RobotFactory (the simulation: a new scene per seed). Resumable: the dataset and the last
// checkpoint are the state; a killed run continues where it stopped, losing at most the action in flight.
//
// Background training (the default). As in the paper, where M trained on another computer while the
// robot kept collecting, the retraining at action k * E (E = retrain_every) runs in a second thread on a
// copy of M and of the first k * E windows, while the robot acts with the model trained at (k - 1) * E.
// At action (k + 1) * E the collection waits for it if needed, swaps it in, writes the checkpoint and
// starts the next one. Nothing depends on timing: a run is the same for a seed, and a resumed run
// restarts the lost retraining from the checkpoint on the same windows. The two threads split LibTorch's
// threads; the acting thread draws nothing from LibTorch's random generator (training reseeds it).
// The last retraining (at `actions`) runs in the foreground, so the final checkpoint has seen all data.
//
// Worker mode (`worker` set; many collectors, e.g. on several machines, writing into one PostgreSQL
// dataset): no retraining here. Worker K runs scenes of its own (episode_seed) and acts with the newest M
// that a trainer (follow_training.hpp) published into the dataset, picked up between actions; before the
// first one, with a fresh M (the random phase needs none). The schedule (epsilon, the end at `actions`)
// follows the actions of all workers together.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

// A scene kind of a collection: which objects, how many.
struct CollectScene {
  std::string object_set = "blocks";
  int object_count = 40;

  static const ConfigSchema<CollectScene>& schema();
};

// Every field is in schema() (docs/config.md, "collection"); `pickahead collect`'s options for them come
// from it.
struct CollectConfig {
  std::string db_path;
  std::string model_path;   // checkpoint of M, rewritten after every retraining (default: <db>.model.pt)
  std::string object_set = "mixed";
  int object_count = 25;
  int actions = 30000;          // the dataset holds this many actions when collection ends
  // Schedule at full scale (30000 actions); both scale down with `actions` below that.
  int random_actions = 4000;    // purely random actions at the start
  int epsilon_zero_at = 30000;  // epsilon falls linearly from 1 after the random phase to 0 here
  int retrain_every = 500;      // actions between retrainings of M
  bool background_training = true;  // retrain beside the collection (header comment), else in between
  int episode_actions = 300;    // a fresh scene (new objects) after this many actions
  // ... or after this many failed grasps in a row (0: never). A greedy M that rates the bare floor by a
  // wall highly can otherwise fail there for the rest of the episode (seen: 276 of 300 grasps failed).
  int episode_failure_limit = 20;
  // Episodes cycle through the primary scene (object_set x object_count) and these: e.g. blocks beside
  // mixed, so that multi-object grasps occur in the data.
  std::vector<CollectScene> alternate_scenes;
  double random_shift_probability = 0.1;  // share of shifts among random actions (the paper: ~6 %)
  // Exploration over the primitives: with this probability a non-random action is the best action of
  // one primitive drawn uniformly from the four grasp openings and the two shifts (not thresholded into
  // a shift or "empty"), so that every opening and the shifts keep being tried once the greedy policy
  // prefers one grasp everywhere.
  double primitive_epsilon = 0.0;
  double shift_reward_radius_m = 0.065;   // shift reward: best grasp reward within a 0.13 m square
  // ... less this margin, above the change between two measured images of an unchanged bin: at most
  // 0.012 over 30 row3 scenes with the shipped M (`experiment physics --seed 100 --episodes 0
  // --edge-trials 0 --shift-trials 0`, dev seeds 100-129); docs/simulation.md, "The shift reward"
  double shift_reward_noise_margin = 0.02;
  // Datasets whose windows every retraining uses beside the collection's own (read once at the start),
  // e.g. the earlier collections: retrained on a few thousand new windows only, a warm-started M forgot
  // how to grasp in `mixed` scenes within ten episodes.
  std::vector<std::string> also_train_on;
  std::uint64_t seed = 0;
  std::optional<int> worker;  // worker mode (header comment): this collector's number K >= 0
  ManipulationModelConfig model;
  ManipulationTrainingConfig training = default_retraining();
  LearnedPolicyConfig policy;   // the greedy part of epsilon-greedy

  static const ConfigSchema<CollectConfig>& schema();
  // A retraining warm-starts from the last M: fewer epochs than a training from scratch suffice.
  static ManipulationTrainingConfig default_retraining();

  // The schedule actually used for `actions` (scaled down below 30000 actions).
  int scaled_random_actions() const;
  int scaled_epsilon_zero_at() const;
  double epsilon_at(std::int64_t action_index) const;  // 1 during the random phase
  // Seed of this collector's episode k (counted per worker in worker mode): seed * 1000003 + k, plus
  // (K + 1) * 10^12 for worker K, so that workers never run the same scene.
  std::uint64_t episode_seed(std::uint64_t episode) const;
  // Which scene episode k (0-based, counted over the dataset) uses: 0 the primary, j alternate_scenes[j - 1].
  std::size_t scene_index(std::uint64_t episode) const { return episode % (alternate_scenes.size() + 1); }
  CollectScene scene(std::size_t index) const { return index == 0 ? CollectScene{object_set, object_count} : alternate_scenes[index - 1]; }
  nlohmann::json alternate_scenes_json() const;
  // The dataset's record of the collection: the schema's JSON without the locations (db_path,
  // model_path), the worker and the policy (its objective only), with the schedule as used (scaled) and
  // `robot`, the factory's description.
  nlohmann::json to_json(const nlohmann::json& robot = {}) const;
};

struct CollectProgress {
  std::int64_t actions = 0;      // in the dataset
  std::int64_t target = 0;
  ProgressReading progress;      // of the actions: the rate of this run (not of the actions before it), ETA
  double recent_grasp_rate = 0.0;  // over the last 200 grasps
  double epsilon = 0.0;
  int retrainings = 0;
  std::string event;             // e.g. "retrained: validation loss 0.41" (empty for a plain action)
};

// Where a collection's wall time went, in seconds (the rest: loading the dataset, scene set-up).
struct CollectTiming {
  double policy_s = 0.0;        // the greedy policy's decisions (reward maps and choice)
  double robot_s = 0.0;         // executing actions and taking images (the simulation)
  double shift_reward_s = 0.0;  // reward maps before and after each shift
  double dataset_s = 0.0;       // storing actions and images, and their training windows
  double retraining_s = 0.0;    // inline retrainings, or waiting for background ones at the swaps
};

struct CollectSummary {
  std::int64_t actions_before = 0;  // in the dataset when this run started (resume)
  std::int64_t actions_after = 0;
  int retrainings = 0;
  double wall_time_s = 0.0;
  double grasp_rate = 0.0;          // of this run's grasps
  CollectTiming timing;
  nlohmann::json to_json() const;
};

// `robots` makes the robot of each scene; its scenes must hold `object_set` x `object_count` (the
// dataset's episodes say so).
CollectSummary collect(const RobotFactory& robots, const CollectConfig& config,
                       const std::function<void(const CollectProgress&)>& on_progress = {});
// With alternate scenes: `robots[0]` makes the primary scene, `robots[k]` alternate_scenes[k - 1].
CollectSummary collect(const std::vector<RobotFactory>& robots, const CollectConfig& config,
                       const std::function<void(const CollectProgress&)>& on_progress = {});

// Reward of a shift (docs/architecture.md): change of the best grasp reward of M within a square of side
// 2 * radius around the shift's position, before vs. after, less `noise_margin`, clamped to [0, 1]. The
// margin is what the change is between two images of an unchanged bin (sensor noise through M), so that
// a shift that moved nothing earns nothing.
double shift_reward(const ManipulationModelHandle& model, const OrthographicImage& before,
                    const OrthographicImage& after, const Action& shift, double radius_m,
                    const RewardMapConfig& maps = {}, double noise_margin = 0.0);
// M's best grasp reward within the square of side 2 * radius_m around (x, y) in `maps` (of `image`):
// what shift_reward compares.
double best_grasp_reward_near(const RewardMaps& maps, const OrthographicImage& image, double x_m, double y_m,
                              double radius_m);

}  // namespace pickahead
