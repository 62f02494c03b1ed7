#include "pickahead/learning/manipulation_training.hpp"

#include <torch/torch.h>

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "data_parallel_tensors.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/models/manipulation_model.hpp"
#include "training_checkpoint.hpp"

namespace pickahead {

const ConfigSchema<ManipulationTrainingConfig>& ManipulationTrainingConfig::schema() {
  using C = ManipulationTrainingConfig;
  static const auto schema =
      ConfigSchema<C>()
          // Batches of one sample are skipped (BatchNorm needs two), so 1 would train nothing.
          .field("batch_size", &C::batch_size, 2, 4096, "samples per optimizer step")
          .field("learning_rate", &C::learning_rate, 1e-7, 1.0, "Adam's learning rate")
          .field("max_epochs", &C::max_epochs, 1, 100000, "at most this many epochs")
          .field("patience", &C::patience, 1, 100000, "epochs without a better validation loss before stopping")
          .field("validation_fraction", &C::validation_fraction, 0.0, 0.9, "share of the episodes held out")
          .field("augment_half_turn", &C::augment_half_turn, "grasp windows turned by 180 degrees at random")
          .field("type_weight", &C::type_weight, 0.0, 100.0, "weight of the type head's cross-entropy")
          .field("max_steps_per_epoch", &C::max_steps_per_epoch, 0, 100000000, "cap per epoch, 0 = a full pass")
          .field("distillation_weight", &C::distillation_weight, 0.0, 1.0, "share of the loss matching a teacher")
          .field("micro_batches", &C::micro_batches, 1, 4096, "shards per batch computed one after another by each process")
          .field("seed", &C::seed, 0, std::numeric_limits<std::uint64_t>::max(), "split, shuffle and initialisation");
  return schema;
}

nlohmann::json TrainingReport::to_json() const {
  nlohmann::json e = nlohmann::json::array();
  for (const auto& r : epochs) {
    e.push_back({{"epoch", r.epoch}, {"train_loss", r.train_loss}, {"validation_loss", r.validation_loss},
                 {"validation_accuracy", r.validation_accuracy}, {"seconds", r.seconds}});
  }
  return {{"best_epoch", best_epoch},
          {"best_validation_loss", best_validation_loss},
          {"best_validation_accuracy", best_validation_accuracy},
          {"train_samples", train_samples},
          {"validation_samples", validation_samples},
          {"resumed", resumed},
          {"epochs", e}};
}

namespace {

struct Batch {
  torch::Tensor x, primitive, reward, type;
};

Batch gather(const TrainingSet& data, const torch::Tensor& windows, const std::vector<std::int64_t>& indices,
             std::size_t begin, std::size_t end) {
  const auto index = torch::tensor(std::vector<std::int64_t>(indices.begin() + static_cast<std::ptrdiff_t>(begin),
                                                             indices.begin() + static_cast<std::ptrdiff_t>(end)),
                                   torch::kInt64);
  auto primitive = torch::from_blob(const_cast<std::int64_t*>(data.primitive.data()),
                                    {static_cast<std::int64_t>(data.size())}, torch::kInt64);
  auto reward = torch::from_blob(const_cast<float*>(data.reward.data()), {static_cast<std::int64_t>(data.size())});
  auto type = torch::from_blob(const_cast<std::int64_t*>(data.type.data()), {static_cast<std::int64_t>(data.size())},
                               torch::kInt64);
  return {windows.index_select(0, index), primitive.index_select(0, index), reward.index_select(0, index),
          type.index_select(0, index)};
}

// The teacher's eval-mode outputs on a batch, without gradients.
ManipulationOutput teacher_outputs(const ManipulationModelHandle& teacher, const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  ManipulationModel& module = torch_module(teacher);
  module->eval();
  return module->forward(x);
}


// Where a run stands after its last finished epoch; the checkpoint holds it.
struct ManipulationProgress {
  int epoch = 1;                    // the next epoch
  long long step = 0;               // optimizer steps done (seeds the shards' dropout)
  std::vector<std::int64_t> order;  // the training samples, shuffled from epoch to epoch
  std::mt19937_64 shuffle_rng;
  std::vector<EpochReport> epochs;
  int best_epoch = 0;
  double best_validation_loss = std::numeric_limits<double>::infinity();
  double best_validation_accuracy = 0.0;
  std::string best_state;           // the best epoch's weights (a serialized archive)
  int epochs_without_improvement = 0;
};

constexpr CheckpointKind checkpoint_kind{"pickahead.manipulation_checkpoint v1", "manipulation training",
                                         "config, data or shards", "delete it to start over"};

std::string serialized(torch::nn::Module& module) {
  std::ostringstream out;
  torch::serialize::OutputArchive archive;
  module.save(archive);
  archive.save_to(out);
  return out.str();
}

torch::Tensor bytes_tensor(const std::string& bytes) {
  return torch::from_blob(const_cast<char*>(bytes.data()), {static_cast<std::int64_t>(bytes.size())}, torch::kUInt8).clone();
}

std::string tensor_bytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return {reinterpret_cast<const char*>(c.data_ptr<std::uint8_t>()), static_cast<std::size_t>(c.numel())};
}

// What a checkpoint must match to be resumed: the config (but the epoch cap, which a resumed run may
// raise), the data's size and the shards (world_size x micro_batches: the same shards on 1 or on W
// processes compute the same).
nlohmann::json checkpoint_identity(const ManipulationTrainingConfig& config, const TrainingReport& report,
                                   const ShardAssignment& shards) {
  nlohmann::json training = config.to_json();
  training.erase("max_epochs");
  training.erase("micro_batches");
  return {{"training", training}, {"train_samples", report.train_samples},
          {"validation_samples", report.validation_samples}, {"shards", shards.shards}};
}

void save_checkpoint(const std::string& path, const nlohmann::json& identity, ManipulationModel& model,
                     torch::optim::Adam& optimizer, const ManipulationProgress& progress) {
  torch::serialize::OutputArchive archive, model_archive, optimizer_archive;
  model->save(model_archive);
  optimizer.save(optimizer_archive);
  archive.write("model", model_archive);
  archive.write("optimizer", optimizer_archive);
  archive.write("best_model", bytes_tensor(progress.best_state));
  archive.write("torch_generator", at::detail::getDefaultCPUGenerator().get_state());
  std::ostringstream shuffle_state;
  shuffle_state << progress.shuffle_rng;
  nlohmann::json epochs = nlohmann::json::array();
  for (const auto& r : progress.epochs) {
    epochs.push_back({r.epoch, r.train_loss, r.validation_loss, r.validation_accuracy, r.seconds});
  }
  const nlohmann::json state{{"epoch", progress.epoch},
                             {"step", progress.step},
                             {"order", progress.order},
                             {"shuffle_rng", shuffle_state.str()},
                             {"epochs", epochs},
                             {"best_epoch", progress.best_epoch},
                             // JSON has no infinity: null until an epoch was best
                             {"best_validation_loss", progress.best_epoch > 0 ? nlohmann::json(progress.best_validation_loss) : nlohmann::json()},
                             {"best_validation_accuracy", progress.best_validation_accuracy},
                             {"epochs_without_improvement", progress.epochs_without_improvement}};
  write_training_checkpoint(archive, checkpoint_kind, identity, state, path);
}

// Loads the checkpoint at `path` into the model, the optimizer, the default generator and `progress`;
// false when there is none.
bool load_checkpoint(const std::string& path, const nlohmann::json& identity, ManipulationModel& model,
                     torch::optim::Adam& optimizer, ManipulationProgress& progress) {
  torch::serialize::InputArchive archive;
  nlohmann::json state;
  if (!read_training_checkpoint(path, checkpoint_kind, identity, archive, state)) return false;
  torch::serialize::InputArchive model_archive, optimizer_archive;
  archive.read("model", model_archive);
  model->load(model_archive);
  archive.read("optimizer", optimizer_archive);
  optimizer.load(optimizer_archive);
  torch::Tensor best, generator;
  archive.read("best_model", best);
  archive.read("torch_generator", generator);
  at::Generator(at::detail::getDefaultCPUGenerator()).set_state(generator);
  progress.best_state = tensor_bytes(best);
  progress.epoch = state.at("epoch");
  progress.step = state.at("step");
  progress.order = state.at("order").get<std::vector<std::int64_t>>();
  std::istringstream shuffle_state(state.at("shuffle_rng").get<std::string>());
  shuffle_state >> progress.shuffle_rng;
  progress.epochs.clear();
  for (const auto& e : state.at("epochs")) progress.epochs.push_back({e.at(0), e.at(1), e.at(2), e.at(3), e.at(4)});
  progress.best_epoch = state.at("best_epoch");
  if (!state.at("best_validation_loss").is_null()) progress.best_validation_loss = state.at("best_validation_loss");
  progress.best_validation_accuracy = state.at("best_validation_accuracy");
  progress.epochs_without_improvement = state.at("epochs_without_improvement");
  return true;
}

}  // namespace

