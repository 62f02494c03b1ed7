#include "pickahead/models/transition_model.hpp"

#include <torch/torch.h>

#include <stdexcept>

#include "model_archive.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {

namespace {

constexpr model_archive::Format file_format{"pickahead.transition_model v1", "transition model"};
constexpr double leaky_slope = 0.2;  // pix2pix / BicycleGAN
constexpr int kernel = 4;            // 4 x 4 convolutions with stride 2 and padding 1 halve the size

torch::nn::Conv2dOptions halving(int in, int out) { return torch::nn::Conv2dOptions(in, out, kernel).stride(2).padding(1); }

torch::Tensor instance_norm(const torch::Tensor& x) {
  return torch::nn::functional::instance_norm(x, torch::nn::functional::InstanceNormFuncOptions());
}

torch::Tensor leaky(const torch::Tensor& x) { return torch::leaky_relu(x, leaky_slope); }

// [N, C] -> [N, C, H, W] (each value constant over the image), concatenated after x's channels.
torch::Tensor with_condition(const torch::Tensor& x, const torch::Tensor& condition) {
  const auto map = condition.view({condition.size(0), condition.size(1), 1, 1}).expand({-1, -1, x.size(2), x.size(3)});
  return torch::cat({x, map}, 1);
}

// Output pixel (2i + ry, 2j + rx) of a 4 x 4 stride-2 transposed convolution with padding 1 sums input
// (i + dy - 1, j + dx - 1) times tap (ry + 3 - 2 dy, rx + 3 - 2 dx) for the taps inside the kernel: each
// output phase is a 3 x 3 kernel with one zero row and column.
torch::Tensor phase_tap_index() {
  // Entry ry * 3 + dy: the kernel row of phase ry at 3 x 3 offset dy, or 4 (a zero row) when none.
  // A normal tensor even when first built in InferenceMode: training saves it for backward.
  const c10::InferenceMode normal_tensors(false);
  std::vector<int64_t> index;
  for (int phase = 0; phase < 2; ++phase) {
    for (int offset = 0; offset < 3; ++offset) {
      const int tap = phase + 3 - 2 * offset;
      index.push_back(tap >= 0 && tap < kernel ? tap : kernel);
    }
  }
  return torch::tensor(index, torch::kLong);
}

}  // namespace

PhaseKernel phase_kernel(const torch::nn::ConvTranspose2dImpl& up) {
  const auto& o = up.options;
  const auto square = [](const auto& a, int64_t v) { return a->at(0) == v && a->at(1) == v; };
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&o.padding());
  TORCH_CHECK(square(o.kernel_size(), kernel) && square(o.stride(), 2) && padding != nullptr && square(*padding, 1) &&
                  square(o.output_padding(), 0) && square(o.dilation(), 1) && o.groups() == 1 && up.bias.defined(),
              "phase_kernel: expected a 4 x 4 transposed convolution with stride 2, padding 1 and a bias");
  static const torch::Tensor taps = phase_tap_index();
  const torch::Tensor& w = up.weight;  // [in, out, 4, 4]
  const int64_t in = w.size(0);
  const int64_t out = w.size(1);
  const torch::Tensor padded = torch::constant_pad_nd(w, {0, 1, 0, 1});  // [in, out, 5, 5], row/col 4 zero
  PhaseKernel phases;
  phases.weight = padded.index_select(2, taps).index_select(3, taps)  // [in, out, 2*3, 2*3]
                      .view({in, out, 2, 3, 2, 3})
                      .permute({1, 2, 4, 0, 3, 5})  // [out, ry, rx, in, dy, dx]
                      .reshape({out * 4, in, 3, 3});
  phases.bias = up.bias.repeat_interleave(4);
  return phases;
}

torch::Tensor upsample_by_phases(const PhaseKernel& phases, const torch::Tensor& x) {
  return torch::pixel_shuffle(torch::conv2d(x, phases.weight, phases.bias, 1, 1), 2);
}

