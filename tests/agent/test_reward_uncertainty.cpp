// Uncertainty of the reward maps (eq. 6, 8): every fast method against the brute force per window.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "pickahead/agent/reward_uncertainty.hpp"
#include <torch/torch.h>

#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {
namespace {

// 0.16 m square at 1000 px/m: floor at 0.35 m, two boxes, a ramp, so that gradients vary over the image.
OrthographicImage small_bin_image() {
  OrthographicImage image(160, 160, 1000.0, 0.22, 0.41);
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      float depth = 0.35f - 0.0002f * static_cast<float>(u % 40);
      if (u > 50 && u < 80 && v > 40 && v < 75) depth = 0.31f;
      if (u > 95 && u < 120 && v > 85 && v < 130) depth = 0.29f;
      image.at(u, v) = depth;
    }
  }
  return image;
}

// Variance (m^2) in a patch, by default at the right of the image: some windows see it, some do not.
std::vector<float> patch_variance(const OrthographicImage& image, float sigma_m, int u0 = 110, int u1 = 140,
                                  int v0 = 60, int v1 = 90) {
  std::vector<float> variance(static_cast<std::size_t>(image.width() * image.height()), 0.0f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> factor(0.5f, 1.5f);
  for (int v = v0; v < v1; ++v) {
    for (int u = u0; u < u1; ++u) variance[static_cast<std::size_t>(v * image.width() + u)] = sigma_m * sigma_m * factor(rng);
  }
  return variance;
}

// The tiny network with non-trivial BatchNorm statistics and sharper heads (rewards away from 0.5).
ManipulationModelHandle tiny_model() {
  auto handle = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 7);
  torch::NoGradGuard no_grad;
  for (auto& module : torch_module(handle)->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm2dImpl>()) {
      bn->running_mean.uniform_(-0.1, 0.1);
      bn->running_var.uniform_(0.2, 1.0);
      bn->weight.uniform_(0.8, 1.6);
      bn->bias.uniform_(-0.3, 0.3);
    }
  }
  for (auto& p : torch_module(handle)->named_parameters()) {
    if (p.key().find("head") != std::string::npos) p.value().mul_(4.0);
  }
  return handle;
}

RewardMapConfig small_maps() {
  RewardMapConfig config;
  config.rotations = 2;
  config.region_side_m = 0.04;  // 7 x 7 cells per rotation
  return config;
}

std::vector<MapIndex> all_cells(const RewardMapGeometry& g) {
  std::vector<MapIndex> cells;
  for (int r = 0; r < g.rotations(); ++r) {
    for (int p = 0; p < primitive_count; ++p) {
      for (int v = 0; v < g.rows; ++v) {
        for (int u = 0; u < g.cols; ++u) cells.push_back({r, primitive_from_index(p), v, u});
      }
    }
  }
  return cells;
}

struct Scene {
  OrthographicImage image = small_bin_image();
  std::vector<float> variance = patch_variance(image, 0.01f);
  ManipulationModelHandle model = tiny_model();
  RewardMapConfig config = small_maps();
  RewardMapGeometry geometry = reward_map_geometry(image, model.config(), config);
  std::vector<MapIndex> cells = all_cells(geometry);
};

// The brute force of all cells, computed once (the slowest part of these tests).
const std::vector<float>& brute_force(const Scene& scene) {
  static const std::vector<float> values =
      reward_variance_brute_force(scene.model, scene.image, scene.variance, scene.config, scene.cells);
  return values;
}

TEST(RewardUncertainty, ExactBatchedEqualsBruteForcePerWindow) {
  const Scene scene;
  const auto exact = reward_variance_exact(scene.model, scene.image, scene.variance, scene.config, scene.cells);
  const auto& reference = brute_force(scene);
  ASSERT_EQ(exact.size(), reference.size());
  int zero = 0;
  const float peak = *std::max_element(reference.begin(), reference.end());
  ASSERT_GT(peak, 0.0f);
  for (std::size_t i = 0; i < exact.size(); ++i) {
    EXPECT_NEAR(exact[i], reference[i], 1e-5 * reference[i] + 1e-9 * peak) << "cell " << i;
    zero += reference[i] == 0.0f;
  }
  // The patch is seen by some windows only: both kinds of cells are tested.
  EXPECT_GT(zero, 0);
  EXPECT_LT(zero, static_cast<int>(exact.size()));
  std::printf("[ exact ] %zu cells, %d with zero variance, largest sigma %.4f\n", exact.size(), zero, std::sqrt(peak));
}

