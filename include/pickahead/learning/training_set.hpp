#pragma once
// Training windows of the manipulation model M from the dataset: for every executed action, the 32 x 32
// window of its before image at the action's pose, with the primitive, the reward and the type label.
// LibTorch-free.

#include <cstdint>
#include <string>
#include <vector>

#include "pickahead/data/dataset.hpp"
#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/models/model_input.hpp"

namespace pickahead {

struct TrainingSet {
  std::vector<float> windows;          // [n, 32, 32] normalised (normalize_depths), row-major
  std::vector<std::int64_t> primitive; // [n] index_of(Primitive)
  std::vector<float> reward;           // [n] in [0, 1]
  std::vector<std::int64_t> type;      // [n] grasp_type_label: -1 (shift), 0, 1, 2
  std::vector<std::int64_t> episode;   // [n] episode id (for the validation split)

  std::size_t size() const { return reward.size(); }
  void append(const std::vector<float>& window, Primitive p, double reward_value, int type_label,
              std::int64_t episode_id);
  // Appends every sample of another set, its episode ids renumbered after this set's largest, so that
  // episodes of different datasets never share an id (the validation split keeps whole episodes).
  void append_set(const TrainingSet& other);
};

// Every action of the dataset that was executed (not refused). Decodes each before image once.
TrainingSet training_set_from_dataset(const Dataset& dataset, const ManipulationModelConfig& config,
                                      const TypeLabelRule& rule = {});
// Appends the windows of `actions` (e.g. those recorded since the last call), reading their before images
// from `dataset`; refused actions are skipped.
void append_actions(TrainingSet& set, const Dataset& dataset, const std::vector<ActionRecord>& actions,
                    const ManipulationModelConfig& config, const TypeLabelRule& rule = {});
// The same over several dataset files, in order, their episodes kept apart (append_set), e.g. one M for
// the mixed and the blocks collections.
TrainingSet training_set_from_datasets(const std::vector<std::string>& paths, const ManipulationModelConfig& config,
                                       const TypeLabelRule& rule = {});

// Sample indices of a training / validation split. Whole episodes go to validation, chosen by a seeded
// shuffle (about `fraction` of them, at least one, never all); with one episode only, the last `fraction`
// of its samples (in collection order) are held out instead. fraction <= 0: everything is training.
struct EpisodeSplit {
  std::vector<std::int64_t> train, validation;
};
EpisodeSplit split_by_episode(const std::vector<std::int64_t>& episode_of_sample, double fraction, std::uint64_t seed);

}  // namespace pickahead
