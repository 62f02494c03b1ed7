#pragma once
// Supervised training of the manipulation model M on a TrainingSet (paper IV-A): Adam, batches of 32,
// loss on the executed primitive's channel plus the type head, validation split by episode, early
// stopping on the validation loss, the best epoch's weights kept. Data parallel over several processes
// (data_parallel.hpp, docs/distributed-training.md), with an optional per-epoch checkpoint to resume
// from. LibTorch-free header.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/schema_json.hpp"
#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

struct ManipulationTrainingConfig : SchemaJson<ManipulationTrainingConfig> {
  int batch_size = 32;
  double learning_rate = 1e-4;    // Adam
  int max_epochs = 40;
  int patience = 4;               // epochs without a better validation loss before stopping
  double validation_fraction = 0.2;  // of the episodes (at least one episode when there are two or more)
  bool augment_half_turn = true;  // a grasp turned by 180 degrees is the same grasp (not so for shifts)
  double type_weight = 0.5;       // weight of the type head's cross-entropy
  // Cap on optimizer steps per epoch (0 = a full pass): keeps periodic retraining during collection
  // bounded while the data grows.
  int max_steps_per_epoch = 0;
  // With a teacher (train_manipulation's `teacher`): the share of the loss that matches the teacher's
  // rewards on all six channels and its type probabilities; the rest is the loss on the labels.
  double distillation_weight = 0.8;
  // Each global batch is computed in world_size x micro_batches shards, this process's one after another
  // (gradients accumulated, BatchNorm statistics per shard and their running buffers averaged), so one
  // process with micro_batches = W computes exactly what W ranks compute. 1 = the whole batch at once.
  int micro_batches = 1;
  std::uint64_t seed = 0;

  // Every field with its JSON name and range (the CLI's options check the same ranges).
  static const ConfigSchema<ManipulationTrainingConfig>& schema();
};

struct EpochReport {
  int epoch = 0;
  double train_loss = 0.0;
  double validation_loss = 0.0;
  double validation_accuracy = 0.0;  // reward > 0.5 vs. label > 0.5 on the executed channel
  double seconds = 0.0;
};

struct TrainingReport {
  std::vector<EpochReport> epochs;
  int best_epoch = 0;
  double best_validation_loss = 0.0;
  double best_validation_accuracy = 0.0;
  std::size_t train_samples = 0;
  std::size_t validation_samples = 0;
  bool resumed = false;  // from run.checkpoint_path
  nlohmann::json to_json() const;
};

// How a run is carried out, beside what it learns (the config).
struct ManipulationTrainingRun {
  // Written after every epoch (atomically; by rank 0 only) and resumed from when it exists: model,
  // optimizer, random states, epoch reports and the best epoch's weights, so a killed and restarted run
  // ends with the weights of an uninterrupted one. Empty = no checkpoint.
  std::string checkpoint_path;
  ProcessGroup* parallel = nullptr;  // data parallel with these ranks; null = this process alone
};

// Trains `model` in place (warm start from its current weights); at the end it holds the weights of the
// epoch with the lowest validation loss (on the labels) and is in eval mode. Throws std::invalid_argument
// for an empty set.
//
// Distillation: with a non-empty `teacher` (e.g. a wider M), every training window, after augmentation,
// also gets the teacher's eval-mode outputs as soft targets for all six reward channels and the type
// head, a much richer signal than the one executed primitive's label (Hinton et al. 2015). A narrower,
// faster M can so learn what a wider one learned from the same data.
//
// Data parallel (run.parallel): every rank passes the same data, config and teacher; rank 0's initial
// weights are broadcast; each rank computes its shards of every batch and the gradients are summed; the
// validation set is sharded too, so every rank takes the same early-stopping decision and ends with the
// same weights. on_epoch is called on every rank.
TrainingReport train_manipulation(const ManipulationModelHandle& model, const TrainingSet& data,
                                  const ManipulationTrainingConfig& config,
                                  const std::function<void(const EpochReport&)>& on_epoch = {},
                                  const ManipulationModelHandle& teacher = {},
                                  const ManipulationTrainingRun& run = {});

}  // namespace pickahead
