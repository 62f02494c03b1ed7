#pragma once
// The transition model T as LibTorch modules (conventions and configuration in transition_config.hpp).
// Including this header pulls in LibTorch: only src/models, src/learning and the agent's LibTorch code
// should; everything else uses the LibTorch-free TransitionModelHandle.

#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "pickahead/models/transition_config.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead {

// up(x) for a ConvTranspose2d with a 4 x 4 kernel, stride 2 and padding 1, computed as one 3 x 3
// convolution (padding 1) to the four output phases and pixel_shuffle: the same sums, but in LibTorch
// 1.13's oneDNN convolution instead of its transposed path (im2col + col2im), which is 2-4x slower for
// the generator's levels. phase_kernel is differentiable in up's parameters, so training and model files
// stay those of the ConvTranspose2d.
struct PhaseKernel {
  torch::Tensor weight;  // [4 out, in, 3, 3], output channel 4 o + 2 ry + rx: phase (ry, rx) of channel o
  torch::Tensor bias;    // [4 out]
};
PhaseKernel phase_kernel(const torch::nn::ConvTranspose2dImpl& up);
torch::Tensor upsample_by_phases(const PhaseKernel& phases, const torch::Tensor& x);

// U-Net generator (pix2pix's, with BicycleGAN's condition injection). Level i (0-based) is a 4 x 4
// stride-2 convolution to width * min(2^i, 8) channels; the decoder mirrors it with transposed
// convolutions and skip connections. LeakyReLU 0.2 down, ReLU up, instance normalisation everywhere but
// the outermost layers and the innermost one (1 x 1 at 6 levels), tanh output in [-1, 1].
struct UNetGeneratorImpl : torch::nn::Module {
  explicit UNetGeneratorImpl(const TransitionModelConfig& config);
  // before: [N, 1, 64, 64]; condition: [N, generator_condition_size()] (primitive one-hot, reward, z),
  // broadcast over the image and concatenated to the input (and to every encoder level when
  // condition_every_level). Dropout runs in training mode, and in eval mode when keep_dropout (pix2pix
  // samples). Returns [N, 1, 64, 64].
  torch::Tensor forward(const torch::Tensor& before, const torch::Tensor& condition, bool keep_dropout = false);

 private:
  TransitionModelConfig config_;
  std::vector<torch::nn::Conv2d> down_;
  std::vector<torch::nn::ConvTranspose2d> up_;

  // Without grad mode the phase kernels are reused until the weights change.
  struct InferenceKernel {
    PhaseKernel phases;
    int64_t weight_version = 0;
    int64_t bias_version = 0;
    const void* weight_data = nullptr;
  };
  const PhaseKernel& inference_kernel(std::size_t level);
  std::vector<InferenceKernel> inference_kernels_;
};
TORCH_MODULE(UNetGenerator);

// E: after window -> (mu, logvar) of q(z | after), each [N, latent_size]. Four 4 x 4 stride-2
// convolutions (64 -> 4 px), mean pooling, two linear heads.
struct LatentEncoderImpl : torch::nn::Module {
  explicit LatentEncoderImpl(const TransitionModelConfig& config);
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& after);

 private:
  std::vector<torch::nn::Conv2d> convs_;
  torch::nn::Linear mu_{nullptr};
  torch::nn::Linear logvar_{nullptr};
};
TORCH_MODULE(LatentEncoder);

// Conditional PatchGAN: scores (after or generated window, before window, primitive one-hot, reward) on
// 14 x 14 overlapping patches of a 64 x 64 window. Raw scores for the LSGAN loss.
struct PatchDiscriminatorImpl : torch::nn::Module {
  explicit PatchDiscriminatorImpl(const TransitionModelConfig& config);
  // window, before: [N, 1, 64, 64]; condition: [N, transition_condition_size]. Returns [N, 1, 14, 14].
  torch::Tensor forward(const torch::Tensor& window, const torch::Tensor& before, const torch::Tensor& condition);

 private:
  std::vector<torch::nn::Conv2d> convs_;
};
TORCH_MODULE(PatchDiscriminator);

// All networks of one architecture: G always; E for bicycle and vae; D for bicycle and pix2pix; D2 (the
// cLR-GAN branch's own discriminator, as the reference BicycleGAN) for bicycle.
struct TransitionModelImpl : torch::nn::Module {
  explicit TransitionModelImpl(const TransitionModelConfig& config);

  // G's output for a batch; z: [N, latent_size] for bicycle and vae, undefined for pix2pix.
  torch::Tensor generate(const torch::Tensor& before, const torch::Tensor& condition, const torch::Tensor& z,
                         bool keep_dropout = false);

  const TransitionModelConfig& config() const { return config_; }

  UNetGenerator generator{nullptr};
  LatentEncoder encoder{nullptr};
  PatchDiscriminator discriminator{nullptr};
  PatchDiscriminator discriminator_random{nullptr};

 private:
  TransitionModelConfig config_;
};
TORCH_MODULE(TransitionModel);

// [N, 7]: the primitive one-hot (index_of order) and the reward. primitive: [N] int64; reward: [N] float.
torch::Tensor transition_condition(const torch::Tensor& primitive, const torch::Tensor& reward);

// n windows of 64 x 64 values (row-major, concatenated) -> [n, 1, 64, 64] (a copy). Throws
// std::invalid_argument when the size is not a multiple of 64 * 64.
torch::Tensor transition_windows_to_tensor(const std::vector<float>& windows);

// File: the modules' parameters and the metadata (format "pickahead.transition_model v1").
// metadata.config must equal model->config(); created_at is filled in when empty.
void save_transition_model(const TransitionModel& model, TransitionMetadata metadata, const std::string& path);
// Builds the model from the file's own config, in eval mode. Throws std::runtime_error naming the path
// when the file is not a pickahead transition model (e.g. a manipulation model) or is damaged.
TransitionModel load_transition_model(const std::string& path, TransitionMetadata* metadata = nullptr);
// Loads into an existing model; throws std::runtime_error naming the path and the differing fields
// (e.g. "architecture: expected bicycle, found pix2pix") when the file's config is not model->config().
void load_transition_model_into(TransitionModel& model, const std::string& path, TransitionMetadata* metadata = nullptr);

TransitionModel& torch_module(const TransitionModelHandle& handle);
TransitionModelHandle make_handle(TransitionModel model, TransitionMetadata metadata);

}  // namespace pickahead
