// The transition model's networks: shapes, conditioning, the latent, save/load and refusals.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <random>
#include <stdexcept>

#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/transition_model.hpp"

namespace pickahead {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("pickahead_transition_" + name + "_" + std::to_string(::getpid()))).string();
}

// A window of floor with a raised square in the middle, [1, 1, 64, 64] in [-1, 1].
torch::Tensor object_window() {
  torch::Tensor w = torch::full({1, 1, 64, 64}, -0.4f);
  w.index_put_({0, 0, torch::indexing::Slice(24, 40), torch::indexing::Slice(24, 40)}, 0.2f);
  return w;
}

// The generator's up levels: the phase form equals ConvTranspose2d, values and weight gradients, for
// random widths, sizes and weights (fixed seed).
TEST(TransitionModel, UpsampleByPhasesEqualsTransposedConvolution) {
  torch::manual_seed(7);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> channels(1, 24);
  std::uniform_int_distribution<int> side(1, 20);
  for (int trial = 0; trial < 20; ++trial) {
    const int in = channels(rng);
    const int out = channels(rng);
    const int h = side(rng);
    const int w = side(rng);
    torch::nn::ConvTranspose2d up(torch::nn::ConvTranspose2dOptions(in, out, 4).stride(2).padding(1));
    const auto x = torch::randn({2, in, h, w});
    const auto expected = up->forward(x);
    const auto found = upsample_by_phases(phase_kernel(*up), x);
    ASSERT_EQ(found.sizes(), expected.sizes()) << "in " << in << " out " << out << " size " << h << " x " << w;
    EXPECT_LT((found - expected).abs().max().item<float>(), 1e-5f) << "in " << in << " out " << out;

    const auto probe = torch::randn_like(expected);
    const auto expected_grad = torch::autograd::grad({(up->forward(x) * probe).sum()}, {up->weight, up->bias});
    const auto found_grad = torch::autograd::grad({(upsample_by_phases(phase_kernel(*up), x) * probe).sum()}, {up->weight, up->bias});
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_LT((found_grad[i] - expected_grad[i]).abs().max().item<float>(), 1e-4f) << "parameter " << i;
    }
  }
  torch::nn::ConvTranspose2d other(torch::nn::ConvTranspose2dOptions(2, 2, 3).stride(2).padding(1));
  EXPECT_THROW(phase_kernel(*other), c10::Error);
}

// Inference reuses the phase kernels; an optimizer step or a load must not leave them stale.
TEST(TransitionModel, InferenceFollowsWeightUpdates) {
  torch::manual_seed(3);
  TransitionModel model(TransitionModelConfig::tiny(TransitionArchitecture::bicycle));
  const auto before = torch::rand({2, 1, 64, 64}) * 2 - 1;
  const auto condition = torch::cat({transition_condition(torch::tensor({1, 4}), torch::tensor({1.0f, 0.0f})),
                                     torch::randn({2, model->config().latent_size})},
                                    1);
  const auto with_grad = [&] { return model->generator->forward(before, condition).detach(); };
  const auto without_grad = [&] {
    torch::NoGradGuard no_grad;
    return model->generator->forward(before, condition);
  };
  EXPECT_TRUE(torch::allclose(without_grad(), with_grad(), 1e-5, 1e-5));
  torch::optim::Adam optimizer(model->generator->parameters(), torch::optim::AdamOptions(0.1));
  (model->generator->forward(before, condition) - 0.5).abs().mean().backward();
  optimizer.step();
  const auto updated = with_grad();
  EXPECT_TRUE(torch::allclose(without_grad(), updated, 1e-5, 1e-5));
  {
    torch::NoGradGuard no_grad;
    for (auto& p : model->generator->parameters()) p.mul_(0.5);
  }
  EXPECT_FALSE(torch::allclose(without_grad(), updated, 1e-3, 1e-3));
  EXPECT_TRUE(torch::allclose(without_grad(), with_grad(), 1e-5, 1e-5));
}