TEST(RewardUncertainty, ZeroVarianceIsZeroAndScalingIsLinear) {
  const Scene scene;
  const std::vector<float> none(scene.variance.size(), 0.0f);
  for (const float value : reward_variance_exact(scene.model, scene.image, none, scene.config, scene.cells)) {
    EXPECT_EQ(value, 0.0f);
  }
  for (const float value : reward_variance_estimate(scene.model, scene.image, none, scene.config).variance) {
    EXPECT_EQ(value, 0.0f);
  }
  for (const float value : reward_variance_shortcut(scene.model, scene.image, none, scene.config).variance) {
    EXPECT_EQ(value, 0.0f);
  }
  std::vector<float> scaled = scene.variance;
  for (float& value : scaled) value *= 3.0f;
  const auto base = reward_variance_exact(scene.model, scene.image, scene.variance, scene.config, scene.cells);
  const auto tripled = reward_variance_exact(scene.model, scene.image, scaled, scene.config, scene.cells);
  for (std::size_t i = 0; i < base.size(); ++i) EXPECT_NEAR(tripled[i], 3.0f * base[i], 1e-5 * base[i]);

  std::vector<float> negative = scene.variance;
  negative[3] = -1.0f;
  EXPECT_THROW(reward_variance_exact(scene.model, scene.image, negative, scene.config, scene.cells),
               std::invalid_argument);
  EXPECT_THROW(reward_variance_exact(scene.model, scene.image, std::vector<float>(5, 0.0f), scene.config, scene.cells),
               std::invalid_argument);
  EXPECT_THROW(reward_variance_exact(scene.model, scene.image, scene.variance, scene.config,
                                     {MapIndex{0, Primitive::grasp_025, scene.geometry.rows, 0}}),
               std::invalid_argument);
}

TEST(RewardUncertainty, LowerConfidenceBoundChoiceIsTheExactArgmax) {
  Scene scene;
  // Variance over most of the image, so that it competes with psi among the best cells.
  scene.variance = patch_variance(scene.image, 0.05f, 30, 150, 20, 150);
  const RewardMaps maps = compute_reward_maps(scene.model, scene.image, scene.config);
  const auto sigma2 =
      reward_variance_brute_force(scene.model, scene.image, scene.variance, scene.config, scene.cells);
  // The cells of all_cells are in the maps' layout order.
  int changed = 0;
  for (const double alpha : {0.0, 3.0, 10.0, 30.0, 100.0}) {
    std::size_t expected = 0;
    std::size_t greedy = 0;
    for (std::size_t k = 0; k < sigma2.size(); ++k) {
      const double bound = maps.rewards[k] - alpha * std::sqrt(sigma2[k]);
      const double best = maps.rewards[expected] - alpha * std::sqrt(sigma2[expected]);
      if (bound > best) expected = k;
      if (maps.rewards[k] > maps.rewards[greedy]) greedy = k;
    }
    RewardUncertaintyConfig config;
    config.initial_candidates = 4;
    const auto choice = lower_confidence_bound_choice(maps, scene.model, scene.image, scene.variance, scene.config,
                                                      alpha, config);
    const MapIndex& e = scene.cells[expected];
    EXPECT_EQ(choice.index.rotation, e.rotation) << "alpha " << alpha;
    EXPECT_EQ(choice.index.primitive, e.primitive) << "alpha " << alpha;
    EXPECT_EQ(choice.index.v, e.v) << "alpha " << alpha;
    EXPECT_EQ(choice.index.u, e.u) << "alpha " << alpha;
    EXPECT_NEAR(choice.sigma, std::sqrt(sigma2[expected]), 1e-5 * std::sqrt(sigma2[expected]) + 1e-9);
    EXPECT_FLOAT_EQ(choice.reward, maps.rewards[expected]);
    changed += expected != greedy;
    std::printf("[ lcb ] alpha %5.1f: chose cell %zu (greedy %zu), psi %.4f sigma %.4f, %d of %zu cells evaluated, "
                "%d gradients, %d rounds\n",
                alpha, expected, greedy, choice.reward, choice.sigma, choice.evaluated, sigma2.size(), choice.gradients,
                choice.rounds);
  }
  EXPECT_GT(changed, 0) << "the uncertainty never changed the choice: the test would not test it";
  EXPECT_THROW(lower_confidence_bound_choice(maps, scene.model, scene.image, scene.variance, scene.config, -1.0),
               std::invalid_argument);
}

