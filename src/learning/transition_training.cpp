#include "pickahead/learning/transition_training.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>

#include "data_parallel_tensors.hpp"
#include "transition_checkpoint.hpp"
#include "transition_trainer.hpp"
#include "transition_validation.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {

namespace {

using transition_training::Batch;
using transition_training::Losses;
using transition_training::Position;
using transition_training::Trainer;
using transition_training::checkpoint_identity;
using transition_training::gather;
using transition_training::load_checkpoint;
using transition_training::save_checkpoint;
using transition_training::validate;
using transition_training::write_grid;

constexpr float success_reward = 0.5f;  // a grasp at or above this reward held its object

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The training pairs of one epoch before shuffling: each once, successful grasps and shifts repeated.
std::vector<std::int64_t> epoch_pairs(const TransitionPairs& pairs, const std::vector<std::int64_t>& train,
                                      const TransitionTrainingConfig& config) {
  std::vector<std::int64_t> order;
  for (const std::int64_t i : train) {
    const auto k = static_cast<std::size_t>(i);
    const bool shift = is_shift(static_cast<Primitive>(pairs.primitive[k]));
    const bool success = !shift && pairs.reward[k] >= success_reward;
    const int repeats = shift ? config.shift_repeats : success ? config.successful_grasp_repeats : 1;
    for (int r = 0; r < repeats; ++r) order.push_back(i);
  }
  return order;
}

}  // namespace

const ConfigSchema<TransitionTrainingConfig>& TransitionTrainingConfig::schema() {
  using C = TransitionTrainingConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("batch_size", &C::batch_size, 2, 4096, "pairs per optimizer step")
          .field("generator_learning_rate", &C::generator_learning_rate, 1e-8, 1.0, "Adam, G and E")
          .field("discriminator_learning_rate", &C::discriminator_learning_rate, 1e-8, 1.0, "Adam, D and D2")
          .field("adam_beta1", &C::adam_beta1, 0.0, 0.999, "Adam's beta1")
          .field("epochs", &C::epochs, 1, 1000000, "epochs to train")
          .field("max_steps_per_epoch", &C::max_steps_per_epoch, 0, 100000000, "cap per epoch, 0 = a full pass")
          .field("validation_fraction", &C::validation_fraction, 0.0, 0.9, "share of the episodes held out")
          .field("validation_pairs", &C::validation_pairs, 1, 100000000, "validation pairs evaluated per epoch")
          .field("l1_weight", &C::l1_weight, 0.0, 1e6, "L1 of the cVAE-GAN branch (and pix2pix, vae)")
          .field("kl_weight", &C::kl_weight, 0.0, 1e6, "KL per sample")
          .field("random_l1_weight", &C::random_l1_weight, 0.0, 1e6, "L1 of the cLR-GAN branch")
          .field("latent_weight", &C::latent_weight, 0.0, 1e6, "latent regression, updates G only")
          .field("real_label", &C::real_label, 0.5, 1.0, "one-sided label smoothing")
          .field("discriminator_noise_std", &C::discriminator_noise_std, 0.0, 1.0, "noise on D's window inputs")
          .field("augment", &C::augment, "mirror images the gripper's symmetry allows")
          .field("checkpoint_every_steps", &C::checkpoint_every_steps, 1, 100000000, "steps between checkpoints")
          .field("grid_examples", &C::grid_examples, 0, 64, "validation pairs in the per-epoch picture grid")
          .field("grid_samples", &C::grid_samples, 2, 256, "latent samples for the grid's uncertainty")
          .field("changed_threshold_m", &C::changed_threshold_m, 0.0, 1.0, "'changed' pixels of the metric")
          .field("successful_grasp_repeats", &C::successful_grasp_repeats, 1, 1000,
                 "times each successful grasp is listed per epoch")
          .field("shift_repeats", &C::shift_repeats, 1, 1000, "times each shift is listed per epoch")
          .field("micro_batches", &C::micro_batches, 1, 4096, "shards per batch computed one after another by each process")
          .field("seed", &C::seed, 0, std::numeric_limits<std::uint64_t>::max(), "split, order and every step");
  return schema;
}

