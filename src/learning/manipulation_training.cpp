#include "pickahead/learning/manipulation_training.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "pickahead/models/manipulation_model.hpp"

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
          .field("seed", &C::seed, 0, std::numeric_limits<std::uint64_t>::max(), "split, shuffle and initialisation");
  return schema;
}

void ManipulationTrainingConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json ManipulationTrainingConfig::to_json() const { return schema().to_json(*this); }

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

}  // namespace

TrainingReport train_manipulation(const ManipulationModelHandle& handle, const TrainingSet& data,
                                  const ManipulationTrainingConfig& config,
                                  const std::function<void(const EpochReport&)>& on_epoch,
                                  const ManipulationModelHandle& teacher) {
  if (data.size() == 0) throw std::invalid_argument("train_manipulation: the training set is empty");
  if (!teacher.empty() && teacher.config().window_side_m != handle.config().window_side_m) {
    throw std::invalid_argument("train_manipulation: the teacher sees windows of " +
                                std::to_string(teacher.config().window_side_m) + " m, the model of " +
                                std::to_string(handle.config().window_side_m) + " m");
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
  std::mt19937_64 rng(config.seed + 1);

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

  auto evaluate = [&](const std::vector<std::int64_t>& indices, double& loss, double& accuracy) {
    torch::NoGradGuard no_grad;
    model->eval();
    double total = 0.0, correct = 0.0;
    for (std::size_t b = 0; b < indices.size(); b += 256) {
      const std::size_t e = std::min(indices.size(), b + 256);
      const Batch batch = gather(data, windows, indices, b, e);
      const ManipulationOutput out = model->forward(batch.x);
      total += batch_loss(out, batch).item<double>() * static_cast<double>(e - b);
      const auto predicted = out.rewards().flatten(1).gather(1, batch.primitive.unsqueeze(1)).squeeze(1);
      correct += (predicted.gt(0.5) == batch.reward.gt(0.5)).sum().item<double>();
    }
    loss = total / static_cast<double>(indices.size());
    accuracy = correct / static_cast<double>(indices.size());
  };

  std::stringstream best_state;
  auto remember_best = [&] {
    best_state.str("");
    best_state.clear();
    torch::serialize::OutputArchive archive;
    model->save(archive);
    archive.save_to(best_state);
  };
  report.best_validation_loss = std::numeric_limits<double>::infinity();
  int epochs_without_improvement = 0;
  std::vector<std::int64_t> order = split.train;
  for (int epoch = 1; epoch <= config.max_epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    model->train();
    std::shuffle(order.begin(), order.end(), rng);
    double loss_sum = 0.0;
    int steps = 0;
    for (std::size_t b = 0; b < order.size(); b += static_cast<std::size_t>(config.batch_size)) {
      if (config.max_steps_per_epoch > 0 && steps >= config.max_steps_per_epoch) break;
      const std::size_t e = std::min(order.size(), b + static_cast<std::size_t>(config.batch_size));
      if (e - b < 2) continue;  // BatchNorm needs two samples
      Batch batch = gather(data, windows, order, b, e);
      if (config.augment_half_turn) {
        // Turn a random half of the grasp windows by 180 degrees (flip both axes).
        const auto turn = torch::rand({batch.x.size(0)}).lt(0.5).logical_and(batch.primitive.lt(grasp_primitive_count));
        const auto turned = batch.x.flip({2, 3});
        batch.x = torch::where(turn.view({-1, 1, 1, 1}), turned, batch.x);
      }
      optimizer.zero_grad();
      const torch::Tensor loss = batch_loss(model->forward(batch.x), batch);
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
      ++steps;
    }
    EpochReport r;
    r.epoch = epoch;
    r.train_loss = steps > 0 ? loss_sum / steps : 0.0;
    if (!split.validation.empty()) {
      evaluate(split.validation, r.validation_loss, r.validation_accuracy);
    } else {
      r.validation_loss = r.train_loss;  // no held-out data: the training loss decides
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    report.epochs.push_back(r);
    if (on_epoch) on_epoch(r);
    if (r.validation_loss < report.best_validation_loss) {
      report.best_validation_loss = r.validation_loss;
      report.best_validation_accuracy = r.validation_accuracy;
      report.best_epoch = epoch;
      remember_best();
      epochs_without_improvement = 0;
    } else if (++epochs_without_improvement >= config.patience) {
      break;
    }
  }
  torch::serialize::InputArchive archive;
  archive.load_from(best_state);
  model->load(archive);
  model->eval();
  return report;
}

}  // namespace pickahead
