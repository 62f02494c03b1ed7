#pragma once
// The tensor side of data parallelism (include/pickahead/learning/data_parallel.hpp), shared by the
// trainings of M and T. Internal header: it needs LibTorch.

#include <torch/torch.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "pickahead/learning/data_parallel.hpp"

namespace pickahead::data_parallel {

// In-place element-wise sum over the ranks. The tensors are packed into one flat buffer per dtype, so a
// whole model's gradient is one allreduce (one latency instead of one per tensor).
void allreduce_sum(ProcessGroup& group, const std::vector<torch::Tensor>& tensors);
// Rank 0's values in every rank's tensors (packed like allreduce_sum).
void broadcast_from_rank0(ProcessGroup& group, const std::vector<torch::Tensor>& tensors);
// Parameters and buffers of rank 0, so that all ranks start from the same weights.
void broadcast_module(ProcessGroup& group, const torch::nn::Module& module);
// Sums the gradients of `parameters` (those that have one) over the ranks: each rank's loss is already
// scaled by its share of the global batch, so the sum is the gradient of the global batch's mean loss.
void allreduce_gradients(ProcessGroup& group, const std::vector<torch::Tensor>& parameters);

// The batch statistics (BatchNorm's running buffers) of one step computed in shards: each shard starts
// from the buffers before the step, and afterwards they hold the mean of all shards' buffers, over the
// process's shards and then over the ranks (as DDP without SyncBatchNorm, with the buffers averaged).
class ShardedBuffers {
 public:
  ShardedBuffers(const torch::nn::Module& module, const ShardAssignment& shards, ProcessGroup* group);
  void before_shard();  // back to the values before the step
  void after_shard();   // adds this shard's values to the sum
  void finish();        // the mean of the shards, on every rank

 private:
  std::vector<torch::Tensor> buffers_, before_, sum_;
  ShardAssignment shards_;
  ProcessGroup* group_;
};

// Random draws inside the networks (dropout) while a step is computed in shards: each shard draws from
// a generator seeded by the step and the shard's index, so a shard draws the same wherever it is
// computed; afterwards the default generator is back where it was, identical on every rank, for the
// draws made for the whole global batch.
class ShardRandomness {
 public:
  explicit ShardRandomness(std::uint64_t step_seed);
  ~ShardRandomness();
  ShardRandomness(const ShardRandomness&) = delete;
  ShardRandomness& operator=(const ShardRandomness&) = delete;
  void seed_shard(int shard) const;

 private:
  std::uint64_t step_seed_;
  torch::Tensor saved_state_;
};

}  // namespace pickahead::data_parallel
