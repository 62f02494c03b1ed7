#pragma once
// Internal to src/models: what ManipulationModelHandle and TransitionModelHandle share. A handle holds
// a shared State, the LibTorch module and the metadata it was created or loaded with; copies of a handle
// share one network. Each handle defines its Impl as a State with its name for error messages.

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

namespace pickahead::model_handles {

template <typename ModuleHolder, typename ModelMetadata>
struct State {
  using Module = ModuleHolder;
  using Metadata = ModelMetadata;
  Module model;
  Metadata metadata;
};

// The state behind a handle; std::logic_error naming the handle and the operation when it is empty.
template <typename Impl>
Impl& checked(const std::shared_ptr<Impl>& impl, const char* operation) {
  if (impl == nullptr) throw std::logic_error(std::string(Impl::handle_name) + "::" + operation + " on an empty handle");
  return *impl;
}

// A handle on `model`. The metadata's config is set to the model's, so that the two cannot disagree.
template <typename Handle>
Handle make(typename Handle::Impl::Module model, typename Handle::Impl::Metadata metadata) {
  using Impl = typename Handle::Impl;
  metadata.config = model->config();
  return Handle(std::make_shared<Impl>(Impl{{std::move(model), std::move(metadata)}}));
}

// A freshly initialised network (LibTorch's default initialisation after torch::manual_seed(seed),
// which reseeds LibTorch's global generator), in eval mode.
template <typename Handle, typename Config>
Handle create(const Config& config, std::uint64_t seed) {
  torch::manual_seed(seed);
  typename Handle::Impl::Module model(config);
  model->eval();
  return make<Handle>(std::move(model), {});
}

}  // namespace pickahead::model_handles