const PhaseKernel& UNetGeneratorImpl::inference_kernel(std::size_t level) {
  const torch::Tensor& weight = up_[level]->weight;
  InferenceKernel& cached = inference_kernels_[level];
  // The version counter moves with every in-place update (optimizer steps, load).
  if (!cached.phases.weight.defined() || cached.weight_version != weight._version() ||
      cached.bias_version != up_[level]->bias._version() || cached.weight_data != weight.data_ptr()) {
    cached.phases = phase_kernel(*up_[level]);
    cached.weight_version = weight._version();
    cached.bias_version = up_[level]->bias._version();
    cached.weight_data = weight.data_ptr();
  }
  return cached.phases;
}

namespace {

int level_width(const TransitionModelConfig& config, int level) {
  return config.generator_width * std::min(1 << level, 8);
}

}  // namespace

UNetGeneratorImpl::UNetGeneratorImpl(const TransitionModelConfig& config) : config_(config) {
  config_.validate();
  ensure_torch_runtime();
  const int levels = config_.generator_levels;
  const int condition = config_.generator_condition_size();
  for (int i = 0; i < levels; ++i) {
    const int in = (i == 0 ? 1 : level_width(config_, i - 1)) + (i == 0 || config_.condition_every_level ? condition : 0);
    down_.push_back(register_module("down" + std::to_string(i), torch::nn::Conv2d(halving(in, level_width(config_, i)))));
  }
  for (int i = 0; i < levels; ++i) {
    const int in = i == levels - 1 ? level_width(config_, i) : 2 * level_width(config_, i);
    const int out = i == 0 ? 1 : level_width(config_, i - 1);
    up_.push_back(register_module(
        "up" + std::to_string(i),
        torch::nn::ConvTranspose2d(torch::nn::ConvTranspose2dOptions(in, out, kernel).stride(2).padding(1))));
  }
  inference_kernels_.resize(static_cast<std::size_t>(levels));
}

torch::Tensor UNetGeneratorImpl::forward(const torch::Tensor& before, const torch::Tensor& condition, bool keep_dropout) {
  const int levels = config_.generator_levels;
  std::vector<torch::Tensor> skips;
  torch::Tensor x = before;
  for (int i = 0; i < levels; ++i) {
    torch::Tensor input = i == 0 ? x : leaky(x);
    if (i == 0 || config_.condition_every_level) input = with_condition(input, condition);
    x = down_[static_cast<std::size_t>(i)]->forward(input);
    if (i != 0 && i != levels - 1) x = instance_norm(x);
    skips.push_back(x);
  }
  const bool dropout_on = config_.dropout > 0.0 && (is_training() || keep_dropout);
  torch::Tensor y = skips.back();
  for (int i = levels - 1; i >= 0; --i) {
    const torch::Tensor input = i == levels - 1 ? y : torch::cat({y, skips[static_cast<std::size_t>(i)]}, 1);
    const auto level = static_cast<std::size_t>(i);
    y = torch::GradMode::is_enabled() ? upsample_by_phases(phase_kernel(*up_[level]), torch::relu(input))
                                      : upsample_by_phases(inference_kernel(level), torch::relu(input));
    if (i == 0) return torch::tanh(y);
    y = instance_norm(y);
    if (dropout_on) y = torch::dropout(y, config_.dropout, /*train=*/true);
  }
  return y;  // unreachable: the loop returns at i == 0
}

LatentEncoderImpl::LatentEncoderImpl(const TransitionModelConfig& config) {
  const int w = config.encoder_width;
  const int widths[] = {w, 2 * w, 4 * w, 4 * w};
  int in = 1;
  for (int i = 0; i < 4; ++i) {
    convs_.push_back(register_module("conv" + std::to_string(i), torch::nn::Conv2d(halving(in, widths[i]))));
    in = widths[i];
  }
  mu_ = register_module("mu", torch::nn::Linear(in, config.latent_size));
  logvar_ = register_module("logvar", torch::nn::Linear(in, config.latent_size));
}

std::pair<torch::Tensor, torch::Tensor> LatentEncoderImpl::forward(const torch::Tensor& after) {
  torch::Tensor x = after;
  for (std::size_t i = 0; i < convs_.size(); ++i) {
    x = convs_[i]->forward(x);
    if (i != 0) x = instance_norm(x);
    x = leaky(x);
  }
  x = x.mean({2, 3});
  return {mu_->forward(x), logvar_->forward(x)};
}