TEST(TransitionModel, ShapesOfEveryNetwork) {
  for (const auto architecture : {TransitionArchitecture::bicycle, TransitionArchitecture::pix2pix, TransitionArchitecture::vae}) {
    for (const int levels : {4, 6}) {
      TransitionModelConfig config = TransitionModelConfig::tiny(architecture);
      config.generator_levels = levels;
      TransitionModel model(config);
      const auto before = torch::rand({3, 1, 64, 64}) * 2 - 1;
      const auto condition = transition_condition(torch::tensor({0, 4, 5}), torch::tensor({1.0f, 0.0f, 0.5f}));
      ASSERT_EQ(condition.sizes(), (std::vector<int64_t>{3, 7}));
      const auto z = config.uses_latent() ? torch::randn({3, config.latent_size}) : torch::Tensor();
      const auto out = model->generate(before, condition, z);
      EXPECT_EQ(out.sizes(), (std::vector<int64_t>{3, 1, 64, 64}));
      EXPECT_LE(out.abs().max().item<float>(), 1.0f);
      if (model->encoder) {
        const auto [mu, logvar] = model->encoder->forward(before);
        EXPECT_EQ(mu.sizes(), (std::vector<int64_t>{3, config.latent_size}));
        EXPECT_EQ(logvar.sizes(), mu.sizes());
      }
      if (model->discriminator) {
        EXPECT_EQ(model->discriminator->forward(out, before, condition).sizes(), (std::vector<int64_t>{3, 1, 14, 14}));
      }
      EXPECT_EQ(static_cast<bool>(model->discriminator_random), architecture == TransitionArchitecture::bicycle);
      EXPECT_THROW(model->generate(before, condition, config.uses_latent() ? torch::Tensor() : torch::randn({3, 4})),
                   std::invalid_argument);
    }
  }
}

TEST(TransitionModel, PrimitiveRewardAndLatentChangeTheOutput) {
  torch::manual_seed(1);
  TransitionModel model(TransitionModelConfig::tiny(TransitionArchitecture::bicycle));
  model->eval();
  torch::NoGradGuard no_grad;
  const auto before = object_window();
  const auto z = torch::zeros({1, 4});
  const auto out = [&](int primitive, float reward, const torch::Tensor& latent) {
    return model->generate(before, transition_condition(torch::tensor({primitive}), torch::tensor({reward})), latent);
  };
  const auto base = out(1, 1.0f, z);
  EXPECT_GT((out(4, 1.0f, z) - base).abs().max().item<float>(), 1e-4) << "primitive ignored";
  EXPECT_GT((out(1, 0.0f, z) - base).abs().max().item<float>(), 1e-4) << "reward ignored";
  EXPECT_GT((out(1, 1.0f, torch::randn({1, 4})) - base).abs().max().item<float>(), 1e-4) << "z ignored";
  EXPECT_LT((out(1, 1.0f, z) - base).abs().max().item<float>(), 1e-7) << "eval mode is deterministic";
}

TEST(TransitionModel, Pix2PixSamplesOnlyWithDropoutKept) {
  torch::manual_seed(2);
  TransitionModel model(TransitionModelConfig::tiny(TransitionArchitecture::pix2pix));
  model->eval();
  torch::NoGradGuard no_grad;
  const auto condition = transition_condition(torch::tensor({0}), torch::tensor({1.0f}));
  const auto a = model->generate(object_window(), condition, {});
  EXPECT_LT((model->generate(object_window(), condition, {}) - a).abs().max().item<float>(), 1e-7);
  EXPECT_GT((model->generate(object_window(), condition, {}, /*keep_dropout=*/true) - a).abs().max().item<float>(), 1e-4);
}

