// Which networks one BicycleGAN training step moves (src/learning/transition_training.cpp; the rules in
// include/pickahead/learning/transition_training.hpp): the discriminator step moves D and D2 only, the
// G/E step G and E only; of the G/E losses the KL reaches E only, the cLR-GAN branch's L1 and the latent
// regression G only (E is held fixed for the latent regression, as in the BicycleGAN paper, section 4),
// the reconstruction L1 both.
//
// Through the public API: train_transition with one step. A network that a run must not move is
// compared bitwise with the freshly initialised one (TransitionModelHandle::create with the training
// seed, which is how train_transition initialises). Which losses reach a network is seen by two runs
// that differ only in that loss's weight: every step is seeded, so a network the loss does not reach
// ends bitwise the same in both.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "learning_test_util.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/torch_runtime.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {
namespace {

constexpr int window_values = transition_window_px * transition_window_px;

// Eight pairs: a floor with a square object at a random place; successful grasps remove it, failed
// grasps and shifts leave it (a shift moves it a little).
TransitionPairs synthetic_pairs() {
  TransitionPairs pairs;
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> corner(8, 40);
  for (int k = 0; k < 8; ++k) {
    std::vector<float> before(window_values, -0.37f), after(window_values, -0.37f);
    const int u0 = corner(rng), v0 = corner(rng);
    const Primitive primitive = k % 4 == 3 ? Primitive::shift_x : Primitive::grasp_050;
    const bool removed = is_grasp(primitive) && k % 2 == 0;
    const int moved = is_grasp(primitive) ? 0 : 4;
    for (int v = v0; v < v0 + 16; ++v) {
      for (int u = u0; u < u0 + 16; ++u) {
        before[static_cast<std::size_t>(v * transition_window_px + u)] = 0.1f;
        if (!removed) after[static_cast<std::size_t>(v * transition_window_px + u + moved)] = 0.1f;
      }
    }
    pairs.append(before, after, primitive, removed ? 1.0 : 0.0, k, k);
  }
  return pairs;
}

TransitionTrainingConfig one_step_config() {
  TransitionTrainingConfig config;
  config.batch_size = 8;
  config.epochs = 1;
  config.max_steps_per_epoch = 1;
  config.validation_fraction = 0.0;
  config.grid_examples = 0;
  config.seed = 5;
  return config;
}

struct NetworkParameters {
  std::vector<torch::Tensor> generator, encoder, discriminator, discriminator_random;
};

std::vector<torch::Tensor> copies(const std::vector<torch::Tensor>& parameters) {
  std::vector<torch::Tensor> result;
  for (const auto& p : parameters) result.push_back(p.detach().clone());
  return result;
}

NetworkParameters parameters_of(const TransitionModelHandle& handle) {
  TransitionModel& model = torch_module(handle);
  return {copies(model->generator->parameters()), copies(model->encoder->parameters()),
          copies(model->discriminator->parameters()), copies(model->discriminator_random->parameters())};
}

// Fraction of the values that differ (bitwise) between two parameter lists of one network.
double changed_fraction(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  EXPECT_EQ(a.size(), b.size());
  double changed = 0.0, total = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    changed += a[i].ne(b[i]).sum().item<double>();
    total += static_cast<double>(a[i].numel());
  }
  return total > 0.0 ? changed / total : 0.0;
}

// Which networks differ between two parameter sets: a moved one in more than `moved_fraction` of its
// values (Adam moves every value with a gradient by about the learning rate; some, e.g. biases before
// an instance normalisation, get none), an unmoved one in none (bitwise).
struct Moved {
  bool generator = false;
  bool encoder = false;
  bool discriminators = false;
};

void expect_moved(const NetworkParameters& a, const NetworkParameters& b, Moved expected, double moved_fraction,
                  const std::string& what) {
  const auto check = [&](const char* network, double fraction, bool moved) {
    if (moved) {
      EXPECT_GT(fraction, moved_fraction) << what << " should move " << network;
    } else {
      EXPECT_EQ(fraction, 0.0) << what << " should not move " << network;
    }
  };
  check("G", changed_fraction(a.generator, b.generator), expected.generator);
  check("E", changed_fraction(a.encoder, b.encoder), expected.encoder);
  check("D", changed_fraction(a.discriminator, b.discriminator), expected.discriminators);
  check("D2", changed_fraction(a.discriminator_random, b.discriminator_random), expected.discriminators);
}

