#include "pickahead/models/transition_model_handle.hpp"

#include <torch/torch.h>

#include <stdexcept>

#include "model_handle_state.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {

struct TransitionModelHandle::Impl : model_handles::State<TransitionModel, TransitionMetadata> {
  static constexpr const char* handle_name = "TransitionModelHandle";
};

TransitionModelHandle::TransitionModelHandle(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

TransitionModelHandle TransitionModelHandle::create(const TransitionModelConfig& config, std::uint64_t seed) {
  return model_handles::create<TransitionModelHandle>(config, seed);
}

TransitionModelHandle TransitionModelHandle::load(const std::string& path) {
  TransitionMetadata metadata;
  TransitionModel model = load_transition_model(path, &metadata);
  return make_handle(std::move(model), std::move(metadata));
}

TransitionModelHandle TransitionModelHandle::load(const std::string& path, TransitionArchitecture expected) {
  TransitionModelHandle handle = load(path);
  if (handle.config().architecture != expected) {
    throw std::runtime_error(path + ": a " + to_string(handle.config().architecture) + " transition model, expected " +
                             to_string(expected));
  }
  return handle;
}

void TransitionModelHandle::save(const std::string& path, TransitionMetadata metadata) const {
  const auto& impl = model_handles::checked(impl_, "save");
  metadata.config = impl.model->config();
  save_transition_model(impl.model, std::move(metadata), path);
}

const TransitionModelConfig& TransitionModelHandle::config() const {
  return model_handles::checked(impl_, "config").model->config();
}

const TransitionMetadata& TransitionModelHandle::metadata() const {
  return model_handles::checked(impl_, "metadata").metadata;
}

std::vector<float> TransitionModelHandle::generate(const TransitionBatch& batch) const {
  TransitionModel& model = model_handles::checked(impl_, "generate").model;
  const TransitionModelConfig& c = model->config();
  const auto n = static_cast<std::size_t>(batch.count());
  const std::size_t window_values = transition_window_px * transition_window_px;
  const std::size_t z_values = c.uses_latent() ? n * static_cast<std::size_t>(c.latent_size) : 0;
  if (batch.before.size() != n * window_values || batch.primitive.size() != n || batch.z.size() != z_values) {
    throw std::invalid_argument("TransitionModelHandle::generate: " + std::to_string(n) + " rewards, " +
                                std::to_string(batch.primitive.size()) + " primitives, " +
                                std::to_string(batch.before.size()) + " window values (expected " +
                                std::to_string(n * window_values) + "), " + std::to_string(batch.z.size()) +
                                " latent values (expected " + std::to_string(z_values) + ")");
  }
  c10::InferenceMode inference;  // no autograd bookkeeping at all (measured: as fast as NoGradGuard here)
  const bool was_training = model->is_training();
  model->eval();
  const auto before = transition_windows_to_tensor(batch.before);
  const auto primitive = torch::tensor(batch.primitive, torch::kInt64);
  const auto reward = torch::tensor(batch.reward, torch::kFloat32);
  torch::Tensor z;
  if (c.uses_latent()) {
    z = torch::from_blob(const_cast<float*>(batch.z.data()), {static_cast<int64_t>(n), c.latent_size}, torch::kFloat32);
  }
  const torch::Tensor out =
      model->generate(before, transition_condition(primitive, reward), z, batch.keep_dropout).contiguous();
  if (was_training) model->train();
  return {out.data_ptr<float>(), out.data_ptr<float>() + out.numel()};
}

TransitionModel& torch_module(const TransitionModelHandle& handle) {
  return model_handles::checked(handle.impl(), "torch_module").model;
}

TransitionModelHandle make_handle(TransitionModel model, TransitionMetadata metadata) {
  return model_handles::make<TransitionModelHandle>(std::move(model), std::move(metadata));
}

}  // namespace pickahead
