#pragma once
// M as it travels through the dataset between machines: a trainer publishes each checkpoint into the
// dataset's models table (Dataset::publish_model), collectors on other machines pick the newest one up
// between actions. The bytes are exactly the checkpoint file that ManipulationModelHandle::save writes.

#include <cstdint>
#include <string>

#include "pickahead/data/dataset.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

// The name M is published under.
inline constexpr const char* published_manipulation_model_name = "manipulation";

// Publishes `model` (saved with `metadata`) as trained on `trained_on_actions` actions; returns its id.
std::int64_t publish_manipulation_model(Dataset& dataset, const ManipulationModelHandle& model,
                                        const ModelMetadata& metadata, std::int64_t trained_on_actions);

// Loads a published M, in eval mode. Throws std::runtime_error naming the model id when it does not load.
ManipulationModelHandle load_published_manipulation_model(const Dataset& dataset, const PublishedModel& published);

}  // namespace pickahead
