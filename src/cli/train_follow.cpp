// pickahead train manipulation --follow: retrain M as collectors (collect --worker K) fill a dataset.

#include "train_follow.hpp"

#include <cstdio>
#include <iostream>

#include "options.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/follow_training.hpp"

namespace pickahead::cli {

void add_follow_options(CLI::App& command, FollowOptions& options) {
  command.add_flag("--follow", options.enabled,
                   "follow the dataset that collectors (collect --worker K) write: retrain every --retrain-every new "
                   "actions and publish each M into the dataset for them (resumes from the newest published M)");
  command.add_option("--retrain-every", options.retrain_every, "with --follow: new actions between retrainings")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command.add_option("--until", options.until_actions,
                     "with --follow: stop after the retraining on this many actions (default: the collection's target)")
      ->check(CLI::Range(0LL, 1000000000000LL));
  command.add_option("--poll-interval", options.poll_interval_s, "with --follow: seconds between looks at the dataset")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
}

int train_follow_command(const FollowOptions& follow, const std::vector<std::string>& dbs, const std::string& out,
                         const std::string& model_config, const ManipulationTrainingConfig& training, bool json,
                         const Invocation& invocation) {
  if (dbs.size() != 1) {
    throw ConfigError("train manipulation --follow: give exactly one --db (the dataset the collectors write), got " +
                      std::to_string(dbs.size()));
  }
  FollowTrainingConfig config;
  config.db = dbs.front();
  config.retrain_every = follow.retrain_every;
  config.until_actions = follow.until_actions;
  config.poll_interval_s = follow.poll_interval_s;
  config.model_out = out;
  config.training_command = invocation.command_line;
  config.training = training;
  if (!model_config.empty()) config.model = ManipulationModelConfig::from_json(read_json_file(model_config));
  const std::string shown = redact_dataset_location(config.db);
  std::fprintf(stderr, "following %s: retraining M every %d new actions, publishing each into the dataset\n",
               shown.c_str(), config.retrain_every);
  const bool tty = stderr_is_terminal();
  long long last_waiting = -1;
  const FollowSummary summary = follow_and_retrain(
      config,
      [&](const FollowEvent& e) {
        std::fprintf(stderr,
                     "%spublished M #%lld: trained on %lld actions in %.1f s, validation loss %.3f, accuracy %.1f %% "
                     "(epoch %d); actions arrive at %.2f/s\n",
                     tty ? "\r\033[K" : "", static_cast<long long>(e.published_id),
                     static_cast<long long>(e.trained_on_actions), e.training_s, e.report.best_validation_loss,
                     100 * e.report.best_validation_accuracy, e.report.best_epoch, e.actions_per_s);
      },
      [&](std::int64_t actions) {
        if (actions == last_waiting && !tty) return;
        last_waiting = actions;
        std::fprintf(stderr, "%swaiting: %lld actions in the dataset%s", tty ? "\r\033[K" : "",
                     static_cast<long long>(actions), tty ? "" : "\n");
      });
  std::printf("%d retrainings in %.1f s (%.1f s training); the newest M (#%lld) saw %lld actions\n", summary.retrainings,
              summary.wall_time_s, summary.training_s, static_cast<long long>(summary.published_id),
              static_cast<long long>(summary.trained_on_actions));
  if (json) std::cout << summary.to_json().dump() << std::endl;
  return 0;
}

}  // namespace pickahead::cli
