#include "transition_checkpoint.hpp"

#include <torch/torch.h>

#include "training_checkpoint.hpp"

namespace pickahead::transition_training {

namespace {

constexpr CheckpointKind checkpoint_kind{"pickahead.transition_checkpoint v1", "transition training",
                                         "configs or pair count", "delete it or use another --out to start over"};

}  // namespace

nlohmann::json checkpoint_identity(const TransitionModelConfig& model, const TransitionTrainingConfig& training,
                                   std::size_t pairs, const std::string& init_model_path, const ShardAssignment& shards) {
  nlohmann::json training_json = training.to_json();
  // These may change between a run and its resumption without changing the result's meaning.
  training_json.erase("checkpoint_every_steps");
  training_json.erase("epochs");
  // What counts is the number of shards (world_size x micro_batches): 1 process with micro_batches = W
  // resumes W ranks and vice versa. Left out for 1 shard, so that older checkpoints still match.
  training_json.erase("micro_batches");
  nlohmann::json identity{{"model", model.to_json()}, {"training", training_json}, {"pairs", pairs}};
  if (!init_model_path.empty()) identity["init"] = init_model_path;
  if (shards.shards > 1) identity["shards"] = shards.shards;
  return identity;
}

void save_checkpoint(Trainer& trainer, const Position& position, const nlohmann::json& identity, const std::string& path) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model, generator_optimizer, discriminator_optimizer;
  trainer.model->save(model);
  trainer.generator_optimizer->save(generator_optimizer);
  archive.write("model", model);
  archive.write("generator_optimizer", generator_optimizer);
  if (trainer.discriminator_optimizer) {
    trainer.discriminator_optimizer->save(discriminator_optimizer);
    archive.write("discriminator_optimizer", discriminator_optimizer);
  }
  nlohmann::json reports = nlohmann::json::array();
  for (const auto& e : position.epochs) reports.push_back(e.to_json());
  const nlohmann::json state{{"epoch", position.epoch},
                             {"step_in_epoch", position.step_in_epoch},
                             {"step", position.step},
                             {"sums", {position.generator_sum, position.discriminator_sum, position.l1_sum, position.kl_sum}},
                             {"epochs", reports}};
  write_training_checkpoint(archive, checkpoint_kind, identity, state, path);
}

// Loads a checkpoint into the trainer; false when there is none.
bool load_checkpoint(Trainer& trainer, Position& position, const nlohmann::json& identity, const std::string& path) {
  torch::serialize::InputArchive archive;
  nlohmann::json state;
  if (!read_training_checkpoint(path, checkpoint_kind, identity, archive, state)) return false;
  torch::serialize::InputArchive model, generator_optimizer, discriminator_optimizer;
  archive.read("model", model);
  trainer.model->load(model);
  archive.read("generator_optimizer", generator_optimizer);
  trainer.generator_optimizer->load(generator_optimizer);
  if (trainer.discriminator_optimizer) {
    archive.read("discriminator_optimizer", discriminator_optimizer);
    trainer.discriminator_optimizer->load(discriminator_optimizer);
  }
  position.epoch = state.at("epoch");
  position.step_in_epoch = state.at("step_in_epoch");
  position.step = state.at("step");
  const auto& sums = state.at("sums");
  position.generator_sum = sums.at(0);
  position.discriminator_sum = sums.at(1);
  position.l1_sum = sums.at(2);
  position.kl_sum = sums.at(3);
  position.epochs.clear();
  for (const auto& e : state.at("epochs")) position.epochs.push_back(TransitionEpochReport::from_json(e));
  return true;
}

}  // namespace pickahead::transition_training
