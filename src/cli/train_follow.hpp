#pragma once
// `train manipulation --follow`: the trainer beside collectors (learning/follow_training.hpp).

#include <string>
#include <vector>

#include "command.hpp"
#include "pickahead/learning/manipulation_training.hpp"

namespace pickahead::cli {

struct FollowOptions {
  bool enabled = false;
  int retrain_every = 500;
  long long until_actions = 0;
  double poll_interval_s = 1.0;
};

void add_follow_options(CLI::App& command, FollowOptions& options);

// dbs: exactly one dataset (the one the workers write). out: optional, a shared folder's copy.
int train_follow_command(const FollowOptions& follow, const std::vector<std::string>& dbs, const std::string& out,
                         const std::string& model_config, const ManipulationTrainingConfig& training, bool json,
                         const Invocation& invocation);

}  // namespace pickahead::cli
