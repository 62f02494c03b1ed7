#include "pickahead/models/manipulation_model.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <stdexcept>

#include "model_archive.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {

namespace {

constexpr model_archive::Format file_format{"pickahead.manipulation_model v1", "manipulation model"};

torch::nn::Conv2dImpl& conv_at(torch::nn::ModuleList& list, std::size_t i) {
  return *list[i]->as<torch::nn::Conv2dImpl>();
}
torch::nn::BatchNorm2dImpl& norm_at(torch::nn::ModuleList& list, std::size_t i) {
  return *list[i]->as<torch::nn::BatchNorm2dImpl>();
}

// Eval-mode BatchNorm as y = scale * x + shift per channel.
void batch_norm_affine(const torch::nn::BatchNorm2dImpl& bn, torch::Tensor& scale, torch::Tensor& shift) {
  scale = bn.weight / torch::sqrt(bn.running_var + bn.options.eps());
  shift = bn.bias - bn.running_mean * scale;
}

// Weights of conv(scale * x + shift) as a plain convolution of x. Exact because the convolutions are
// valid (no padding): every tap sees a shifted input value.
void fold_input_affine(const torch::Tensor& weight, const torch::Tensor& bias, const torch::Tensor& scale,
                       const torch::Tensor& shift, torch::Tensor& folded_weight, torch::Tensor& folded_bias) {
  if (!scale.defined()) {
    folded_weight = weight;
    folded_bias = bias;
    return;
  }
  folded_weight = weight * scale.view({1, -1, 1, 1});
  folded_bias = bias + (weight * shift.view({1, -1, 1, 1})).sum({1, 2, 3});
}

// Inverted dropout with a mask from uniform_ (torch::dropout draws with bernoulli_, which costs ~24 ns
// per element on this CPU, 9x uniform_: it was the largest part of a training step).
torch::Tensor dropout(const torch::Tensor& x, double rate) {
  if (rate <= 0.0) return x;
  const torch::Tensor mask = torch::rand_like(x).ge_(rate).mul_(1.0 / (1.0 - rate));
  return x * mask;
}

}  // namespace

torch::Tensor ManipulationOutput::rewards() const { return torch::sigmoid(reward_logits); }

torch::Tensor ManipulationOutput::type_probabilities() const { return torch::softmax(type_logits, 1); }

ManipulationModelImpl::ManipulationModelImpl(const ManipulationModelConfig& config) : config_(config) {
  config_.validate();
  ensure_torch_runtime();
  int in_channels = 1;
  const auto add_block = [&](int out_channels, int kernel, int stride) {
    convs_->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, out_channels, kernel).stride(stride)));
    norms_->push_back(torch::nn::BatchNorm2d(torch::nn::BatchNorm2dOptions(out_channels)
                                                 .momentum(config_.batch_norm_momentum)
                                                 .eps(config_.batch_norm_eps)));
    in_channels = out_channels;
  };
  for (int layer = 0; layer < manipulation_conv_layers; ++layer) {
    add_block(config_.conv_channels[static_cast<std::size_t>(layer)],
              manipulation_kernel_sizes[static_cast<std::size_t>(layer)],
              layer == manipulation_strided_layer ? manipulation_map_stride_px : 1);
  }
  if (config_.hidden_channels > 0) add_block(config_.hidden_channels, 1, 1);
  reward_head_ = torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, primitive_count, 1));
  type_head_ = torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, manipulation_type_count, 1));
  register_module("convs", convs_);
  register_module("norms", norms_);
  register_module("reward_head", reward_head_);
  register_module("type_head", type_head_);
}

ManipulationOutput ManipulationModelImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == 1, "ManipulationModel: expected input [N, 1, H, W], got ", x.sizes());
  TORCH_CHECK(x.size(2) >= manipulation_receptive_field_px && x.size(3) >= manipulation_receptive_field_px,
              "ManipulationModel: input must be at least ", manipulation_receptive_field_px, " px, got ", x.sizes());
  torch::Tensor h = x;
  for (std::size_t i = 0; i < convs_->size(); ++i) {
    h = conv_at(convs_, i).forward(h);
    h = torch::leaky_relu(h, config_.leaky_relu_slope);
    h = norm_at(norms_, i).forward(h);
    if (is_training()) h = dropout(h, config_.dropout);
  }
  return {reward_head_->forward(h), type_head_->forward(h)};
}

std::int64_t ManipulationModelImpl::weights_version() const {
  std::int64_t version = 0;
  for (const auto& p : parameters()) version += static_cast<std::int64_t>(p._version());
  for (const auto& b : buffers()) version += static_cast<std::int64_t>(b._version());
  return version;
}

