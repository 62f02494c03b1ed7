#include "pickahead/learning/follow_training.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>
#include <thread>

#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/published_models.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

namespace {

// New actions are read by id. Ids are drawn when a writer inserts, but transactions commit in their own
// order, so an action may become visible after one with a larger id. Each read therefore goes back this
// many ids before the largest seen, skipping what it has already: a transaction of one action (its
// images and its row) commits within milliseconds, long before a thousand others are recorded.
constexpr std::int64_t reread_ids = 1000;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

}  // namespace

nlohmann::json FollowTrainingConfig::to_json() const {
  return {{"db", redact_dataset_location(db)},
          {"retrain_every", retrain_every},
          {"until_actions", until_actions},
          {"poll_interval_s", poll_interval_s},
          {"model_out", model_out},
          {"model", model.to_json()},
          {"training", training.to_json()}};
}

nlohmann::json FollowSummary::to_json() const {
  return {{"retrainings", retrainings},
          {"trained_on_actions", trained_on_actions},
          {"published_id", published_id},
          {"wall_time_s", wall_time_s},
          {"training_s", training_s}};
}

FollowSummary follow_and_retrain(const FollowTrainingConfig& config,
                                 const std::function<void(const FollowEvent&)>& on_retrained,
                                 const std::function<void(std::int64_t)>& on_waiting) {
  if (config.retrain_every < 1) {
    throw std::invalid_argument("follow training: retrain_every must be >= 1, got " + std::to_string(config.retrain_every));
  }
  if (!(config.poll_interval_s > 0.0)) {
    throw std::invalid_argument("follow training: poll_interval_s must be > 0, got " + std::to_string(config.poll_interval_s));
  }
  const auto start = Clock::now();
  // Writable: the trainer publishes. It may start before the first worker and create the dataset.
  Dataset dataset = Dataset::open(config.db, OpenMode::create_or_open);
  const std::optional<PublishedModel> latest = dataset.latest_model(published_manipulation_model_name);
  ManipulationModelHandle model = latest ? load_published_manipulation_model(dataset, *latest)
                                         : ManipulationModelHandle::create(config.model, config.training.seed);
  FollowSummary summary;
  summary.trained_on_actions = latest ? latest->trained_on_actions : 0;
  summary.published_id = latest ? latest->id : 0;

  const auto until = [&]() -> std::int64_t {
    if (config.until_actions > 0) return config.until_actions;
    const nlohmann::json collection = dataset.collection_config();
    if (collection.is_object() && collection.contains("actions") && collection["actions"].is_number_integer()) {
      return collection["actions"].get<std::int64_t>();
    }
    return std::numeric_limits<std::int64_t>::max();
  };
  const std::int64_t actions_at_start = dataset.action_count();

  TrainingSet windows;
  std::set<std::int64_t> seen;  // ids of the actions whose windows are in `windows` (refused ones too)
  const auto read_new_actions = [&] {
    const std::int64_t from = seen.empty() ? 0 : std::max<std::int64_t>(0, *seen.rbegin() - reread_ids);
    std::vector<ActionRecord> fresh;
    for (ActionRecord& action : dataset.actions({.min_id = from})) {
      if (seen.insert(action.id).second) fresh.push_back(std::move(action));
    }
    append_actions(windows, dataset, fresh, model.config());
  };

  for (;;) {
    const std::int64_t actions = dataset.action_count();
    const std::int64_t target = until();
    const std::int64_t boundary = actions / config.retrain_every * config.retrain_every;
    const bool due = boundary > summary.trained_on_actions || (actions >= target && summary.trained_on_actions < target);
    if (!due) {
      if (summary.trained_on_actions >= target) break;
      if (on_waiting) on_waiting(actions);
      std::this_thread::sleep_for(std::chrono::duration<double>(config.poll_interval_s));
      continue;
    }
    read_new_actions();
    if (windows.size() == 0) {  // only refused actions so far
      std::this_thread::sleep_for(std::chrono::duration<double>(config.poll_interval_s));
      continue;
    }
    const std::int64_t trained_on = static_cast<std::int64_t>(seen.size());
    ManipulationTrainingConfig training = config.training;
    training.seed += static_cast<std::uint64_t>(trained_on);  // as the collector's retrainings
    const auto training_start = Clock::now();
    const TrainingReport report = train_manipulation(model, windows, training);
    const double training_s = seconds_since(training_start);

    ModelMetadata metadata;
    metadata.config = model.config();
    metadata.dataset_id = redact_dataset_location(config.db);
    metadata.training_command = config.training_command;
    metadata.extra = {{"actions_at_training", trained_on},
                      {"retrainings", summary.retrainings + 1},
                      {"training", report.to_json()},
                      {"follow", config.to_json()}};
    const std::int64_t id = publish_manipulation_model(dataset, model, metadata, trained_on);
    // Written atomically: a kill during the write leaves the previous checkpoint intact.
    if (!config.model_out.empty()) model.save(config.model_out, metadata);
    ++summary.retrainings;
    summary.trained_on_actions = trained_on;
    summary.published_id = id;
    summary.training_s += training_s;
    if (on_retrained) {
      FollowEvent event;
      event.trained_on_actions = trained_on;
      event.published_id = id;
      event.report = report;
      event.training_s = training_s;
      const double elapsed = seconds_since(start);
      event.actions_per_s = elapsed > 0 ? static_cast<double>(trained_on - actions_at_start) / elapsed : 0.0;
      on_retrained(event);
    }
  }
  summary.wall_time_s = seconds_since(start);
  return summary;
}

}  // namespace pickahead
