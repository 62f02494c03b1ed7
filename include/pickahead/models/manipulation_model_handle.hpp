#pragma once
// LibTorch-free access to a manipulation model M: create, load, save, and evaluate it on windows.
// The reward maps (rewards/reward_maps.hpp) and the learned policies take a handle. Copies of a handle
// share one network; use a network from one thread at a time.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pickahead/models/manipulation_config.hpp"

namespace pickahead {

struct WindowPrediction {
  int count = 0;
  std::vector<float> rewards;  // [count, 6]: sigmoid reward per primitive
  std::vector<float> types;    // [count, 3]: type probabilities (GraspType order)

  float reward(int window, Primitive primitive) const {
    return rewards[static_cast<std::size_t>(window) * primitive_count + static_cast<std::size_t>(index_of(primitive))];
  }
  float type_probability(int window, GraspType type) const {
    return types[static_cast<std::size_t>(window) * manipulation_type_count + static_cast<std::size_t>(type)];
  }
};

class ManipulationModelHandle {
 public:
  struct Impl;  // holds the LibTorch module (src/models)

  ManipulationModelHandle() = default;  // empty: no network
  explicit ManipulationModelHandle(std::shared_ptr<Impl> impl);

  // A freshly initialised network (LibTorch's default initialisation after torch::manual_seed(seed), which
  // reseeds LibTorch's global generator), in eval mode.
  static ManipulationModelHandle create(const ManipulationModelConfig& config, std::uint64_t seed);
  // Loads a file written by save / save_manipulation_model, in eval mode. Throws std::runtime_error
  // naming the path when it is not a pickahead manipulation model.
  static ManipulationModelHandle load(const std::string& path);
  // Writes the network with the given metadata (its config is replaced by this network's config).
  void save(const std::string& path, ModelMetadata metadata) const;

  // A separate network with the same config, weights, BatchNorm statistics, mode and metadata (e.g. to
  // train in another thread while this one acts).
  ManipulationModelHandle clone() const;
  // Copies the weights and BatchNorm statistics of `source` (same config, else std::invalid_argument naming
  // the differences) into this network, which every copy of this handle sees.
  void copy_weights_from(const ManipulationModelHandle& source);

  bool empty() const { return impl_ == nullptr; }
  const ManipulationModelConfig& config() const;
  const ModelMetadata& metadata() const;

  // M in eval mode on `windows`: n normalised 32 x 32 windows (normalize_depths), row-major,
  // concatenated. Throws std::invalid_argument when the size is not a multiple of 32 * 32.
  WindowPrediction predict_windows(const std::vector<float>& windows) const;

  const std::shared_ptr<Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<Impl> impl_;
};

// Reads only the metadata of a model file. Throws like ManipulationModelHandle::load.
ModelMetadata read_model_metadata(const std::string& path);

}  // namespace pickahead
