#include "pickahead/learning/transition_training.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <tuple>
#include <stdexcept>

#include "data_parallel_tensors.hpp"
#include "training_checkpoint.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/image/transition_grid.hpp"
#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {

namespace {

constexpr std::size_t window_values = transition_window_px * transition_window_px;
constexpr CheckpointKind checkpoint_kind{"pickahead.transition_checkpoint v1", "transition training",
                                         "configs or pair count", "delete it or use another --out to start over"};
constexpr float success_reward = 0.5f;  // a grasp at or above this reward held its object

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Batch {
  torch::Tensor before, after, condition;
};

Batch gather(const TransitionPairs& pairs, const std::vector<std::int64_t>& indices, std::size_t begin, std::size_t end,
             bool augment, std::mt19937_64& rng) {
  const auto n = static_cast<int64_t>(end - begin);
  torch::Tensor before = torch::empty({n, 1, transition_window_px, transition_window_px});
  torch::Tensor after = torch::empty({n, 1, transition_window_px, transition_window_px});
  std::vector<std::int64_t> primitive;
  std::vector<float> reward;
  float* b = before.data_ptr<float>();
  float* a = after.data_ptr<float>();
  for (std::size_t k = begin; k < end; ++k) {
    const auto i = static_cast<std::size_t>(indices[k]);
    float* bk = b + (k - begin) * window_values;
    float* ak = a + (k - begin) * window_values;
    std::copy_n(pairs.before.begin() + static_cast<std::ptrdiff_t>(i * window_values), window_values, bk);
    std::copy_n(pairs.after.begin() + static_cast<std::ptrdiff_t>(i * window_values), window_values, ak);
    if (augment) {
      const WindowFlip flip = random_flip(static_cast<Primitive>(pairs.primitive[i]), rng);
      flip_window(bk, transition_window_px, flip);
      flip_window(ak, transition_window_px, flip);
    }
    primitive.push_back(pairs.primitive[i]);
    reward.push_back(pairs.reward[i]);
  }
  return {before, after, transition_condition(torch::tensor(primitive), torch::tensor(reward))};
}

torch::Tensor lsgan(const torch::Tensor& scores, double target) {
  return torch::mse_loss(scores, torch::full_like(scores, target));
}

torch::Tensor kl_divergence(const torch::Tensor& mu, const torch::Tensor& logvar) {
  return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean();
}

void set_requires_grad(torch::nn::Module& module, bool value) {
  for (auto& p : module.parameters()) p.set_requires_grad(value);
}

struct Losses {
  double generator = 0.0, discriminator = 0.0, l1 = 0.0, kl = 0.0;
};

std::vector<torch::Tensor> optimizer_parameters(const torch::optim::Optimizer& optimizer) {
  std::vector<torch::Tensor> parameters;
  for (const auto& group : optimizer.param_groups()) {
    for (const auto& p : group.params()) parameters.push_back(p);
  }
  return parameters;
}

// One shard of a global batch (data_parallel.hpp): its pairs and its share of the batch.
struct Shard {
  int index = 0;
  std::int64_t begin = 0, size = 0;  // in the global batch
  double weight = 1.0;               // size / global batch size: the shards' weighted losses sum to the mean
  Batch batch;
};

// A draw for the whole global batch (identical on every rank), of which each shard takes its rows.
struct GlobalDraw {
  torch::Tensor values;  // undefined: nothing drawn
  torch::Tensor of(const Shard& shard) const { return values.narrow(0, shard.begin, shard.size); }
};

// The networks and optimizers of one training run.
struct Trainer {
  TransitionModel model;
  TransitionTrainingConfig config;
  std::unique_ptr<torch::optim::Adam> generator_optimizer;      // G (+ E)
  std::unique_ptr<torch::optim::Adam> discriminator_optimizer;  // D (+ D2)
  ProcessGroup* group = nullptr;
  ShardAssignment shards;

  Trainer(const TransitionModelConfig& model_config, const TransitionTrainingConfig& training, ProcessGroup& process_group)
      : model(model_config), config(training), group(&process_group), shards(process_group.shards(training.micro_batches)) {
    std::vector<torch::Tensor> generator_parameters = model->generator->parameters();
    if (model->encoder) {
      for (auto& p : model->encoder->parameters()) generator_parameters.push_back(p);
    }
    generator_optimizer = std::make_unique<torch::optim::Adam>(
        generator_parameters,
        torch::optim::AdamOptions(config.generator_learning_rate).betas({config.adam_beta1, 0.999}));
    if (model->discriminator) {
      std::vector<torch::Tensor> d = model->discriminator->parameters();
      if (model->discriminator_random) {
        for (auto& p : model->discriminator_random->parameters()) d.push_back(p);
      }
      discriminator_optimizer = std::make_unique<torch::optim::Adam>(
          d, torch::optim::AdamOptions(config.discriminator_learning_rate).betas({config.adam_beta1, 0.999}));
    }
  }

