#include "retraining.hpp"

#include <exception>
#include <filesystem>
#include <string>
#include <utility>

#include "pickahead/data/dataset.hpp"

namespace pickahead::collection {

namespace {

// The first `count` samples of a training set (the windows of the first `count` actions).
TrainingSet training_prefix(const TrainingSet& all, std::size_t count) {
  constexpr auto window_values = static_cast<std::ptrdiff_t>(manipulation_window_px) * manipulation_window_px;
  const auto n = static_cast<std::ptrdiff_t>(count);
  TrainingSet prefix;
  prefix.windows.assign(all.windows.begin(), all.windows.begin() + n * window_values);
  prefix.primitive.assign(all.primitive.begin(), all.primitive.begin() + n);
  prefix.reward.assign(all.reward.begin(), all.reward.begin() + n);
  prefix.type.assign(all.type.begin(), all.type.begin() + n);
  prefix.episode.assign(all.episode.begin(), all.episode.begin() + n);
  return prefix;
}

}  // namespace

void save_checkpoint(const ManipulationModelHandle& model, const CollectConfig& config, std::int64_t actions,
                     int retrainings, const TrainingReport& report) {
  ModelMetadata metadata;
  metadata.config = model.config();
  metadata.dataset_id = redact_dataset_location(config.db_path);
  metadata.training_command = "pickahead collect (periodic retraining)";
  metadata.extra = {{"actions_at_training", actions}, {"retrainings", retrainings}, {"training", report.to_json()},
                    {"collection", config.to_json()}};
  // Written atomically: a kill during the write leaves the previous checkpoint intact.
  model.save(config.model_path, metadata);
}

Retraining::Retraining(const ManipulationModelHandle& acting, const TrainingSet& extra, const TrainingSet& all,
                       std::int64_t actions, ManipulationTrainingConfig config, bool background) {
  config.seed += static_cast<std::uint64_t>(actions);
  TrainingSet windows = extra;
  windows.append_set(training_prefix(all, static_cast<std::size_t>(actions)));
  auto work = [model = acting.clone(), data = std::move(windows), config, actions]() {
    Result result{model, train_manipulation(model, data, config), actions};
    return result;
  };
  if (background) {
    future_ = std::async(std::launch::async, std::move(work));
  } else {
    std::promise<Result> done;
    try {
      done.set_value(work());
    } catch (...) {
      done.set_exception(std::current_exception());
    }
    future_ = done.get_future();
  }
}

}  // namespace pickahead::collection
