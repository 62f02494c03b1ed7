#pragma once
// What train_transition does after each epoch: the validation metrics of T's most probable prediction
// and the picture grid of representative validation pairs. Internal to src/learning.

#include <string>

#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead::transition_training {

// The validation metrics of the most probable prediction, in mm.
// Each process evaluates its shards of the validation pairs; the sums are added over the ranks.
void validate(const TransitionModelHandle& handle, const TransitionPairs& validation, const TransitionTrainingConfig& config,
              ProcessGroup& group, TransitionEpochReport& report);

// The grid of config.grid_examples representative validation pairs: before, after and T's prediction
// with its uncertainty, as an RGB PNG at `path` (nothing when there are no pairs).
void write_grid(const TransitionModelHandle& handle, const TransitionPairs& validation, const TransitionTrainingConfig& config,
                const std::string& path);

}  // namespace pickahead::transition_training
