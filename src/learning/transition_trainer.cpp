#include "transition_trainer.hpp"

#include <algorithm>
#include <optional>
#include <tuple>

#include "data_parallel_tensors.hpp"

namespace pickahead::transition_training {

namespace {

torch::Tensor lsgan(const torch::Tensor& scores, double target) {
  return torch::mse_loss(scores, torch::full_like(scores, target));
}

torch::Tensor kl_divergence(const torch::Tensor& mu, const torch::Tensor& logvar) {
  return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean();
}

void set_requires_grad(torch::nn::Module& module, bool value) {
  for (auto& p : module.parameters()) p.set_requires_grad(value);
}

std::vector<torch::Tensor> optimizer_parameters(const torch::optim::Optimizer& optimizer) {
  std::vector<torch::Tensor> parameters;
  for (const auto& group : optimizer.param_groups()) {
    for (const auto& p : group.params()) parameters.push_back(p);
  }
  return parameters;
}

// D's LSGAN loss on a shard: the real window towards the real label, the fake one (detached) towards 0;
// added after `so_far` when it is given, so that D's and D2's terms sum in one order.
template <typename Discriminator>
torch::Tensor discriminator_loss(const Trainer& trainer, Discriminator& d, const Shard& s, const torch::Tensor& fake,
                                 const GlobalDraw& real_noise, const GlobalDraw& fake_noise, torch::Tensor so_far = {}) {
  const Batch& b = s.batch;
  const torch::Tensor real =
      lsgan(d->forward(trainer.noisy(b.after, real_noise, s), b.before, b.condition), trainer.config.real_label);
  const torch::Tensor faked = lsgan(d->forward(trainer.noisy(fake.detach(), fake_noise, s), b.before, b.condition), 0.0);
  return (so_far.defined() ? so_far + real : real) + faked;
}

// G's adversarial term: D should score the fake window as real.
template <typename Discriminator>
torch::Tensor fooling_loss(const Trainer& trainer, Discriminator& d, const Shard& s, const torch::Tensor& fake,
                           const GlobalDraw& noise) {
  return lsgan(d->forward(trainer.noisy(fake, noise, s), s.batch.before, s.batch.condition), 1.0);
}

// One step of D's (and D2's) optimizer: shard k's loss is shard_loss(k), backpropagated with its weight.
template <typename ShardLoss>
void update_discriminators(Trainer& trainer, const std::vector<Shard>& mine, Losses& out, ShardLoss&& shard_loss) {
  trainer.discriminator_optimizer->zero_grad();
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const torch::Tensor loss = shard_loss(k);
    (loss * mine[k].weight).backward();
    out.discriminator += mine[k].weight * loss.item<double>();
  }
  trainer.step_optimizer(*trainer.discriminator_optimizer);
}

}  // namespace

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

Trainer::Trainer(const TransitionModelConfig& model_config, const TransitionTrainingConfig& training, ProcessGroup& process_group)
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

GlobalDraw Trainer::window_noise(std::int64_t batch_size) const {
  if (config.discriminator_noise_std <= 0) return {};
  return {torch::randn({batch_size, 1, transition_window_px, transition_window_px})};
}

torch::Tensor Trainer::noisy(const torch::Tensor& x, const GlobalDraw& noise, const Shard& shard) const {
  return noise.values.defined() ? x + config.discriminator_noise_std * noise.of(shard) : x;
}

void Trainer::step_optimizer(torch::optim::Adam& optimizer) {
  if (group->world_size() > 1) data_parallel::allreduce_gradients(*group, optimizer_parameters(optimizer));
  optimizer.step();
}

std::vector<Shard> Trainer::local_shards(const Batch& batch) const {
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

Losses Trainer::step(const Batch& batch, std::uint64_t step_seed) {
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
      update_discriminators(*this, mine, out, [&](std::size_t k) {
        const torch::Tensor loss = discriminator_loss(*this, d, mine[k], forwards[k].fake, real_noise, fake_noise);
        return discriminator_loss(*this, d2, mine[k], forwards[k].fake_random, real_noise_2, fake_random_noise, loss);
      });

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
        const torch::Tensor gan = fooling_loss(*this, d, s, f.fake, fake_noise_g) +
                                  fooling_loss(*this, d2, s, f.fake_random, fake_random_noise_g);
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
      update_discriminators(*this, mine, out, [&](std::size_t k) {
        return discriminator_loss(*this, d, mine[k], fakes[k], real_noise, fake_noise);
      });

      set_requires_grad(*d, false);
      const GlobalDraw fake_noise_g = window_noise(batch_size);
      generator_optimizer->zero_grad();
      for (std::size_t k = 0; k < mine.size(); ++k) {
        const Shard& s = mine[k];
        const Batch& b = s.batch;
        const torch::Tensor l1 = torch::l1_loss(fakes[k], b.after);
        const torch::Tensor loss = fooling_loss(*this, d, s, fakes[k], fake_noise_g) + config.l1_weight * l1;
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

}  // namespace pickahead::transition_training
