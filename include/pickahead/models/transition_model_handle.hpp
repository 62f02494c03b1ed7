#pragma once
// LibTorch-free access to a transition model T: create, load, save, and run its generator on windows.
// Prediction with uncertainty (N samples, variance, patching into the image) is prediction/transition_predictor.hpp.
// Copies of a handle share one network; use a network from one thread at a time.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pickahead/models/transition_config.hpp"

namespace pickahead {

// One generator call: `count` windows in [-1, 1], each with its primitive, reward and (for bicycle and
// vae) latent vector.
struct TransitionBatch {
  std::vector<float> before;             // [count, 64, 64]
  std::vector<std::int64_t> primitive;   // [count] index_of(Primitive)
  std::vector<float> reward;             // [count]
  std::vector<float> z;                  // [count, latent_size]; empty for pix2pix
  bool keep_dropout = false;             // pix2pix: sample with dropout on

  int count() const { return static_cast<int>(reward.size()); }
};

class TransitionModelHandle {
 public:
  struct Impl;  // holds the LibTorch module (src/models)

  TransitionModelHandle() = default;
  explicit TransitionModelHandle(std::shared_ptr<Impl> impl);

  // A freshly initialised model after torch::manual_seed(seed), in eval mode.
  static TransitionModelHandle create(const TransitionModelConfig& config, std::uint64_t seed);
  // Throws std::runtime_error naming the path when it is not a pickahead transition model.
  static TransitionModelHandle load(const std::string& path);
  // As load, and also refuses a model of another architecture, naming both.
  static TransitionModelHandle load(const std::string& path, TransitionArchitecture expected);
  void save(const std::string& path, TransitionMetadata metadata) const;

  bool empty() const { return impl_ == nullptr; }
  const TransitionModelConfig& config() const;
  const TransitionMetadata& metadata() const;

  // G in eval mode (no autograd) on the batch: [count, 64, 64] values in [-1, 1]. Throws
  // std::invalid_argument when the sizes do not agree with count and the config.
  std::vector<float> generate(const TransitionBatch& batch) const;

  const std::shared_ptr<Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<Impl> impl_;
};

// Reads only the metadata of a transition model file. Throws like TransitionModelHandle::load.
TransitionMetadata read_transition_metadata(const std::string& path);

}  // namespace pickahead
