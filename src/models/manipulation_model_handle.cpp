#include "pickahead/models/manipulation_model_handle.hpp"

#include <torch/torch.h>

#include <stdexcept>

#include "model_handle_state.hpp"
#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {

struct ManipulationModelHandle::Impl : model_handles::State<ManipulationModel, ModelMetadata> {
  static constexpr const char* handle_name = "ManipulationModelHandle";
};

using model_handles::checked;

ManipulationModelHandle::ManipulationModelHandle(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

ManipulationModelHandle ManipulationModelHandle::create(const ManipulationModelConfig& config, std::uint64_t seed) {
  return model_handles::create<ManipulationModelHandle>(config, seed);
}

ManipulationModelHandle ManipulationModelHandle::load(const std::string& path) {
  ModelMetadata metadata;
  ManipulationModel model = load_manipulation_model(path, &metadata);
  return make_handle(std::move(model), std::move(metadata));
}

void ManipulationModelHandle::save(const std::string& path, ModelMetadata metadata) const {
  auto& impl = checked(impl_, "save");
  metadata.config = impl.model->config();
  ManipulationModel model = impl.model;
  save_manipulation_model(model, std::move(metadata), path);
}

ManipulationModelHandle ManipulationModelHandle::clone() const {
  const auto& impl = checked(impl_, "clone");
  ManipulationModel copy(impl.model->config());
  ManipulationModelHandle handle = make_handle(copy, impl.metadata);
  handle.copy_weights_from(*this);
  if (impl.model->is_training()) {
    copy->train();
  } else {
    copy->eval();
  }
  return handle;
}

void ManipulationModelHandle::copy_weights_from(const ManipulationModelHandle& source) {
  auto& target = checked(impl_, "copy_weights_from");
  const auto& from = checked(source.impl_, "copy_weights_from");
  const auto differences = config_differences(target.model->config(), from.model->config());
  if (!differences.empty()) {
    throw std::invalid_argument("ManipulationModelHandle::copy_weights_from: the configs differ: " +
                                join_differences(differences));
  }
  torch::NoGradGuard no_grad;
  const auto copy_all = [](const std::vector<torch::Tensor>& to, const std::vector<torch::Tensor>& values) {
    for (std::size_t i = 0; i < to.size(); ++i) to[i].copy_(values[i]);
  };
  copy_all(target.model->parameters(), from.model->parameters());
  copy_all(target.model->buffers(), from.model->buffers());
}

const ManipulationModelConfig& ManipulationModelHandle::config() const { return checked(impl_, "config").model->config(); }

const ModelMetadata& ManipulationModelHandle::metadata() const { return checked(impl_, "metadata").metadata; }

WindowPrediction ManipulationModelHandle::predict_windows(const std::vector<float>& windows) const {
  auto& impl = checked(impl_, "predict_windows");
  const torch::Tensor input = windows_to_tensor(windows);
  WindowPrediction prediction;
  prediction.count = static_cast<int>(input.size(0));
  if (prediction.count == 0) return prediction;
  torch::NoGradGuard no_grad;
  ManipulationModel model = impl.model;
  const bool was_training = model->is_training();
  model->eval();
  const ManipulationOutput output = model->forward(input);
  if (was_training) model->train();
  const torch::Tensor rewards = output.rewards().flatten(1).contiguous();
  const torch::Tensor types = output.type_probabilities().flatten(1).contiguous();
  prediction.rewards.assign(rewards.data_ptr<float>(), rewards.data_ptr<float>() + rewards.numel());
  prediction.types.assign(types.data_ptr<float>(), types.data_ptr<float>() + types.numel());
  return prediction;
}

ManipulationModel& torch_module(const ManipulationModelHandle& handle) {
  return checked(handle.impl(), "torch_module").model;
}

ManipulationModelHandle make_handle(ManipulationModel model, ModelMetadata metadata) {
  return model_handles::make<ManipulationModelHandle>(std::move(model), std::move(metadata));
}

}  // namespace pickahead