class TransitionUpdates : public ::testing::Test {
 protected:
  TransitionUpdates() : previous_threads_(torch_threads()) {
    configure_torch_threads(1);  // one thread: the same sums in the same order in every run
  }
  ~TransitionUpdates() override { configure_torch_threads(previous_threads_); }

  // The networks after one training step with `config`.
  NetworkParameters after_one_step(const TransitionTrainingConfig& config) {
    const std::string path = (dir_ / ("run-" + std::to_string(runs_++) + ".pt")).string();
    return parameters_of(train_transition(pairs_, model_config_, config, {path, "", {}, ""}));
  }
  NetworkParameters initial(const TransitionTrainingConfig& config) const {
    return parameters_of(TransitionModelHandle::create(model_config_, config.seed));
  }

  const TransitionModelConfig model_config_ = TransitionModelConfig::tiny(TransitionArchitecture::bicycle);
  const TransitionPairs pairs_ = synthetic_pairs();

 private:
  int previous_threads_;
  std::filesystem::path dir_ = fresh_test_dir("transition_updates");
  int runs_ = 0;
};

TEST_F(TransitionUpdates, NoLearningRateMovesNothing) {
  // The baseline of the tests below: train_transition starts from create(config, seed).
  TransitionTrainingConfig config = one_step_config();
  config.generator_learning_rate = 0.0;
  config.discriminator_learning_rate = 0.0;
  expect_moved(initial(config), after_one_step(config), {}, 0.0, "a step without learning rates");
}

TEST_F(TransitionUpdates, DiscriminatorStepMovesOnlyTheDiscriminators) {
  // With G/E's learning rate 0 only the D step can move anything.
  TransitionTrainingConfig config = one_step_config();
  config.generator_learning_rate = 0.0;
  expect_moved(initial(config), after_one_step(config), {.discriminators = true}, 0.5, "the D step");
}

TEST_F(TransitionUpdates, GeneratorStepMovesOnlyTheGeneratorAndTheEncoder) {
  // With D's learning rate 0 only the G/E step can move anything.
  TransitionTrainingConfig config = one_step_config();
  config.discriminator_learning_rate = 0.0;
  expect_moved(initial(config), after_one_step(config), {.generator = true, .encoder = true}, 0.5, "the G/E step");
}

// Each weighted loss of the G/E step, off (0) against strongly on: the networks it reaches end
// differently, the others bitwise the same; D and D2 never (their step comes first and sees none of
// these losses). Adam's first step is about lr * sign(gradient), so a loss shows in the values whose
// gradient sign it flips: a large weight makes those many.
TEST_F(TransitionUpdates, EachLossMovesOnlyTheNetworksItReaches) {
  struct Case {
    const char* name;
    double TransitionTrainingConfig::*weight;
    Moved reaches;
  };
  const std::vector<Case> cases = {
      {"the latent regression |E(G(z_random)).mu - z_random| (E held fixed)", &TransitionTrainingConfig::latent_weight,
       {.generator = true}},
      {"the cLR-GAN L1 |G(z_random) - after|", &TransitionTrainingConfig::random_l1_weight, {.generator = true}},
      {"the cVAE-GAN KL of E(after)", &TransitionTrainingConfig::kl_weight, {.encoder = true}},
      {"the cVAE-GAN L1 |G(z_encoded) - after|", &TransitionTrainingConfig::l1_weight,
       {.generator = true, .encoder = true}},
  };
  for (const Case& c : cases) {
    TransitionTrainingConfig off = one_step_config(), on = one_step_config();
    off.*c.weight = 0.0;
    on.*c.weight = 100.0;
    expect_moved(after_one_step(off), after_one_step(on), c.reaches, 0.1, c.name);
  }
}

}  // namespace
}  // namespace pickahead
