// Uncertainty of the reward maps (eq. 6, 8): the exact method against an independent finite-difference
// reference of eq. 6, and every fast method against the brute force per window.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <utility>

#include "pickahead/rewards/reward_uncertainty.hpp"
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

// ---- eq. 6 from first principles ----
// The brute force above shares the crop, the variance resampling and the gradient helper with the exact
// path, so it checks the batching only. This reference shares none of them: the image has M's own pixel
// density (320 px/m) and the maps turn by a quarter turn either way or not at all, so every cell's
// window is a permutation of image pixels, cropped here by the convention documented in
// orthographic_image.hpp and reward_maps.hpp. The gradient of the cell's own reward with respect to each
// pixel's depth comes from finite differences of M (a double-precision copy, eval mode), and
// sigma_a^2 = sum over the pixels of (d psi / d depth)^2 Sigma^2 (paper eq. 6).

constexpr double eq6_density_px_per_m = 320.0;
constexpr int eq6_image_px = 48;  // 0.15 m: the windows of 5 x 5 cells around the centre fit inside

// An image without symmetry about its centre (a ramp, two boxes of different heights) and a variance
// that grows along both axes over part of it: a window turned the wrong way sees other depths and
// other variances.
OrthographicImage eq6_image() {
  OrthographicImage image(eq6_image_px, eq6_image_px, eq6_density_px_per_m, 0.22, 0.41);
  for (int v = 0; v < eq6_image_px; ++v) {
    for (int u = 0; u < eq6_image_px; ++u) {
      float depth = 0.36f - 0.0004f * static_cast<float>(u) - 0.0002f * static_cast<float>(v);
      if (u >= 8 && u < 20 && v >= 26 && v < 36) depth = 0.31f;
      if (u >= 28 && u < 34 && v >= 6 && v < 22) depth = 0.33f;
      image.at(u, v) = depth;
    }
  }
  return image;
}

std::vector<float> eq6_variance() {
  std::vector<float> variance(eq6_image_px * eq6_image_px, 0.0f);
  constexpr float sigma_m = 0.004f;
  for (int v = 8; v < 26; ++v) {
    for (int u = 18; u < 38; ++u) {
      variance[static_cast<std::size_t>(v * eq6_image_px + u)] =
          sigma_m * sigma_m * (0.2f + static_cast<float>(u) / 16.0f + static_cast<float>(v * v) / 300.0f);
    }
  }
  return variance;
}

// Image pixel (u, v) of window pixel (column i, row j) of the cell's window, by the documented
// conventions: window-frame offset dx = (i + 0.5 - 16) / rho, dy likewise, at image-plane point
// centre + (dx cos a + dy sin a, -dx sin a + dy cos a); pixel centres at (u + 0.5 - W / 2) / rho.
std::pair<int, int> eq6_source_pixel(const ImagePoint& centre, double a, int i, int j) {
  const double dx = (i + 0.5 - 0.5 * manipulation_window_px) / eq6_density_px_per_m;
  const double dy = (j + 0.5 - 0.5 * manipulation_window_px) / eq6_density_px_per_m;
  const double x = centre.x + dx * std::cos(a) + dy * std::sin(a);
  const double y = centre.y - dx * std::sin(a) + dy * std::cos(a);
  const double u = x * eq6_density_px_per_m + 0.5 * eq6_image_px - 0.5;
  const double v = y * eq6_density_px_per_m + 0.5 * eq6_image_px - 0.5;
  EXPECT_NEAR(u, std::round(u), 1e-6) << "the window's pixels should lie on the image's";
  EXPECT_NEAR(v, std::round(v), 1e-6);
  return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
}