const ManipulationModelImpl::FoldedWeights& ManipulationModelImpl::folded_weights() {
  const std::int64_t version = weights_version();
  if (folded_.version == version) return folded_;
  torch::NoGradGuard no_grad;
  // Channels-last weights match the activations' layout (oneDNN's native one).
  constexpr auto layout = torch::MemoryFormat::ChannelsLast;
  FoldedWeights folded;
  folded.version = version;
  torch::Tensor scale;  // affine of the previous block's BatchNorm, folded into the next convolution
  torch::Tensor shift;
  torch::Tensor weight;
  torch::Tensor bias;
  for (std::size_t i = 0; i < convs_->size(); ++i) {
    const auto& conv = conv_at(convs_, i);
    fold_input_affine(conv.weight, conv.bias, scale, shift, weight, bias);
    folded.weights.push_back(weight.contiguous(layout));
    folded.biases.push_back(bias.clone());
    folded.strides.push_back(conv.options.stride()->at(0));
    batch_norm_affine(norm_at(norms_, i), scale, shift);
  }
  // Both heads as one 1x1 convolution.
  fold_input_affine(torch::cat({reward_head_->weight, type_head_->weight}, 0),
                    torch::cat({reward_head_->bias, type_head_->bias}, 0), scale, shift, weight, bias);
  folded.weights.push_back(weight.contiguous(layout));
  folded.biases.push_back(bias.clone());
  folded.strides.push_back(1);
  folded_ = std::move(folded);
  return folded_;
}

ManipulationOutput ManipulationModelImpl::infer(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == 1, "ManipulationModel: expected input [N, 1, H, W], got ", x.sizes());
  TORCH_CHECK(x.size(2) >= manipulation_receptive_field_px && x.size(3) >= manipulation_receptive_field_px,
              "ManipulationModel: input must be at least ", manipulation_receptive_field_px, " px, got ", x.sizes());
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> weights;
  std::vector<torch::Tensor> biases;
  std::vector<int64_t> strides;
  {
    const std::lock_guard<std::mutex> lock(folded_mutex_);
    const FoldedWeights& folded = folded_weights();
    weights = folded.weights;
    biases = folded.biases;
    strides = folded.strides;
  }
  // Channels-last activations are oneDNN's native layout: no reorders between layers (15-25% faster).
  torch::Tensor h = x.contiguous(torch::MemoryFormat::ChannelsLast);
  const std::size_t layers = weights.size() - 1;
  for (std::size_t i = 0; i < layers; ++i) {
    h = torch::conv2d(h, weights[i], biases[i], {strides[i], strides[i]});
    torch::leaky_relu_(h, config_.leaky_relu_slope);
  }
  const torch::Tensor heads = torch::conv2d(h, weights[layers], biases[layers]).contiguous();
  return {heads.narrow(1, 0, primitive_count).contiguous(),
          heads.narrow(1, primitive_count, manipulation_type_count).contiguous()};
}