  // Gaussian noise on the discriminators' window inputs, for the whole batch.
  GlobalDraw window_noise(std::int64_t batch_size) const {
    if (config.discriminator_noise_std <= 0) return {};
    return {torch::randn({batch_size, 1, transition_window_px, transition_window_px})};
  }
  torch::Tensor noisy(const torch::Tensor& x, const GlobalDraw& noise, const Shard& shard) const {
    return noise.values.defined() ? x + config.discriminator_noise_std * noise.of(shard) : x;
  }

  // Sums the gradients over the ranks and steps.
  void step_optimizer(torch::optim::Adam& optimizer) {
    if (group->world_size() > 1) data_parallel::allreduce_gradients(*group, optimizer_parameters(optimizer));
    optimizer.step();
  }

  // This process's shards of the batch.
  std::vector<Shard> local_shards(const Batch& batch) const {
    const auto n = static_cast<std::size_t>(batch.before.size(0));
    std::vector<Shard> out;
    for (int s = shards.first; s < shards.first + shards.count; ++s) {
      const ShardRange range = shard_range(n, shards.shards, s);
      Shard shard;
      shard.index = s;
      shard.begin = static_cast<std::int64_t>(range.begin);
      shard.size = static_cast<std::int64_t>(range.size());
      shard.weight = static_cast<double>(range.size()) / static_cast<double>(n);
      shard.batch = shards.shards == 1 ? batch
                                        : Batch{batch.before.narrow(0, shard.begin, shard.size),
                                                batch.after.narrow(0, shard.begin, shard.size),
                                                batch.condition.narrow(0, shard.begin, shard.size)};
      out.push_back(std::move(shard));
    }
    return out;
  }