// sigma_a^2 of one cell by forward differences in one batch: row 0 the window itself, then one row per
// window pixel that has variance (the others add nothing to the sum). `turn` = -1 crops the window
// turned the wrong way (the test's check that it can tell).
double eq6_reference(ManipulationModel& model64, const ManipulationModelConfig& config, const OrthographicImage& image,
                     const std::vector<float>& variance, const RewardMapConfig& maps, const MapIndex& cell,
                     double turn = 1.0) {
  const std::vector<double> angles = reward_map_angles(maps);
  const double a = turn * angles[static_cast<std::size_t>(cell.rotation)];
  const int cells = static_cast<int>(std::lround(maps.region_side_m * eq6_density_px_per_m / 2.0)) + 1;
  const double spacing_m = 2.0 / eq6_density_px_per_m;  // stride 2 of M at its own density
  const double dx = (cell.u - 0.5 * (cells - 1)) * spacing_m;
  const double dy = (cell.v - 0.5 * (cells - 1)) * spacing_m;
  const ImagePoint centre{dx * std::cos(a) + dy * std::sin(a), -dx * std::sin(a) + dy * std::cos(a)};

  const double range_m = config.depth_max_m - config.depth_min_m;
  torch::Tensor window = torch::empty({1, 1, manipulation_window_px, manipulation_window_px}, torch::kDouble);
  auto values = window.accessor<double, 4>();
  std::vector<std::pair<int, int>> uncertain;  // window pixels (i, j) with variance
  std::vector<double> pixel_variance;
  for (int j = 0; j < manipulation_window_px; ++j) {
    for (int i = 0; i < manipulation_window_px; ++i) {
      const auto [u, v] = eq6_source_pixel(centre, a, i, j);
      values[0][0][j][i] = (config.depth_max_m - image.at(u, v)) / range_m;
      const float sigma2 = variance[static_cast<std::size_t>(v * eq6_image_px + u)];
      if (sigma2 > 0.0f) {
        uncertain.emplace_back(i, j);
        pixel_variance.push_back(sigma2);
      }
    }
  }
  // In normalised input units. M is piecewise linear up to the sigmoid, so in double precision a step
  // this small is exact to about 1e-6 relative (unless it crosses a kink of a LeakyReLU: rare).
  constexpr double step = 1e-6;
  const auto m = static_cast<int64_t>(uncertain.size());
  torch::Tensor batch = window.repeat({1 + m, 1, 1, 1});
  auto perturbed = batch.accessor<double, 4>();
  for (int64_t k = 0; k < m; ++k) {
    const auto [i, j] = uncertain[static_cast<std::size_t>(k)];
    perturbed[1 + k][0][j][i] += step;
  }
  torch::NoGradGuard no_grad;
  const torch::Tensor rewards =
      torch::sigmoid(model64->forward(batch).reward_logits.select(1, index_of(cell.primitive)).flatten());
  const auto r = rewards.accessor<double, 1>();
  double sigma2 = 0.0;
  for (int64_t k = 0; k < m; ++k) {
    // d psi / d depth = d psi / d x * d x / d depth, with x = (d_max - depth) / range.
    const double gradient = (r[1 + k] - r[0]) / step * (-1.0 / range_m);
    sigma2 += gradient * gradient * pixel_variance[static_cast<std::size_t>(k)];
  }
  return sigma2;
}

