#include "transition_validation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "transition_trainer.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/image/transition_grid.hpp"
#include "pickahead/prediction/transition_predictor.hpp"

namespace pickahead::transition_training {

// The validation metrics of the most probable prediction, in mm.
// Each process evaluates its shards of the validation pairs; the sums are added over the ranks.
void validate(const TransitionModelHandle& handle, const TransitionPairs& validation, const TransitionTrainingConfig& config,
              ProcessGroup& group, TransitionEpochReport& report) {
  const TransitionModelConfig& c = handle.config();
  const double mm_per_value = 0.5 * (c.depth_max_m - c.depth_min_m) * 1000.0;
  const double changed_threshold = config.changed_threshold_m * 1000.0 / mm_per_value;
  const std::size_t n = std::min<std::size_t>(validation.size(), static_cast<std::size_t>(config.validation_pairs));
  double window_sum = 0.0, changed_sum = 0.0, unchanged_sum = 0.0;
  long long window_count = 0, changed_count = 0;
  constexpr std::size_t chunk = 64;
  const ShardAssignment shards = group.shards(config.micro_batches);
  for (int shard = shards.first; shard < shards.first + shards.count; ++shard) {
    const ShardRange range = shard_range(n, shards.shards, shard);
    for (std::size_t begin = range.begin; begin < range.end; begin += chunk) {
      const std::size_t end = std::min(range.end, begin + chunk);
      TransitionBatch batch;
      batch.before.assign(validation.before.begin() + static_cast<std::ptrdiff_t>(begin * window_values),
                          validation.before.begin() + static_cast<std::ptrdiff_t>(end * window_values));
      batch.primitive.assign(validation.primitive.begin() + static_cast<std::ptrdiff_t>(begin),
                             validation.primitive.begin() + static_cast<std::ptrdiff_t>(end));
      batch.reward.assign(validation.reward.begin() + static_cast<std::ptrdiff_t>(begin),
                          validation.reward.begin() + static_cast<std::ptrdiff_t>(end));
      if (c.uses_latent()) batch.z.assign((end - begin) * static_cast<std::size_t>(c.latent_size), 0.0f);
      const std::vector<float> predicted = handle.generate(batch);
      for (std::size_t p = 0; p < predicted.size(); ++p) {
        const float truth = validation.after[begin * window_values + p];
        const float before = validation.before[begin * window_values + p];
        if (truth <= -1.0f || before <= -1.0f) continue;  // no measurement
        const double error = std::abs(predicted[p] - truth);
        window_sum += error;
        ++window_count;
        if (std::abs(truth - before) > changed_threshold) {
          changed_sum += error;
          unchanged_sum += std::abs(truth - before);
          ++changed_count;
        }
      }
    }
  }
  std::vector<double> sums{window_sum, changed_sum, unchanged_sum, static_cast<double>(window_count),
                           static_cast<double>(changed_count)};
  group.allreduce_sum(sums);
  window_sum = sums[0];
  changed_sum = sums[1];
  unchanged_sum = sums[2];
  window_count = static_cast<long long>(sums[3]);
  changed_count = static_cast<long long>(sums[4]);
  report.validation_l1_mm_window = window_count ? window_sum / static_cast<double>(window_count) * mm_per_value : 0.0;
  report.validation_l1_mm_changed = changed_count ? changed_sum / static_cast<double>(changed_count) * mm_per_value : 0.0;
  report.validation_l1_mm_unchanged_baseline =
      changed_count ? unchanged_sum / static_cast<double>(changed_count) * mm_per_value : 0.0;
}

void write_grid(const TransitionModelHandle& handle, const TransitionPairs& validation, const TransitionTrainingConfig& config,
                const std::string& path) {
  const TransitionModelConfig& c = handle.config();
  TransitionPredictor predictor(handle, std::max(2, config.grid_samples), config.seed);
  std::vector<TransitionGridExample> examples;
  for (const std::size_t i : representative_pairs(validation, config.grid_examples)) {
    std::vector<float> before = validation.before_window(i), after = validation.after_window(i);
    to_depths(before, c);
    to_depths(after, c);
    TransitionGridExample example{std::move(before), std::move(after), {}};
    const TransitionPrediction prediction =
        predictor.predict(example.before_m, static_cast<Primitive>(validation.primitive[i]), validation.reward[i]);
    example.outputs.push_back({prediction.most_probable, prediction.variance_m2});
    examples.push_back(std::move(example));
  }
  if (examples.empty()) return;
  write_rgb_png(path, transition_grid(examples, {to_string(c.architecture)}).image);
}

}  // namespace pickahead::transition_training