// J v of the linearised network == the autograd gradient of every output dotted with v.
TEST(RewardUncertainty, JacobianVectorProductEqualsAutograd) {
  auto model = torch_module(tiny_model());
  model->eval();
  torch::manual_seed(3);
  const torch::Tensor x = torch::rand({2, 1, 37, 35});
  const torch::Tensor v = torch::randn({2, 3, 37, 35});
  torch::Tensor logits;
  const torch::Tensor jvp = model->reward_logit_jvp(x, v, &logits);  // [2, 3, 6, 4, 3]
  ASSERT_EQ(jvp.sizes(), (std::vector<int64_t>{2, 3, 6, 4, 3}));
  const torch::Tensor input = x.clone().requires_grad_(true);
  const torch::Tensor reference_logits = model->forward(input).reward_logits;
  EXPECT_LT((logits - reference_logits).abs().max().item<float>(), 1e-4);
  float worst = 0.0f;
  for (int c = 0; c < primitive_count; ++c) {
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 3; ++j) {
        // Batch elements are independent: the sum over the batch gives each element's gradient.
        const torch::Tensor gradient = torch::autograd::grad(
            {reference_logits.select(1, c).select(1, i).select(1, j).sum()}, {input}, {}, true)[0];  // [2, 1, H, W]
        const torch::Tensor expected = (gradient * v).sum({2, 3});                                   // [2, 3]
        const torch::Tensor got = jvp.select(2, c).select(2, i).select(2, j);
        worst = std::max(worst, ((got - expected).abs() / (expected.abs() + 1e-3)).max().item<float>());
      }
    }
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(RewardUncertainty, EstimatorConvergesToExact) {
  const Scene scene;
  const auto& exact = brute_force(scene);
  double norm = 0.0;
  for (const float value : exact) norm += double{value} * value;
  std::vector<double> errors;
  const std::vector<int> probe_counts = {4, 64, 1024};
  for (const int probes : probe_counts) {
    RewardUncertaintyConfig config;
    config.probes = probes;
    const auto estimate = reward_variance_estimate(scene.model, scene.image, scene.variance, scene.config, config);
    ASSERT_EQ(estimate.variance.size(), exact.size());
    double squared_error = 0.0;
    for (std::size_t k = 0; k < exact.size(); ++k) {
      if (exact[k] == 0.0f) {
        EXPECT_EQ(estimate.variance[k], 0.0f);
      }
      squared_error += (double{estimate.variance[k]} - exact[k]) * (double{estimate.variance[k]} - exact[k]);
    }
    errors.push_back(std::sqrt(squared_error / norm));
    std::printf("[ estimate ] S = %4d: relative error %.4f (bound sqrt(2/S) = %.4f), %zu active cells\n", probes,
                errors.back(), std::sqrt(2.0 / probes), estimate.active_cells);
    EXPECT_LT(errors.back(), 2.0 * std::sqrt(2.0 / probes));
  }
  // 1 / sqrt(S): each 16x more probes should cut the error about 4x; loose.
  EXPECT_LT(errors[1], errors[0] / 2.0);
  EXPECT_LT(errors[2], errors[1] / 2.0);
  // Deterministic for a fixed seed.
  const auto a = reward_variance_estimate(scene.model, scene.image, scene.variance, scene.config);
  const auto b = reward_variance_estimate(scene.model, scene.image, scene.variance, scene.config);
  EXPECT_EQ(a.variance, b.variance);
}

// The shortcut squares the gradient of a sum over overlapping windows: cross terms of neighbouring
// windows enter every cell's value, so it is not eq. 6 (why it is only a baseline).
TEST(RewardUncertainty, ShortcutDiffersFromExact) {
  const Scene scene;
  const auto& exact = brute_force(scene);
  const auto shortcut = reward_variance_shortcut(scene.model, scene.image, scene.variance, scene.config);
  ASSERT_EQ(shortcut.variance.size(), exact.size());
  double squared_error = 0.0;
  double norm = 0.0;
  for (std::size_t k = 0; k < exact.size(); ++k) {
    if (exact[k] == 0.0f) {
      EXPECT_EQ(shortcut.variance[k], 0.0f);  // the same support
    }
    squared_error += (double{shortcut.variance[k]} - exact[k]) * (double{shortcut.variance[k]} - exact[k]);
    norm += double{exact[k]} * exact[k];
  }
  const double error = std::sqrt(squared_error / norm);
  std::printf("[ shortcut ] relative error vs exact %.3f\n", error);
  EXPECT_GT(error, 0.1);
}

}  // namespace
}  // namespace pickahead
