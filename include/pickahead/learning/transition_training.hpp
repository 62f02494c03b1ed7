#pragma once
// Training of the transition model T (paper III-C, IV-A; docs/transition.md) on TransitionPairs, for the three
// architectures:
//   bicycle: per step, E encodes the true after window (z_enc, reparameterised) and z_rand ~ N(0, I) is
//     drawn; D learns real vs G(z_enc), D2 real vs G(z_rand) (LSGAN, smoothed real label, Gaussian noise
//     on the discriminators' window input); then G and E minimise the cVAE-GAN branch (LSGAN +
//     l1_weight L1 + kl_weight KL) and the cLR-GAN branch (LSGAN + random_l1_weight L1), and G alone the
//     latent loss latent_weight |E(G(z_rand)).mu - z_rand| (as the reference BicycleGAN).
//   pix2pix: D real vs G (dropout on); G minimises LSGAN + l1_weight L1.
//   vae: G and E minimise l1_weight L1 + kl_weight KL.
// KL is per sample (summed over the latent dimensions, averaged over the batch); L1 is the mean over
// pixels. Adam (beta1 0.5) with the generator / discriminator learning rates 2e-4 / 5e-5 (docs/transition.md).
//
// Interruptions: a checkpoint (all networks, optimizers, the position in the epoch and the reports so
// far) is written every checkpoint_every_steps steps and at the end of every epoch, atomically; a new run
// with the same output path resumes from it and, being seeded per step, continues exactly as the killed
// run would have.
//
// Data parallel (`parallel`, data_parallel.hpp): every rank passes the same pairs, configs and output;
// rank 0's initial weights are broadcast, each rank computes its shards of every batch and the gradients
// are summed; only rank 0 writes files (checkpoints, grids, the model), and on a restart every rank
// reads rank 0's checkpoint (a shared folder across machines). LibTorch-free header.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/schema_json.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/learning/data_parallel.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead {

struct TransitionTrainingConfig : SchemaJson<TransitionTrainingConfig> {
  int batch_size = 32;
  double generator_learning_rate = 2e-4;      // G and E
  double discriminator_learning_rate = 5e-5;  // D and D2
  double adam_beta1 = 0.5;                    // pix2pix / BicycleGAN
  int epochs = 20;
  int max_steps_per_epoch = 0;                // 0 = a full pass over the training pairs
  double validation_fraction = 0.1;           // of the episodes
  int validation_pairs = 512;                 // at most this many validation pairs evaluated per epoch
  double l1_weight = 60.0;                    // cVAE-GAN branch (and pix2pix, vae)
  double kl_weight = 0.1;
  double random_l1_weight = 0.6;              // cLR-GAN branch
  double latent_weight = 0.1;                 // latent regression, updates G only
  double real_label = 0.9;                    // one-sided label smoothing
  double discriminator_noise_std = 0.05;      // on the window inputs of D (values in [-1, 1])
  bool augment = true;                        // the mirror images of allowed_flips
  int checkpoint_every_steps = 100;
  int grid_examples = 6;                      // validation pairs in the per-epoch picture grid
  int grid_samples = 8;                       // N for the grid's uncertainty column
  double changed_threshold_m = 0.004;         // "changed" pixels of the validation metric
  // Each epoch lists every training pair of these kinds this many times: greedy collections are mostly
  // grasps that succeed, random ones mostly grasps that fail and change nothing; shifts are rare in both.
  int successful_grasp_repeats = 1;           // grasps with reward >= 0.5
  int shift_repeats = 1;
  // Each global batch is computed in world_size x micro_batches shards, this process's one after another
  // (gradients accumulated; random draws made for the whole batch, dropout seeded per shard), so one
  // process with micro_batches = W computes exactly what W ranks compute. 1 = the whole batch at once.
  int micro_batches = 1;
  std::uint64_t seed = 0;

  // Every field with its JSON name and range (the CLI's options check the same ranges).
  static const ConfigSchema<TransitionTrainingConfig>& schema();
};

struct TransitionEpochReport {
  int epoch = 0;                        // from 1
  int steps = 0;
  double generator_loss = 0.0;          // mean over the epoch's steps of G's total loss
  double discriminator_loss = 0.0;      // of D (+ D2), 0 for vae
  double l1 = 0.0;                      // mean L1 (values) of the reconstruction branch
  double kl = 0.0;                      // mean KL per sample, 0 for pix2pix
  double validation_l1_mm_window = 0.0; // most probable prediction vs true after, valid pixels, mm
  double validation_l1_mm_changed = 0.0;
  double validation_l1_mm_unchanged_baseline = 0.0;  // "nothing changes" on the changed pixels, for scale
  double seconds = 0.0;
  nlohmann::json to_json() const;
  static TransitionEpochReport from_json(const nlohmann::json& json);
};

struct TransitionTrainingProgress {
  int epoch = 0;
  int epochs = 0;
  long long step = 0;         // optimizer steps done, over all epochs
  long long total_steps = 0;
  ProgressReading progress;   // of the steps: the rate in this process (not the steps of a resumed run), ETA
  double generator_loss = 0.0;     // running mean in the current epoch
  double discriminator_loss = 0.0;
};

struct TransitionTrainingReport {
  std::vector<TransitionEpochReport> epochs;
  std::size_t train_pairs = 0;
  std::size_t validation_pairs = 0;
  bool resumed = false;
  nlohmann::json to_json() const;
};

struct TransitionTrainingOutput {
  std::string model_path;     // the trained model; its checkpoint is model_path + ".checkpoint"
  std::string grid_directory; // epoch-NNN.png per epoch (created); empty = no grids
  ModelProvenance provenance; // stored in the model's metadata (the report is added to extra)
  // Fine-tuning: a new run (no checkpoint yet) starts from all networks of this model file (G, E and the
  // discriminators) instead of a fresh initialisation, with fresh optimizers. Its config must be the run's.
  std::string init_model_path;
};

// Trains a model of `model_config` (seeded from config.seed, or from output.init_model_path), or resumes
// the checkpoint of output.model_path if there is one (whose configs must match, else std::runtime_error naming the
// differences). Writes the model at the end (eval mode) and returns it. Throws std::invalid_argument
// when there are no training pairs, std::runtime_error when the init model's config differs.
TransitionModelHandle train_transition(const TransitionPairs& pairs, const TransitionModelConfig& model_config,
                                       const TransitionTrainingConfig& config, const TransitionTrainingOutput& output,
                                       TransitionTrainingReport* report = nullptr,
                                       const std::function<void(const TransitionTrainingProgress&)>& on_progress = {},
                                       const std::function<void(const TransitionEpochReport&)>& on_epoch = {},
                                       ProcessGroup* parallel = nullptr);

}  // namespace pickahead
