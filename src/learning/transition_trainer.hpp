#pragma once
// One training run's networks and optimizers, and one optimizer step of T on a global batch (computed
// in shards: data_parallel.hpp). Internal to src/learning (includes LibTorch).

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead::transition_training {

constexpr std::size_t window_values = transition_window_px * transition_window_px;

struct Batch {
  torch::Tensor before, after, condition;
};

// The pairs indices[begin, end) as a batch, each mirrored at random when `augment` is set.
Batch gather(const TransitionPairs& pairs, const std::vector<std::int64_t>& indices, std::size_t begin, std::size_t end,
             bool augment, std::mt19937_64& rng);

struct Losses {
  double generator = 0.0, discriminator = 0.0, l1 = 0.0, kl = 0.0;
};

// One shard of a global batch (data_parallel.hpp): its pairs and its share of the batch.
struct Shard {
  int index = 0;
  std::int64_t begin = 0, size = 0;  // in the global batch
  double weight = 1.0;               // size / global batch size: the shards' weighted losses sum to the mean
  Batch batch;
};

// A draw for the whole global batch (identical on every rank), of which each shard takes its rows.
struct GlobalDraw {
  torch::Tensor values;  // undefined: nothing drawn
  torch::Tensor of(const Shard& shard) const { return values.narrow(0, shard.begin, shard.size); }
};

// The networks and optimizers of one training run.
struct Trainer {
  TransitionModel model;
  TransitionTrainingConfig config;
  std::unique_ptr<torch::optim::Adam> generator_optimizer;      // G (+ E)
  std::unique_ptr<torch::optim::Adam> discriminator_optimizer;  // D (+ D2)
  ProcessGroup* group = nullptr;
  ShardAssignment shards;

  Trainer(const TransitionModelConfig& model_config, const TransitionTrainingConfig& training, ProcessGroup& process_group);

  // Gaussian noise on the discriminators' window inputs, for the whole batch.
  GlobalDraw window_noise(std::int64_t batch_size) const;
  torch::Tensor noisy(const torch::Tensor& x, const GlobalDraw& noise, const Shard& shard) const;

  // Sums the gradients over the ranks and steps.
  void step_optimizer(torch::optim::Adam& optimizer);

  // This process's shards of the batch.
  std::vector<Shard> local_shards(const Batch& batch) const;

  // One optimizer step of D (and D2), then of G (and E), on a global batch. Each process computes its
  // shards; every random draw outside the networks is made for the whole batch, in the order in which
  // the single-process code drew them before sharding existed (GCC evaluates the operands of `a + b`
  // right to left), so that one shard reproduces earlier runs; draws inside the networks (dropout) are
  // seeded per shard (data_parallel::ShardRandomness). `step_seed` seeds those.
  Losses step(const Batch& batch, std::uint64_t step_seed);
};

}  // namespace pickahead::transition_training