TEST(RewardUncertainty, ExactEqualsFiniteDifferencesOfEquation6) {
  const OrthographicImage image = eq6_image();
  const std::vector<float> variance = eq6_variance();
  const ManipulationModelHandle model = tiny_model();
  RewardMapConfig maps;
  maps.rotations = 3;
  maps.max_angle_rad = std::numbers::pi / 2;  // -pi/2, 0, pi/2
  maps.region_side_m = 0.025;                 // 5 x 5 cells
  const RewardMapGeometry g = reward_map_geometry(image, model.config(), maps);
  ASSERT_EQ(g.rows, 5);
  ASSERT_DOUBLE_EQ(g.pixel_density, eq6_density_px_per_m);

  const ManipulationModelHandle copy = model.clone();
  ManipulationModel& model64 = torch_module(copy);
  model64->to(torch::kDouble);
  model64->eval();

  const std::vector<MapIndex> cells = {{0, Primitive::grasp_025, 1, 3}, {1, Primitive::shift_y, 0, 4},
                                       {2, Primitive::grasp_070, 3, 1}, {2, Primitive::shift_x, 4, 4}};
  const std::vector<float> exact = reward_variance_exact(model, image, variance, maps, cells);
  ASSERT_EQ(exact.size(), cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const MapIndex& c = cells[k];
    const double reference = eq6_reference(model64, model.config(), image, variance, maps, c);
    ASSERT_GT(reference, 0.0) << "cell " << k << ": its window should see variance";
    EXPECT_NEAR(exact[k], reference, 1e-3 * reference) << "cell " << k << " (rotation " << c.rotation << ")";
    if (k % 2 == 0) {  // rotations -pi/2 and pi/2
      // The reference tells the turn of the crop: a window turned the wrong way gives another value.
      const double wrong_turn = eq6_reference(model64, model.config(), image, variance, maps, c, -1.0);
      EXPECT_GT(std::abs(wrong_turn - reference), 0.05 * reference) << "cell " << k;
    }
  }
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

namespace pickahead {
namespace {

// Eq. 8 as written, per cell from scratch: crop, one forward and one backward of the cell's own reward,
// then (sum |g| Sigma)^2 over the canvas pixels of its window.
std::vector<double> literal_brute_force(const Scene& scene, const std::vector<MapIndex>& cells) {
  ManipulationModel& module = torch_module(scene.model);
  module->eval();
  std::vector<double> result;
  for (const MapIndex& c : cells) {
    const WindowPose pose = scene.geometry.window_pose(c.rotation, c.v, c.u);
    std::vector<float> depth = crop_window(scene.image, pose, scene.geometry.window_side_m, manipulation_window_px,
                                           static_cast<float>(scene.config.outside_depth_m));
    normalize_depths(depth, module->config());
    const std::vector<float> variance = input_variance_window(scene.image, scene.variance, pose,
                                                              scene.geometry.window_side_m, manipulation_window_px,
                                                              module->config());
    const torch::Tensor x =
        torch::tensor(depth).view({1, 1, manipulation_window_px, manipulation_window_px}).requires_grad_(true);
    const torch::Tensor reward = torch::sigmoid(module->forward(x).reward_logits.flatten()[index_of(c.primitive)]);
    const torch::Tensor gradient = torch::autograd::grad({reward}, {x})[0].flatten();
    const auto g = gradient.accessor<float, 1>();
    double sum = 0.0;
    for (std::size_t k = 0; k < variance.size(); ++k) sum += std::abs(g[static_cast<int64_t>(k)]) * std::sqrt(double{variance[k]});
    result.push_back(sum * sum);
  }
  return result;
}

TEST(RewardUncertainty, LiteralEquation8EqualsBruteForceAndBoundsEquation6) {
  const Scene scene;
  // Every fifth cell (the brute force is slow): both with and without variance in their window.
  std::vector<MapIndex> cells;
  std::vector<float> exact;
  for (std::size_t k = 0; k < scene.cells.size(); k += 5) {
    cells.push_back(scene.cells[k]);
    exact.push_back(brute_force(scene)[k]);
  }
  const auto literal =
      reward_variance_literal(scene.model, scene.geometry, scene.image, scene.variance, scene.config, cells);
  const auto reference = literal_brute_force(scene, cells);
  ASSERT_EQ(literal.size(), reference.size());
  const double peak = *std::max_element(reference.begin(), reference.end());
  ASSERT_GT(peak, 0.0);
  double ratio_sum = 0.0;
  int seen = 0;
  for (std::size_t i = 0; i < literal.size(); ++i) {
    EXPECT_NEAR(literal[i], reference[i], 1e-4 * reference[i] + 1e-9 * peak) << "cell " << i;
    if (exact[i] == 0.0f) {
      EXPECT_EQ(literal[i], 0.0f) << "cell " << i;  // the same support as eq. 6
      continue;
    }
    // Cauchy-Schwarz: (sum |g| Sigma)^2 >= sum g^2 Sigma^2, much larger over many pixels.
    EXPECT_GE(literal[i], exact[i] * (1.0f - 1e-5f)) << "cell " << i;
    ratio_sum += literal[i] / exact[i];
    ++seen;
  }
  ASSERT_GT(seen, 0);
  EXPECT_LT(seen, static_cast<int>(cells.size()));  // cells without variance were tested too
  EXPECT_GT(ratio_sum / seen, 2.0) << "literal eq. 8 should exceed eq. 6 over a window of many uncertain pixels";
  std::printf("[ literal ] mean literal / exact over %d cells: %.1f\n", seen, ratio_sum / seen);
}

TEST(RewardUncertainty, ShortcutAtCellsEqualsTheShortcutMaps) {
  const Scene scene;
  const auto maps = reward_variance_shortcut(scene.model, scene.image, scene.variance, scene.config);
  // Every cell, and a few in another order with repeats (grouping by rotation and primitive).
  const auto all = reward_variance_shortcut_at(scene.model, scene.image, scene.variance, scene.config, scene.cells);
  ASSERT_EQ(all.size(), scene.cells.size());
  float peak = 0.0f;
  for (std::size_t i = 0; i < all.size(); ++i) peak = std::max(peak, maps.at(scene.cells[i]));
  ASSERT_GT(peak, 0.0f);
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_NEAR(all[i], maps.at(scene.cells[i]), 1e-5f * maps.at(scene.cells[i]) + 1e-9f * peak) << "cell " << i;
  }
  const std::vector<MapIndex> some = {scene.cells[200], scene.cells[3], scene.cells[200], scene.cells.back()};
  const auto values = reward_variance_shortcut_at(scene.model, scene.image, scene.variance, scene.config, some);
  for (std::size_t i = 0; i < some.size(); ++i) {
    EXPECT_NEAR(values[i], maps.at(some[i]), 1e-5f * maps.at(some[i]) + 1e-9f * peak) << "cell " << i;
  }
  EXPECT_THROW(reward_variance_shortcut_at(scene.model, scene.image, scene.variance, scene.config,
                                           {MapIndex{0, Primitive::grasp_025, scene.geometry.rows, 0}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