TrainingReport train_manipulation(const ManipulationModelHandle& handle, const TrainingSet& data,
                                  const ManipulationTrainingConfig& config,
                                  const std::function<void(const EpochReport&)>& on_epoch,
                                  const ManipulationModelHandle& teacher, const ManipulationTrainingRun& run) {
  if (data.size() == 0) throw std::invalid_argument("train_manipulation: the training set is empty");
  if (!teacher.empty() && teacher.config().window_side_m != handle.config().window_side_m) {
    throw std::invalid_argument("train_manipulation: the teacher sees windows of " +
                                std::to_string(teacher.config().window_side_m) + " m, the model of " +
                                std::to_string(handle.config().window_side_m) + " m");
  }
  ProcessGroup alone(DataParallelConfig{});
  ProcessGroup& group = run.parallel != nullptr ? *run.parallel : alone;
  const ShardAssignment shards = group.shards(config.micro_batches);
  // BatchNorm needs two samples per shard (a smaller last batch is skipped).
  if (config.batch_size < 2 * shards.shards) {
    throw ConfigError("training.batch_size = " + std::to_string(config.batch_size) + " gives shards of fewer than 2 samples with " +
                      std::to_string(group.world_size()) + " ranks x training.micro_batches = " +
                      std::to_string(config.micro_batches));
  }
  torch::manual_seed(config.seed);
  ManipulationModel& model = torch_module(handle);
  const auto n = static_cast<std::int64_t>(data.size());
  const torch::Tensor windows =
      torch::from_blob(const_cast<float*>(data.windows.data()), {n, 1, manipulation_window_px, manipulation_window_px})
          .clone();
  const EpisodeSplit split = split_by_episode(data.episode, config.validation_fraction, config.seed);
  TrainingReport report;
  report.train_samples = split.train.size();
  report.validation_samples = split.validation.size();
  if (split.train.empty()) throw std::invalid_argument("train_manipulation: no training samples after the split");

  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(config.learning_rate));
  ManipulationLossConfig loss_config;
  loss_config.type_weight = config.type_weight;

  // The labels' loss, mixed with the teacher's when there is one (training and validation alike, so that
  // early stopping follows what is optimised).
  const auto batch_loss = [&](const ManipulationOutput& output, const Batch& batch) {
    torch::Tensor loss = manipulation_loss(output, batch.primitive, batch.reward, batch.type, loss_config).total;
    if (teacher.empty()) return loss;
    const ManipulationOutput soft = teacher_outputs(teacher, batch.x);
    const torch::Tensor matched =
        torch::binary_cross_entropy_with_logits(output.reward_logits, soft.rewards()) +
        config.type_weight * -(soft.type_probabilities() * torch::log_softmax(output.type_logits, 1)).sum(1).mean();
    return (1.0 - config.distillation_weight) * loss + config.distillation_weight * matched;
  };

  // Loss and accuracy over `indices`, each process evaluating its shards of them.
  auto evaluate = [&](const std::vector<std::int64_t>& indices, double& loss, double& accuracy) {
    torch::NoGradGuard no_grad;
    model->eval();
    std::vector<double> sums{0.0, 0.0};  // loss x samples, correct samples
    for (int s = shards.first; s < shards.first + shards.count; ++s) {
      const ShardRange range = shard_range(indices.size(), shards.shards, s);
      for (std::size_t b = range.begin; b < range.end; b += 256) {
        const std::size_t e = std::min(range.end, b + 256);
        const Batch batch = gather(data, windows, indices, b, e);
        const ManipulationOutput out = model->forward(batch.x);
        sums[0] += batch_loss(out, batch).item<double>() * static_cast<double>(e - b);
        const auto predicted = out.rewards().flatten(1).gather(1, batch.primitive.unsqueeze(1)).squeeze(1);
        sums[1] += (predicted.gt(0.5) == batch.reward.gt(0.5)).sum().item<double>();
      }
    }
    group.allreduce_sum(sums);
    loss = sums[0] / static_cast<double>(indices.size());
    accuracy = sums[1] / static_cast<double>(indices.size());
  };

  ManipulationProgress progress;
  progress.order = split.train;
  progress.shuffle_rng.seed(config.seed + 1);
  const nlohmann::json identity = checkpoint_identity(config, report, shards);
  if (!run.checkpoint_path.empty()) {
    report.resumed = load_checkpoint(run.checkpoint_path, identity, model, optimizer, progress);
  }
  if (group.world_size() > 1) {
    // Rank 0's weights (fresh or resumed) everywhere; and a rank that read another checkpoint than rank
    // 0 (a folder that is not shared) would silently train something else.
    data_parallel::broadcast_module(group, *model);
    std::vector<double> position{static_cast<double>(progress.epoch)};
    group.broadcast_from_rank0(position);
    if (position[0] != progress.epoch) {
      throw std::runtime_error("rank " + std::to_string(group.rank()) + " resumes at epoch " +
                               std::to_string(progress.epoch) + " but rank 0 at epoch " +
                               std::to_string(static_cast<int>(position[0])) + ": every rank must read rank 0's checkpoint " +
                               run.checkpoint_path + " (a shared folder)");
    }
  }

  const std::vector<torch::Tensor> parameters = model->parameters();
  while (progress.epoch <= config.max_epochs && progress.epochs_without_improvement < config.patience) {
    const int epoch = progress.epoch;
    const auto start = std::chrono::steady_clock::now();
    model->train();
    std::vector<std::int64_t>& order = progress.order;
    std::shuffle(order.begin(), order.end(), progress.shuffle_rng);
    std::vector<double> loss_sum{0.0};  // of the global batches' mean losses (this process's shares)
    int steps = 0;
    for (std::size_t b = 0; b < order.size(); b += static_cast<std::size_t>(config.batch_size)) {
      if (config.max_steps_per_epoch > 0 && steps >= config.max_steps_per_epoch) break;
      const std::size_t e = std::min(order.size(), b + static_cast<std::size_t>(config.batch_size));
      if (e - b < 2 * static_cast<std::size_t>(shards.shards)) continue;  // BatchNorm needs two samples a shard
      const auto global_size = static_cast<std::int64_t>(e - b);
      // This process's shards are contiguous: gather only them.
      const ShardRange mine{shard_range(e - b, shards.shards, shards.first).begin,
                            shard_range(e - b, shards.shards, shards.first + shards.count - 1).end};
      Batch batch = gather(data, windows, order, b + mine.begin, b + mine.end);
      if (config.augment_half_turn) {
        // Turn a random half of the grasp windows by 180 degrees (flip both axes). Drawn for the whole
        // global batch on every rank, so that a sample's draw does not depend on the shards.
        const auto draw = torch::rand({global_size}).narrow(0, static_cast<std::int64_t>(mine.begin),
                                                             static_cast<std::int64_t>(mine.size()));
        const auto turn = draw.lt(0.5).logical_and(batch.primitive.lt(grasp_primitive_count));
        const auto turned = batch.x.flip({2, 3});
        batch.x = torch::where(turn.view({-1, 1, 1, 1}), turned, batch.x);
      }
      optimizer.zero_grad();
      if (shards.shards == 1) {
        const torch::Tensor loss = batch_loss(model->forward(batch.x), batch);
        loss.backward();
        loss_sum[0] += loss.item<double>();
      } else {
        data_parallel::ShardedBuffers buffers(*model, shards, &group);
        const data_parallel::ShardRandomness randomness(config.seed * 1000003 + static_cast<std::uint64_t>(progress.step));
        for (int s = shards.first; s < shards.first + shards.count; ++s) {
          const ShardRange range = shard_range(e - b, shards.shards, s);
          const auto begin = static_cast<std::int64_t>(range.begin - mine.begin);
          const auto size = static_cast<std::int64_t>(range.size());
          const Batch shard{batch.x.narrow(0, begin, size), batch.primitive.narrow(0, begin, size),
                            batch.reward.narrow(0, begin, size), batch.type.narrow(0, begin, size)};
          buffers.before_shard();
          randomness.seed_shard(s);
          // Scaled by the shard's share: the sum over the shards is the global batch's mean loss.
          const torch::Tensor loss = batch_loss(model->forward(shard.x), shard) * (static_cast<double>(size) / global_size);
          loss.backward();
          loss_sum[0] += loss.item<double>();
          buffers.after_shard();
        }
        buffers.finish();
        data_parallel::allreduce_gradients(group, parameters);
      }
      optimizer.step();
      ++steps;
      ++progress.step;
    }
    group.allreduce_sum(loss_sum);
    EpochReport r;
    r.epoch = epoch;
    r.train_loss = steps > 0 ? loss_sum[0] / steps : 0.0;
    if (!split.validation.empty()) {
      evaluate(split.validation, r.validation_loss, r.validation_accuracy);
    } else {
      r.validation_loss = r.train_loss;  // no held-out data: the training loss decides
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.epochs.push_back(r);
    if (on_epoch) on_epoch(r);
    if (r.validation_loss < progress.best_validation_loss) {
      progress.best_validation_loss = r.validation_loss;
      progress.best_validation_accuracy = r.validation_accuracy;
      progress.best_epoch = epoch;
      progress.best_state = serialized(*model);
      progress.epochs_without_improvement = 0;
    } else {
      ++progress.epochs_without_improvement;
    }
    ++progress.epoch;
    if (!run.checkpoint_path.empty() && group.writes_files()) {
      save_checkpoint(run.checkpoint_path, identity, model, optimizer, progress);
    }
  }
  report.epochs = progress.epochs;
  report.best_epoch = progress.best_epoch;
  report.best_validation_loss = progress.best_validation_loss;
  report.best_validation_accuracy = progress.best_validation_accuracy;
  if (!progress.best_state.empty()) {
    std::istringstream best(progress.best_state);
    torch::serialize::InputArchive archive;
    archive.load_from(best);
    model->load(archive);
  }
  model->eval();
  return report;
}

}  // namespace pickahead