nlohmann::json TransitionEpochReport::to_json() const {
  return {{"epoch", epoch},
          {"steps", steps},
          {"generator_loss", generator_loss},
          {"discriminator_loss", discriminator_loss},
          {"l1", l1},
          {"kl", kl},
          {"validation_l1_mm_window", validation_l1_mm_window},
          {"validation_l1_mm_changed", validation_l1_mm_changed},
          {"validation_l1_mm_unchanged_baseline", validation_l1_mm_unchanged_baseline},
          {"seconds", seconds}};
}

TransitionEpochReport TransitionEpochReport::from_json(const nlohmann::json& json) {
  TransitionEpochReport r;
  r.epoch = json.at("epoch");
  r.steps = json.at("steps");
  r.generator_loss = json.at("generator_loss");
  r.discriminator_loss = json.at("discriminator_loss");
  r.l1 = json.at("l1");
  r.kl = json.at("kl");
  r.validation_l1_mm_window = json.at("validation_l1_mm_window");
  r.validation_l1_mm_changed = json.at("validation_l1_mm_changed");
  r.validation_l1_mm_unchanged_baseline = json.at("validation_l1_mm_unchanged_baseline");
  r.seconds = json.at("seconds");
  return r;
}

nlohmann::json TransitionTrainingReport::to_json() const {
  nlohmann::json e = nlohmann::json::array();
  for (const auto& r : epochs) e.push_back(r.to_json());
  return {{"train_pairs", train_pairs}, {"validation_pairs", validation_pairs}, {"resumed", resumed}, {"epochs", e}};
}

