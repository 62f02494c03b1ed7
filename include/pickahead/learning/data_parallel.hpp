#pragma once
// Data-parallel training over several processes (docs/distributed-training.md): every rank holds the
// whole model and the whole dataset, computes its contiguous shard of each global batch, and the ranks
// sum their gradients (LibTorch's c10d over Gloo, TCP). The C++ frontend has no DistributedDataParallel,
// so the trainings call these collectives by hand. LibTorch-free header (the c10d objects are behind a
// pimpl).

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pickahead {

struct DataParallelConfig {
  int world_size = 1;  // processes taking part
  int rank = 0;        // this process, 0 .. world_size - 1; rank 0 serves the store and writes the files
  std::string store;   // tcp://HOST:PORT of rank 0's store; needed when world_size > 1
  double timeout_s = 600.0;  // connecting, and each collective (a dead peer shows up at the latest here)

  // Throws ConfigError naming the field and its value (e.g. "data_parallel.rank = 2 ...").
  void validate() const;
  bool distributed() const { return world_size > 1; }
};

// The address of a tcp://HOST:PORT store (validated like DataParallelConfig::store).
struct StoreAddress {
  std::string host;
  int port = 0;
};
StoreAddress parse_store_address(const std::string& store);

// Samples [begin, end) of shard `shard` when a batch of `batch_size` is cut into `shards` contiguous
// shards whose sizes differ by at most one (the first batch_size % shards shards get one more).
struct ShardRange {
  std::size_t begin = 0, end = 0;
  std::size_t size() const { return end - begin; }
};
ShardRange shard_range(std::size_t batch_size, int shards, int shard);

// The shards of every global batch and which of them this process computes: world_size ranks times
// micro_batches shards each; rank r computes shards r * micro_batches ... (r + 1) * micro_batches - 1,
// one after another. So one process with micro_batches = W computes exactly what W ranks compute.
struct ShardAssignment {
  int shards = 1;  // in every global batch
  int first = 0;   // this process's first shard
  int count = 1;   // this process's shards (micro_batches)
};

// A connected group of ranks (c10d TCPStore + ProcessGroupGloo). With world_size 1 there is no
// communication at all and every collective returns at once. Blocking calls; every rank must make the
// same calls in the same order (a collective waits for all ranks, at most timeout_s).
class ProcessGroup {
 public:
  // Validates the config and connects: rank 0 starts the store at HOST:PORT (it must be an address of
  // rank 0's machine), the others connect to it; all wait until world_size ranks have joined.
  explicit ProcessGroup(const DataParallelConfig& config);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return config_.rank; }
  int world_size() const { return config_.world_size; }
  bool writes_files() const { return config_.rank == 0; }  // only rank 0 writes checkpoints and models
  ShardAssignment shards(int micro_batches) const;

  // Element-wise sum over the ranks, in place.
  void allreduce_sum(std::vector<double>& values);
  // Rank 0's values on every rank.
  void broadcast_from_rank0(std::vector<double>& values);
  void barrier();

  class Impl;  // c10d (src/learning/data_parallel_tensors.hpp); null with world_size 1
  Impl* impl() const { return impl_.get(); }

 private:
  DataParallelConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickahead
