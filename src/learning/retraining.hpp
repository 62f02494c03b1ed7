#pragma once
// The collection's periodic retraining of M beside the robot (a second thread) and its checkpoint.
// Internal to src/learning.

#include <algorithm>
#include <cstdint>
#include <future>

#include "pickahead/learning/collector.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead::collection {

// Writes M with its training report as the collection's checkpoint (config.model_path).
void save_checkpoint(const ManipulationModelHandle& model, const CollectConfig& config, std::int64_t actions,
                     int retrainings, const TrainingReport& report);

// One retraining of M: on a copy of the model and of the first `actions` windows, in a second thread
// (background) or right away.
class Retraining {
 public:
  struct Result {
    ManipulationModelHandle model;
    TrainingReport report;
    std::int64_t actions = 0;  // windows it was trained on
  };

  // Trains on `extra` (CollectConfig::also_train_on) and the first `actions` windows of `all`.
  Retraining(const ManipulationModelHandle& acting, const TrainingSet& extra, const TrainingSet& all,
             std::int64_t actions, ManipulationTrainingConfig config, bool background);
  ~Retraining() {
    if (future_.valid()) future_.wait();  // never leave the thread running past its inputs
  }
  Retraining(const Retraining&) = delete;
  Retraining& operator=(const Retraining&) = delete;

  Result finish() { return future_.get(); }  // waits; rethrows what the training threw

 private:
  std::future<Result> future_;
};

// Halves LibTorch's threads for the lifetime of the object (both collection threads then get their share).
class SharedTorchThreads {
 public:
  explicit SharedTorchThreads(bool share) : previous_(torch_threads()) {
    if (share) configure_torch_threads(std::max(1, previous_ / 2));
  }
  ~SharedTorchThreads() { configure_torch_threads(previous_); }
  // All threads again, e.g. for the last retraining, which nothing runs beside.
  void unshare() { configure_torch_threads(previous_); }
  SharedTorchThreads(const SharedTorchThreads&) = delete;
  SharedTorchThreads& operator=(const SharedTorchThreads&) = delete;

 private:
  int previous_ = 1;
};

}  // namespace pickahead::collection
