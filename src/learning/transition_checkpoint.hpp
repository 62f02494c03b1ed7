#pragma once
// Where a training run of T stands, and its checkpoint (training_checkpoint.hpp's format): a killed run
// resumes exactly where it was. Internal to src/learning (includes LibTorch).

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "transition_trainer.hpp"

namespace pickahead::transition_training {

// Where a run stands; stored in the checkpoint.
struct Position {
  int epoch = 1;             // the epoch in progress (from 1)
  int step_in_epoch = 0;     // steps of it already done
  long long step = 0;        // all steps done
  double generator_sum = 0.0, discriminator_sum = 0.0, l1_sum = 0.0, kl_sum = 0.0;  // this epoch so far
  std::vector<TransitionEpochReport> epochs;
};

// What must be equal for a checkpoint to be resumed: the configs, the data and the shards.
nlohmann::json checkpoint_identity(const TransitionModelConfig& model, const TransitionTrainingConfig& training,
                                   std::size_t pairs, const std::string& init_model_path, const ShardAssignment& shards);

void save_checkpoint(Trainer& trainer, const Position& position, const nlohmann::json& identity, const std::string& path);

// Loads a checkpoint into the trainer; false when there is none.
bool load_checkpoint(Trainer& trainer, Position& position, const nlohmann::json& identity, const std::string& path);

}  // namespace pickahead::transition_training
