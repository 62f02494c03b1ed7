#pragma once
// The manipulation model M as a LibTorch module (architecture and conventions in
// manipulation_config.hpp). Including this header pulls in LibTorch (about 20 s of compile time per
// translation unit): only training code, src/models and the agent's reward maps should; everything else
// uses the LibTorch-free ManipulationModelHandle.

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

struct ManipulationOutput {
  torch::Tensor reward_logits;  // [N, 6, H', W'], one channel per primitive (index_of(Primitive))
  torch::Tensor type_logits;    // [N, 3, H', W'], GraspType order

  torch::Tensor rewards() const;             // sigmoid of reward_logits, in (0, 1)
  torch::Tensor type_probabilities() const;  // softmax over the type channels
};

struct ManipulationModelImpl : torch::nn::Module {
  explicit ManipulationModelImpl(const ManipulationModelConfig& config = {});

  // x: [N, 1, H, W] normalised depth (normalize_depths), H, W >= 32. A 32 x 32 window gives 1 x 1
  // outputs; larger inputs give maps with stride 2 (see manipulation_config.hpp).
  // Training mode: batch statistics and dropout; eval mode: running statistics, no dropout.
  ManipulationOutput forward(const torch::Tensor& x);

  // Inference with eval-mode semantics whatever is_training() says: each BatchNorm is folded into the
  // following (valid, hence exactly foldable) convolution, the activations run in place and channels-last,
  // without autograd. Equals forward() in eval mode up to float rounding; faster on large maps.
  ManipulationOutput infer(const torch::Tensor& x);

  // Exact Jacobian-vector products of the reward logits for every output at once. M is piecewise linear
  // up to the heads (valid convolutions, LeakyReLU, eval BatchNorm = affine, no dropout), so J v is the
  // network linearised at x applied to v: each LeakyReLU keeps the slope x gave it (1 or the negative
  // slope), biases and BatchNorm shifts drop out. x: [N, 1, H, W]; directions: [N, S, H, W], S directions
  // per input. Returns [N, S, 6, H', W'] (J v of the reward logits); `reward_logits`, when given, receives
  // the logits at x, [N, 6, H', W'] (those of infer). Eval-mode semantics, no autograd; one batched pass
  // costing 1 + S forwards.
  torch::Tensor reward_logit_jvp(const torch::Tensor& x, const torch::Tensor& directions,
                                 torch::Tensor* reward_logits = nullptr);

  const ManipulationModelConfig& config() const { return config_; }

  // Grows whenever a parameter or buffer is written (an optimizer step, copy_weights_from, a training
  // pass over the BatchNorm statistics): the sum of their version counters. Equal values, equal weights.
  std::int64_t weights_version() const;

 private:
  // infer()'s convolutions with every BatchNorm folded in (the last one: both heads), made again when
  // weights_version() moved on (folding costs ~100 small tensor operations per call otherwise).
  struct FoldedWeights {
    std::int64_t version = -1;
    std::vector<torch::Tensor> weights;  // channels-last
    std::vector<torch::Tensor> biases;
    std::vector<int64_t> strides;
  };
  const FoldedWeights& folded_weights();

  ManipulationModelConfig config_;
  FoldedWeights folded_;
  std::mutex folded_mutex_;
  torch::nn::ModuleList convs_;  // the ten valid convolutions, then the optional 1x1 hidden block
  torch::nn::ModuleList norms_;
  torch::nn::Conv2d reward_head_{nullptr};
  torch::nn::Conv2d type_head_{nullptr};
};
TORCH_MODULE(ManipulationModel);

// Loss of a batch of windows (outputs [N, C, 1, 1]): binary cross-entropy on the executed primitive's
// reward channel only, plus type_weight times the cross-entropy of the type head over the samples whose
// type label is not -1 (grasp_type_label gives -1 for shifts).
struct ManipulationLossConfig {
  double type_weight = 0.5;  // the original's loss weights: 1.0 reward, 0.5 type
};
struct ManipulationLoss {
  torch::Tensor total;   // scalar, what to backpropagate
  torch::Tensor reward;  // mean BCE over the batch
  torch::Tensor type;    // mean cross-entropy over the labelled samples (0 when none is labelled)
};
// primitive: [N] int64 (0..5); reward: [N] float in [0, 1]; type_label: [N] int64 in {-1, 0, 1, 2}.
ManipulationLoss manipulation_loss(const ManipulationOutput& output, const torch::Tensor& primitive,
                                   const torch::Tensor& reward, const torch::Tensor& type_label,
                                   const ManipulationLossConfig& config = {});

// n normalised 32 x 32 windows (row-major, concatenated) -> [n, 1, 32, 32] (a copy).
torch::Tensor windows_to_tensor(const std::vector<float>& windows);

// One file holds the module's parameters and buffers and the metadata JSON (a torch::serialize archive
// with the string entries "pickahead_format" and "pickahead_metadata"). metadata.config must equal
// model->config(); created_at is filled in when empty. Throws std::runtime_error naming the path.
void save_manipulation_model(ManipulationModel& model, ModelMetadata metadata, const std::string& path);
// Builds a model from the file's own config (eval mode). Throws std::runtime_error naming the path when
// the file is not a pickahead manipulation model or is damaged.
ManipulationModel load_manipulation_model(const std::string& path, ModelMetadata* metadata = nullptr);
// Loads into an existing model; throws std::runtime_error naming the path and every differing field
// when the file's config is not model->config().
void load_manipulation_model_into(ManipulationModel& model, const std::string& path,
                                  ModelMetadata* metadata = nullptr);

// The LibTorch side of a handle (the same module, shared), and a handle around a module.
ManipulationModel& torch_module(const ManipulationModelHandle& handle);
ManipulationModelHandle make_handle(ManipulationModel model, ModelMetadata metadata);

}  // namespace pickahead