PatchDiscriminatorImpl::PatchDiscriminatorImpl(const TransitionModelConfig& config) {
  const int w = config.discriminator_width;
  const int in = 2 + transition_condition_size;
  convs_.push_back(register_module("conv0", torch::nn::Conv2d(halving(in, w))));
  convs_.push_back(register_module("conv1", torch::nn::Conv2d(halving(w, 2 * w))));
  convs_.push_back(register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(2 * w, 4 * w, kernel).padding(1))));
  convs_.push_back(register_module("conv3", torch::nn::Conv2d(torch::nn::Conv2dOptions(4 * w, 1, kernel).padding(1))));
}

torch::Tensor PatchDiscriminatorImpl::forward(const torch::Tensor& window, const torch::Tensor& before,
                                              const torch::Tensor& condition) {
  torch::Tensor x = with_condition(torch::cat({window, before}, 1), condition);
  for (std::size_t i = 0; i < convs_.size(); ++i) {
    x = convs_[i]->forward(x);
    if (i + 1 == convs_.size()) break;
    if (i != 0) x = instance_norm(x);
    x = leaky(x);
  }
  return x;
}

TransitionModelImpl::TransitionModelImpl(const TransitionModelConfig& config) : config_(config) {
  config_.validate();
  generator = register_module("generator", UNetGenerator(config_));
  if (config_.uses_latent()) encoder = register_module("encoder", LatentEncoder(config_));
  if (config_.uses_discriminator()) discriminator = register_module("discriminator", PatchDiscriminator(config_));
  if (config_.architecture == TransitionArchitecture::bicycle) {
    discriminator_random = register_module("discriminator_random", PatchDiscriminator(config_));
  }
}

torch::Tensor TransitionModelImpl::generate(const torch::Tensor& before, const torch::Tensor& condition,
                                            const torch::Tensor& z, bool keep_dropout) {
  if (config_.uses_latent() != z.defined()) {
    throw std::invalid_argument("TransitionModel::generate: architecture " + to_string(config_.architecture) +
                                (config_.uses_latent() ? " needs a latent z" : " takes no latent z"));
  }
  const torch::Tensor full_condition = z.defined() ? torch::cat({condition, z}, 1) : condition;
  return generator->forward(before, full_condition, keep_dropout);
}

torch::Tensor transition_condition(const torch::Tensor& primitive, const torch::Tensor& reward) {
  const auto one_hot = torch::one_hot(primitive.to(torch::kInt64), primitive_count).to(torch::kFloat32);
  return torch::cat({one_hot, reward.to(torch::kFloat32).view({-1, 1})}, 1);
}

torch::Tensor transition_windows_to_tensor(const std::vector<float>& windows) {
  constexpr std::size_t window_values = transition_window_px * transition_window_px;
  if (windows.size() % window_values != 0) {
    throw std::invalid_argument("transition_windows_to_tensor: " + std::to_string(windows.size()) +
                                " values are not a whole number of 64 x 64 windows");
  }
  const auto n = static_cast<int64_t>(windows.size() / window_values);
  return torch::from_blob(const_cast<float*>(windows.data()), {n, 1, transition_window_px, transition_window_px},
                          torch::kFloat32)
      .clone();
}

void save_transition_model(const TransitionModel& model, TransitionMetadata metadata, const std::string& path) {
  model_archive::save_model(model, std::move(metadata), path, file_format);
}

TransitionModel load_transition_model(const std::string& path, TransitionMetadata* metadata) {
  return model_archive::load_model<TransitionModel>(path, file_format, metadata);
}

void load_transition_model_into(TransitionModel& model, const std::string& path, TransitionMetadata* metadata) {
  model_archive::load_model_into(model, path, file_format, metadata);
}

TransitionMetadata read_transition_metadata(const std::string& path) {
  return model_archive::read_metadata<TransitionMetadata>(path, file_format);
}

}  // namespace pickahead