  // One optimizer step of D (and D2), then of G (and E), on a global batch. Each process computes its
  // shards; every random draw outside the networks is made for the whole batch, in the order in which
  // the single-process code drew them before sharding existed (GCC evaluates the operands of `a + b`
  // right to left), so that one shard reproduces earlier runs; draws inside the networks (dropout) are
  // seeded per shard (data_parallel::ShardRandomness). `step_seed` seeds those.
  Losses step(const Batch& batch, std::uint64_t step_seed) {
    model->train();
    Losses out;
    const auto batch_size = batch.before.size(0);
    if (batch_size < shards.shards) return out;  // a last batch too small to give every shard a pair is dropped
    std::vector<Shard> mine = local_shards(batch);
    const TransitionModelConfig& c = model->config();
    // The networks' forward passes, with per-shard dropout when there are several shards.
    const auto forward_shards = [&](const auto& forward) {
      std::optional<data_parallel::ShardRandomness> randomness;
      if (shards.shards > 1) randomness.emplace(step_seed);
      for (Shard& shard : mine) {
        if (randomness) randomness->seed_shard(shard.index);
        forward(shard);
      }
    };
    switch (c.architecture) {
      case TransitionArchitecture::bicycle: {
        struct Forward {
          torch::Tensor mu, logvar, z_random, fake, fake_random;
        };
        std::vector<Forward> forwards;
        const GlobalDraw encoding_noise{torch::randn({batch_size, c.latent_size})};
        const GlobalDraw z_random{torch::randn({batch_size, c.latent_size})};
        forward_shards([&](const Shard& shard) {
          Forward f;
          std::tie(f.mu, f.logvar) = model->encoder->forward(shard.batch.after);
          const torch::Tensor z_encoded = f.mu + encoding_noise.of(shard) * (0.5 * f.logvar).exp();
          f.z_random = z_random.of(shard);
          f.fake = model->generate(shard.batch.before, shard.batch.condition, z_encoded);
          f.fake_random = model->generate(shard.batch.before, shard.batch.condition, f.z_random);
          forwards.push_back(std::move(f));
        });

        // D real vs G(z_encoded), D2 real vs G(z_random); fakes detached.
        auto& d = model->discriminator;
        auto& d2 = model->discriminator_random;
        const GlobalDraw fake_noise = window_noise(batch_size), real_noise = window_noise(batch_size);
        const GlobalDraw fake_random_noise = window_noise(batch_size), real_noise_2 = window_noise(batch_size);
        discriminator_optimizer->zero_grad();
        for (std::size_t k = 0; k < mine.size(); ++k) {
          const Shard& s = mine[k];
          const Batch& b = s.batch;
          const Forward& f = forwards[k];
          torch::Tensor loss = lsgan(d->forward(noisy(b.after, real_noise, s), b.before, b.condition), config.real_label) +
                               lsgan(d->forward(noisy(f.fake.detach(), fake_noise, s), b.before, b.condition), 0.0);
          loss = loss + lsgan(d2->forward(noisy(b.after, real_noise_2, s), b.before, b.condition), config.real_label) +
                 lsgan(d2->forward(noisy(f.fake_random.detach(), fake_random_noise, s), b.before, b.condition), 0.0);
          (loss * s.weight).backward();
          out.discriminator += s.weight * loss.item<double>();
        }
        step_optimizer(*discriminator_optimizer);

        set_requires_grad(*d, false);
        set_requires_grad(*d2, false);
        const GlobalDraw fake_random_noise_g = window_noise(batch_size), fake_noise_g = window_noise(batch_size);
        generator_optimizer->zero_grad();
        for (std::size_t k = 0; k < mine.size(); ++k) {
          const Shard& s = mine[k];
          const Batch& b = s.batch;
          const Forward& f = forwards[k];
          const torch::Tensor l1 = torch::l1_loss(f.fake, b.after);
          const torch::Tensor kl = kl_divergence(f.mu, f.logvar);
          const torch::Tensor gan = lsgan(d->forward(noisy(f.fake, fake_noise_g, s), b.before, b.condition), 1.0) +
                                    lsgan(d2->forward(noisy(f.fake_random, fake_random_noise_g, s), b.before, b.condition), 1.0);
          const torch::Tensor loss = gan + config.l1_weight * l1 + config.kl_weight * kl +
                                     config.random_l1_weight * torch::l1_loss(f.fake_random, b.after);
          (loss * s.weight).backward({}, /*retain_graph=*/true);
          // The latent regression trains G only (E is frozen for it), as the reference implementation.
          set_requires_grad(*model->encoder, false);
          const torch::Tensor latent =
              config.latent_weight * torch::l1_loss(model->encoder->forward(f.fake_random).first, f.z_random);
          (latent * s.weight).backward();
          set_requires_grad(*model->encoder, true);
          out.generator += s.weight * loss.item<double>() + s.weight * latent.item<double>();
          out.l1 += s.weight * l1.item<double>();
          out.kl += s.weight * kl.item<double>();
        }
        step_optimizer(*generator_optimizer);
        set_requires_grad(*d, true);
        set_requires_grad(*d2, true);
        break;
      }
      case TransitionArchitecture::pix2pix: {
        std::vector<torch::Tensor> fakes;
        forward_shards([&](const Shard& shard) {
          fakes.push_back(model->generate(shard.batch.before, shard.batch.condition, {}));
        });
        auto& d = model->discriminator;
        const GlobalDraw fake_noise = window_noise(batch_size), real_noise = window_noise(batch_size);
        discriminator_optimizer->zero_grad();
        for (std::size_t k = 0; k < mine.size(); ++k) {
          const Shard& s = mine[k];
          const Batch& b = s.batch;
          const torch::Tensor loss = lsgan(d->forward(noisy(b.after, real_noise, s), b.before, b.condition), config.real_label) +
                                     lsgan(d->forward(noisy(fakes[k].detach(), fake_noise, s), b.before, b.condition), 0.0);
          (loss * s.weight).backward();
          out.discriminator += s.weight * loss.item<double>();
        }
        step_optimizer(*discriminator_optimizer);

        set_requires_grad(*d, false);
        const GlobalDraw fake_noise_g = window_noise(batch_size);
        generator_optimizer->zero_grad();
        for (std::size_t k = 0; k < mine.size(); ++k) {
          const Shard& s = mine[k];
          const Batch& b = s.batch;
          const torch::Tensor l1 = torch::l1_loss(fakes[k], b.after);
          const torch::Tensor loss =
              lsgan(d->forward(noisy(fakes[k], fake_noise_g, s), b.before, b.condition), 1.0) + config.l1_weight * l1;
          (loss * s.weight).backward();
          out.generator += s.weight * loss.item<double>();
          out.l1 += s.weight * l1.item<double>();
        }
        step_optimizer(*generator_optimizer);
        set_requires_grad(*d, true);
        break;
      }
      case TransitionArchitecture::vae: {
        const GlobalDraw encoding_noise{torch::randn({batch_size, c.latent_size})};
        generator_optimizer->zero_grad();
        forward_shards([&](const Shard& s) {
          const Batch& b = s.batch;
          const auto [mu, logvar] = model->encoder->forward(b.after);
          const torch::Tensor z = mu + encoding_noise.of(s) * (0.5 * logvar).exp();
          const torch::Tensor l1 = torch::l1_loss(model->generate(b.before, b.condition, z), b.after);
          const torch::Tensor kl = kl_divergence(mu, logvar);
          const torch::Tensor loss = config.l1_weight * l1 + config.kl_weight * kl;
          (loss * s.weight).backward();
          out.generator += s.weight * loss.item<double>();
          out.l1 += s.weight * l1.item<double>();
          out.kl += s.weight * kl.item<double>();
        });
        step_optimizer(*generator_optimizer);
        break;
      }
    }
    if (group->world_size() > 1) {
      std::vector<double> sums{out.generator, out.discriminator, out.l1, out.kl};
      group->allreduce_sum(sums);
      out = {sums[0], sums[1], sums[2], sums[3]};
    }
    return out;
  }
};

// Where a run stands; stored in the checkpoint.
struct Position {
  int epoch = 1;             // the epoch in progress (from 1)
  int step_in_epoch = 0;     // steps of it already done
  long long step = 0;        // all steps done
  double generator_sum = 0.0, discriminator_sum = 0.0, l1_sum = 0.0, kl_sum = 0.0;  // this epoch so far
  std::vector<TransitionEpochReport> epochs;
};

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

void TransitionTrainingConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json TransitionTrainingConfig::to_json() const { return schema().to_json(*this); }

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