torch::Tensor ManipulationModelImpl::reward_logit_jvp(const torch::Tensor& x, const torch::Tensor& directions,
                                                     torch::Tensor* reward_logits) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == 1, "reward_logit_jvp: expected x [N, 1, H, W], got ", x.sizes());
  TORCH_CHECK(x.size(2) >= manipulation_receptive_field_px && x.size(3) >= manipulation_receptive_field_px,
              "reward_logit_jvp: x must be at least ", manipulation_receptive_field_px, " px, got ", x.sizes());
  TORCH_CHECK(directions.dim() == 4 && directions.size(0) == x.size(0) && directions.size(1) >= 1 &&
                  directions.size(2) == x.size(2) && directions.size(3) == x.size(3),
              "reward_logit_jvp: expected directions [", x.size(0), ", S, ", x.size(2), ", ", x.size(3), "], got ",
              directions.sizes());
  torch::NoGradGuard no_grad;
  const int64_t n = x.size(0);
  const int64_t s = directions.size(1);
  // One batch of n groups [x, v_1 .. v_S]: every layer is one convolution over all of them; the x part
  // alone gets the bias and decides the slopes.
  torch::Tensor h = torch::cat({x, directions}, 1).reshape({n * (1 + s), 1, x.size(2), x.size(3)});
  constexpr auto layout = torch::MemoryFormat::ChannelsLast;  // as in infer: oneDNN's native layout
  h = h.contiguous(layout);
  torch::Tensor scale;
  torch::Tensor shift;
  torch::Tensor weight;
  torch::Tensor bias;
  const auto linear_layer = [&](const torch::Tensor& layer_weight, const torch::Tensor& layer_bias, int64_t stride) {
    h = torch::conv2d(h, layer_weight.contiguous(layout), {}, {stride, stride});
    const torch::Tensor groups = h.view({n, 1 + s, h.size(1), h.size(2), h.size(3)});
    groups.select(1, 0).add_(layer_bias.view({1, -1, 1, 1}));
    return groups;
  };
  for (std::size_t i = 0; i < convs_->size(); ++i) {
    const auto& conv = conv_at(convs_, i);
    fold_input_affine(conv.weight, conv.bias, scale, shift, weight, bias);
    const torch::Tensor groups = linear_layer(weight, bias, conv.options.stride()->at(0));
    torch::Tensor at_x = groups.select(1, 0);
    const torch::Tensor slope =
        (at_x > 0).to(at_x.dtype()).mul_(1.0 - config_.leaky_relu_slope).add_(config_.leaky_relu_slope);
    groups.narrow(1, 1, s).mul_(slope.unsqueeze(1));
    torch::leaky_relu_(at_x, config_.leaky_relu_slope);
    batch_norm_affine(norm_at(norms_, i), scale, shift);
  }
  fold_input_affine(reward_head_->weight, reward_head_->bias, scale, shift, weight, bias);
  const torch::Tensor groups = linear_layer(weight, bias, 1);
  if (reward_logits != nullptr) *reward_logits = groups.select(1, 0).contiguous();
  return groups.narrow(1, 1, s).contiguous();
}

ManipulationLoss manipulation_loss(const ManipulationOutput& output, const torch::Tensor& primitive,
                                   const torch::Tensor& reward, const torch::Tensor& type_label,
                                   const ManipulationLossConfig& config) {
  const auto& logits = output.reward_logits;
  TORCH_CHECK(logits.dim() == 4 && logits.size(2) == 1 && logits.size(3) == 1,
              "manipulation_loss: expected window outputs [N, 6, 1, 1], got ", logits.sizes());
  const int64_t n = logits.size(0);
  TORCH_CHECK(primitive.numel() == n && reward.numel() == n && type_label.numel() == n,
              "manipulation_loss: ", n, " outputs but ", primitive.numel(), " primitives, ", reward.numel(),
              " rewards, ", type_label.numel(), " type labels");
  const torch::Tensor chosen = logits.flatten(1).gather(1, primitive.to(torch::kLong).view({-1, 1})).squeeze(1);
  ManipulationLoss loss;
  loss.reward = torch::binary_cross_entropy_with_logits(chosen, reward.to(logits.dtype()).view({-1}));
  const torch::Tensor labels = type_label.to(torch::kLong).view({-1});
  const torch::Tensor labelled = labels >= 0;
  if (labelled.any().item<bool>()) {
    loss.type = torch::cross_entropy_loss(output.type_logits.flatten(1).index({labelled}), labels.index({labelled}));
  } else {
    loss.type = torch::zeros({}, logits.options());
  }
  loss.total = loss.reward + config.type_weight * loss.type;
  return loss;
}

torch::Tensor windows_to_tensor(const std::vector<float>& windows) {
  constexpr auto window_values = static_cast<std::size_t>(manipulation_window_px) * manipulation_window_px;
  if (windows.size() % window_values != 0) {
    throw std::invalid_argument("windows_to_tensor: " + std::to_string(windows.size()) +
                                " values are not a whole number of 32 x 32 windows");
  }
  const auto n = static_cast<int64_t>(windows.size() / window_values);
  return torch::from_blob(const_cast<float*>(windows.data()),
                          {n, 1, manipulation_window_px, manipulation_window_px}, torch::kFloat32)
      .clone();
}

void save_manipulation_model(ManipulationModel& model, ModelMetadata metadata, const std::string& path) {
  model_archive::save_model(model, std::move(metadata), path, file_format);
}

ManipulationModel load_manipulation_model(const std::string& path, ModelMetadata* metadata) {
  return model_archive::load_model<ManipulationModel>(path, file_format, metadata);
}

void load_manipulation_model_into(ManipulationModel& model, const std::string& path, ModelMetadata* metadata) {
  model_archive::load_model_into(model, path, file_format, metadata);
}

ModelMetadata read_model_metadata(const std::string& path) {
  return model_archive::read_metadata<ModelMetadata>(path, file_format);
}

}  // namespace pickahead
