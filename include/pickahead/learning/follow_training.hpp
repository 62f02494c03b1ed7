#pragma once
// A trainer beside many collectors (paper IV-A: M trained on a computer of its own while the robot
// collected): it follows a dataset that workers (collect --worker K) write into, retrains M each time
// `retrain_every` new actions have arrived from all of them together, and publishes every checkpoint
// into the dataset (published_models.hpp), where the workers pick it up between actions.
//
// Resumable after kill -9: the dataset is the whole state. A restarted trainer warm-starts from the
// newest published M and its action count; a retraining that was cut off is simply done again.
// LibTorch-free header.

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/models/manipulation_config.hpp"

namespace pickahead {

struct FollowTrainingConfig {
  std::string db;                  // the dataset (a --db value), usually postgresql://...
  int retrain_every = 500;         // retrain each time this many new actions have arrived
  // Stop after the retraining that saw at least this many actions; 0: the collection's target (the
  // dataset's collection config, field "actions"), or never when it has none.
  std::int64_t until_actions = 0;
  double poll_interval_s = 1.0;    // how often to count the dataset's actions while waiting
  std::string model_out;           // also write each checkpoint here (e.g. a shared folder); optional
  std::string training_command;    // recorded in each checkpoint's metadata
  ManipulationModelConfig model;   // the architecture of the first M, when none is published yet
  ManipulationTrainingConfig training;

  nlohmann::json to_json() const;
};

struct FollowEvent {
  std::int64_t trained_on_actions = 0;  // actions whose windows the retraining saw
  std::int64_t published_id = 0;
  TrainingReport report;
  double training_s = 0.0;
  double actions_per_s = 0.0;  // arrival rate of new actions since the trainer started
};

struct FollowSummary {
  int retrainings = 0;              // by this run
  std::int64_t trained_on_actions = 0;
  std::int64_t published_id = 0;    // the last one published (0: none)
  double wall_time_s = 0.0;
  double training_s = 0.0;          // of it, training
  nlohmann::json to_json() const;
};

// Runs until `until_actions` (see above). `on_retrained` after each publication; `on_waiting` with the
// dataset's action count each time it looked and found too few new ones.
FollowSummary follow_and_retrain(const FollowTrainingConfig& config,
                                 const std::function<void(const FollowEvent&)>& on_retrained = {},
                                 const std::function<void(std::int64_t actions)>& on_waiting = {});

}  // namespace pickahead