TEST(TransitionModel, SaveLoadRoundTripAndRefusals) {
  const std::string path = temp_path("model.pt");
  const auto handle = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::vae), 3);
  TransitionMetadata metadata;
  metadata.dataset_id = "unit test";
  handle.save(path, metadata);
  const auto loaded = TransitionModelHandle::load(path);
  EXPECT_EQ(loaded.config(), handle.config());
  EXPECT_EQ(loaded.metadata().dataset_id, "unit test");
  EXPECT_FALSE(loaded.metadata().created_at.empty());
  TransitionBatch batch;
  batch.before.assign(2 * 64 * 64, -0.3f);
  batch.primitive = {0, 5};
  batch.reward = {1.0f, 0.0f};
  batch.z.assign(2 * 4, 0.5f);
  EXPECT_EQ(loaded.generate(batch), handle.generate(batch));
  batch.z.pop_back();
  EXPECT_THROW(handle.generate(batch), std::invalid_argument);

  // Another architecture, a manipulation model, a missing file: refused with the reason.
  try {
    TransitionModelHandle::load(path, TransitionArchitecture::bicycle);
    FAIL() << "a vae file loaded as bicycle";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a vae transition model, expected bicycle"), std::string::npos) << e.what();
  }
  TransitionModel bicycle(TransitionModelConfig::tiny(TransitionArchitecture::bicycle));
  try {
    load_transition_model_into(bicycle, path);
    FAIL() << "loaded into another architecture";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("architecture: expected \"bicycle\", found \"vae\""), std::string::npos) << e.what();
  }
  const std::string manipulation = temp_path("manipulation.pt");
  ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1).save(manipulation, {});
  try {
    TransitionModelHandle::load(manipulation);
    FAIL() << "a manipulation model loaded as a transition model";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a transition model"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TransitionModelHandle::load(temp_path("missing.pt")), std::runtime_error);
  std::filesystem::remove(path);
  std::filesystem::remove(manipulation);
}

TEST(TransitionModelHandle, AnEmptyHandleIsALogicErrorNotACrash) {
  const TransitionModelHandle empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_THROW(empty.config(), std::logic_error);
  EXPECT_THROW(empty.metadata(), std::logic_error);
  EXPECT_THROW(empty.generate({}), std::logic_error);
}

TEST(TransitionModelConfig, JsonRoundTripAndErrorsNameTheField) {
  const auto config = TransitionModelConfig::tiny(TransitionArchitecture::pix2pix);
  EXPECT_EQ(TransitionModelConfig::from_json(config.to_json()), config);
  EXPECT_EQ(TransitionModelConfig::from_json({{"architecture", "pix2pix"}}).dropout, 0.5);
  const auto message = [](const nlohmann::json& json) {
    try {
      TransitionModelConfig::from_json(json);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"generator_levels", 7}}).find("transition_model.generator_levels"), std::string::npos);
  EXPECT_NE(message({{"architecture", "gan"}}).find("bicycle, pix2pix or vae"), std::string::npos);
  EXPECT_NE(message({{"genrator_width", 8}}).find("genrator_width"), std::string::npos);
  EXPECT_NE(message({{"architecture", "pix2pix"}, {"dropout", 0.0}}).find("dropout"), std::string::npos);
}

TEST(TransitionValues, DepthRoundTripAndNoMeasurement) {
  EXPECT_FLOAT_EQ(transition_value(0.41f, 0.22, 0.41), -1.0f);
  EXPECT_FLOAT_EQ(transition_value(0.22f, 0.22, 0.41), 1.0f);
  EXPECT_FLOAT_EQ(transition_value(0.0f, 0.22, 0.41), -1.0f);
  EXPECT_NEAR(depth_of_transition_value(transition_value(0.35f, 0.22, 0.41), 0.22, 0.41), 0.35f, 1e-6);
  EXPECT_EQ(depth_of_transition_value(-0.99f, 0.22, 0.41), 0.0f);
}

}  // namespace
}  // namespace pickahead