TransitionModelHandle train_transition(const TransitionPairs& pairs, const TransitionModelConfig& model_config,
                                       const TransitionTrainingConfig& config, const TransitionTrainingOutput& output,
                                       TransitionTrainingReport* report_out,
                                       const std::function<void(const TransitionTrainingProgress&)>& on_progress,
                                       const std::function<void(const TransitionEpochReport&)>& on_epoch,
                                       ProcessGroup* parallel) {
  if (pairs.size() == 0) throw std::invalid_argument("train_transition: no training pairs");
  if (output.model_path.empty()) throw std::invalid_argument("train_transition: no output path");
  const EpisodeSplit split = split_by_episode(pairs.episode, config.validation_fraction, config.seed);
  if (split.train.empty()) throw std::invalid_argument("train_transition: no training pairs after the split");
  const TransitionPairs validation = pairs.subset(split.validation);

  ProcessGroup alone(DataParallelConfig{});
  ProcessGroup& group = parallel != nullptr ? *parallel : alone;
  const ShardAssignment shards = group.shards(config.micro_batches);
  if (config.batch_size < shards.shards) {
    throw ConfigError("transition_training.batch_size = " + std::to_string(config.batch_size) + " is below the " +
                      std::to_string(shards.shards) + " shards of " + std::to_string(group.world_size()) +
                      " ranks x transition_training.micro_batches = " + std::to_string(config.micro_batches));
  }
  const bool writes_files = group.writes_files();

  torch::manual_seed(config.seed);
  Trainer trainer(model_config, config, group);
  Position position;
  const nlohmann::json identity = checkpoint_identity(model_config, config, pairs.size(), output.init_model_path, shards);
  const std::string checkpoint_path = output.model_path + ".checkpoint";
  TransitionTrainingReport report;
  // Every rank reads the same checkpoint (rank 0 wrote it); across machines it must be in a shared folder.
  report.resumed = load_checkpoint(trainer, position, identity, checkpoint_path);
  if (!report.resumed && !output.init_model_path.empty()) load_transition_model_into(trainer.model, output.init_model_path);
  if (group.world_size() > 1) {
    data_parallel::broadcast_module(group, *trainer.model);
    std::vector<double> step{static_cast<double>(position.step)};
    group.broadcast_from_rank0(step);
    if (step[0] != static_cast<double>(position.step)) {
      throw std::runtime_error("rank " + std::to_string(group.rank()) + " resumes at step " + std::to_string(position.step) +
                               " but rank 0 at step " + std::to_string(static_cast<long long>(step[0])) +
                               ": every rank must read rank 0's checkpoint " + checkpoint_path + " (a shared folder)");
    }
  }
  const std::vector<std::int64_t> train_order = epoch_pairs(pairs, split.train, config);
  report.train_pairs = split.train.size();
  report.validation_pairs = split.validation.size();
  if (!output.grid_directory.empty() && writes_files) std::filesystem::create_directories(output.grid_directory);

  const auto b = static_cast<std::size_t>(config.batch_size);
  int steps_per_epoch = static_cast<int>((train_order.size() + b - 1) / b);
  if (config.max_steps_per_epoch > 0) steps_per_epoch = std::min(steps_per_epoch, config.max_steps_per_epoch);
  const long long total_steps = static_cast<long long>(steps_per_epoch) * config.epochs;
  const TransitionModelHandle handle = make_handle(trainer.model, TransitionMetadata{});

  const ProgressMeter meter(total_steps, position.step);  // the rate of this process
  auto epoch_start = std::chrono::steady_clock::now();
  while (position.epoch <= config.epochs) {
    // The epoch's order and every step's randomness derive from the seed, so a resumed run continues
    // exactly where the killed one was.
    std::vector<std::int64_t> order = train_order;
    std::mt19937_64 shuffle_rng(config.seed * 7919 + static_cast<std::uint64_t>(position.epoch));
    std::shuffle(order.begin(), order.end(), shuffle_rng);
    while (position.step_in_epoch < steps_per_epoch) {
      const std::size_t begin = static_cast<std::size_t>(position.step_in_epoch) * b % order.size();
      const std::size_t end = std::min(order.size(), begin + b);
      const std::uint64_t step_seed = config.seed * 1000003 + static_cast<std::uint64_t>(position.step);
      std::mt19937_64 rng(step_seed);
      torch::manual_seed(step_seed);
      // The whole global batch on every rank (its flips drawn as one process draws them); each rank
      // computes its shards of it.
      const Batch batch = gather(pairs, order, begin, end, config.augment, rng);
      const Losses losses = trainer.step(batch, step_seed);
      position.generator_sum += losses.generator;
      position.discriminator_sum += losses.discriminator;
      position.l1_sum += losses.l1;
      position.kl_sum += losses.kl;
      ++position.step_in_epoch;
      ++position.step;
      if (on_progress) {
        TransitionTrainingProgress p;
        p.epoch = position.epoch;
        p.epochs = config.epochs;
        p.step = position.step;
        p.total_steps = total_steps;
        p.progress = meter.read(position.step);
        p.generator_loss = position.generator_sum / position.step_in_epoch;
        p.discriminator_loss = position.discriminator_sum / position.step_in_epoch;
        on_progress(p);
      }
      if (writes_files && position.step % config.checkpoint_every_steps == 0 && position.step_in_epoch < steps_per_epoch) {
        save_checkpoint(trainer, position, identity, checkpoint_path);
      }
    }
    TransitionEpochReport r;
    r.epoch = position.epoch;
    r.steps = position.step_in_epoch;
    r.generator_loss = position.generator_sum / r.steps;
    r.discriminator_loss = position.discriminator_sum / r.steps;
    r.l1 = position.l1_sum / r.steps;
    r.kl = position.kl_sum / r.steps;
    trainer.model->eval();
    if (validation.size() > 0) validate(handle, validation, config, group, r);
    if (!output.grid_directory.empty() && validation.size() > 0 && writes_files) {
      char name[32];
      std::snprintf(name, sizeof(name), "epoch-%03d.png", position.epoch);
      write_grid(handle, validation, config, (std::filesystem::path(output.grid_directory) / name).string());
    }
    r.seconds = seconds_since(epoch_start);
    epoch_start = std::chrono::steady_clock::now();
    position.epochs.push_back(r);
    if (on_epoch) on_epoch(r);
    ++position.epoch;
    position.step_in_epoch = 0;
    position.generator_sum = position.discriminator_sum = position.l1_sum = position.kl_sum = 0.0;
    if (writes_files) save_checkpoint(trainer, position, identity, checkpoint_path);
  }
  report.epochs = position.epochs;

  trainer.model->eval();
  TransitionMetadata metadata;
  static_cast<ModelProvenance&>(metadata) = output.provenance;
  metadata.config = model_config;
  metadata.extra["training"] = report.to_json();
  metadata.extra["training_config"] = config.to_json();
  if (writes_files) save_transition_model(trainer.model, metadata, output.model_path);
  if (report_out != nullptr) *report_out = report;
  return make_handle(trainer.model, metadata);
}

}  // namespace pickahead
