// sigma_a^2 of whole reward maps at once: the random-probe estimator and the shortcut over the
// sub-canvases that see Sigma^2.
#include "pickahead/rewards/reward_uncertainty.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>

#include "pickahead/models/manipulation_model.hpp"
#include "reward_uncertainty_common.hpp"

namespace pickahead {

namespace {

using reward_uncertainty::EvalMode;
using reward_uncertainty::VarianceSampler;
using reward_uncertainty::check_cell;

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Sub-canvases of the estimator and the shortcut: per rotation the square block of n x n cells whose
// top-left cell is (v0, u0) and which holds every cell whose window sees variance (cells beyond the map
// are computed and dropped), resampled at the canvas's own sample points.
struct SubCanvases {
  int cells = 0;    // n (0: no window sees variance)
  int size_px = 0;  // 2 (n - 1) + 32
  std::vector<int> v0;
  std::vector<int> u0;
  std::vector<float> inputs;     // [R, P, P] normalised depth
  std::vector<float> variances;  // [R, P, P] normalised-input variance
};

SubCanvases sub_canvases(const OrthographicImage& image, const RewardMapGeometry& g, const VarianceSampler& sampler,
                         const ManipulationModelConfig& model, const RewardMapConfig& config) {
  SubCanvases sub;
  const int rotations = g.rotations();
  sub.v0.assign(static_cast<std::size_t>(rotations), 0);
  sub.u0.assign(static_cast<std::size_t>(rotations), 0);
  if (sampler.empty()) return sub;
  const double rho = g.pixel_density;
  const double half_canvas = 0.5 * g.canvas_px;
  std::vector<int> v1(static_cast<std::size_t>(rotations), -1);
  std::vector<int> u1(static_cast<std::size_t>(rotations), -1);
  // The sampled box's corners in the image plane.
  const std::vector<ImagePoint> corners = {{sampler.box_min().x, sampler.box_min().y}, {sampler.box_min().x, sampler.box_max().y},
                                           {sampler.box_max().x, sampler.box_min().y}, {sampler.box_max().x, sampler.box_max().y}};
  for (int r = 0; r < rotations; ++r) {
    const CellBlock block = cells_seeing_points(g, r, corners);
    const int u_first = block.u_begin, u_last = block.u_end - 1;
    const int v_first = block.v_begin, v_last = block.v_end - 1;
    if (u_first > u_last || v_first > v_last) continue;
    sub.u0[static_cast<std::size_t>(r)] = u_first;
    sub.v0[static_cast<std::size_t>(r)] = v_first;
    u1[static_cast<std::size_t>(r)] = u_last;
    v1[static_cast<std::size_t>(r)] = v_last;
    sub.cells = std::max({sub.cells, u_last - u_first + 1, v_last - v_first + 1});
  }
  if (sub.cells == 0) return sub;
  sub.size_px = manipulation_map_stride_px * (sub.cells - 1) + manipulation_window_px;
  const std::size_t values = static_cast<std::size_t>(sub.size_px) * static_cast<std::size_t>(sub.size_px);
  sub.inputs.assign(values * static_cast<std::size_t>(rotations), 0.0f);
  sub.variances.assign(values * static_cast<std::size_t>(rotations), 0.0f);
  const double side_m = sub.size_px / rho;
  at::parallel_for(0, rotations, 1, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const auto k = static_cast<std::size_t>(r);
      if (u1[k] < 0) continue;  // no window of this rotation sees variance: stays 0
      // Centre of the block in the canvas frame, as an offset from the canvas centre.
      const double dx = (manipulation_map_stride_px * sub.u0[k] + 0.5 * sub.size_px - half_canvas) / rho;
      const double dy = (manipulation_map_stride_px * sub.v0[k] + 0.5 * sub.size_px - half_canvas) / rho;
      const double a = g.angles[k];
      const WindowPose pose{{g.center.x + dx * std::cos(a) + dy * std::sin(a),
                             g.center.y - dx * std::sin(a) + dy * std::cos(a)},
                            a};
      std::vector<float> depth =
          crop_window(image, pose, side_m, sub.size_px, static_cast<float>(config.outside_depth_m));
      normalize_depths(depth, model);
      const std::vector<float> variance = sampler.window(pose, side_m, sub.size_px);
      std::copy(depth.begin(), depth.end(), sub.inputs.begin() + static_cast<std::ptrdiff_t>(k * values));
      std::copy(variance.begin(), variance.end(), sub.variances.begin() + static_cast<std::ptrdiff_t>(k * values));
    }
  });
  return sub;
}

// Writes [R, 6, n, n] block values into the map layout (cells beyond the map dropped); counts active cells.
void scatter_blocks(const torch::Tensor& blocks, const SubCanvases& sub, RewardVarianceMaps& maps) {
  const torch::Tensor values = blocks.contiguous();
  const float* data = values.data_ptr<float>();
  const auto& g = maps.geometry;
  const int n = sub.cells;
  for (int r = 0; r < g.rotations(); ++r) {
    for (int p = 0; p < primitive_count; ++p) {
      for (int bv = 0; bv < n; ++bv) {
        const int v = sub.v0[static_cast<std::size_t>(r)] + bv;
        if (v >= g.rows) break;
        for (int bu = 0; bu < n; ++bu) {
          const int u = sub.u0[static_cast<std::size_t>(r)] + bu;
          if (u >= g.cols) break;
          maps.variance[maps.offset(r, p, v, u)] =
              data[((static_cast<std::size_t>(r) * primitive_count + p) * n + bv) * n + bu];
        }
      }
    }
  }
}

// Cells of the block whose window sees non-zero variance and that lie in the map: [R, 1, n, n] (0 / 1).
torch::Tensor active_cells(const torch::Tensor& variances, const SubCanvases& sub, const RewardMapGeometry& g) {
  const torch::Tensor box = torch::ones({1, 1, manipulation_receptive_field_px, manipulation_receptive_field_px});
  torch::Tensor active = torch::conv2d((variances > 0).to(torch::kFloat), box, {}, {manipulation_map_stride_px, manipulation_map_stride_px}) > 0.5;
  const torch::Tensor cell = torch::arange(sub.cells, torch::kInt);
  const torch::Tensor v0 = torch::tensor(sub.v0, torch::kInt).view({-1, 1, 1, 1});
  const torch::Tensor u0 = torch::tensor(sub.u0, torch::kInt).view({-1, 1, 1, 1});
  const torch::Tensor in_map = (v0 + cell.view({1, 1, -1, 1}) < g.rows) & (u0 + cell.view({1, 1, 1, -1}) < g.cols);
  return (active & in_map).to(torch::kFloat);
}

RewardVarianceMaps empty_maps(const RewardMapGeometry& g) {
  RewardVarianceMaps maps;
  maps.geometry = g;
  maps.variance.assign(static_cast<std::size_t>(g.rotations()) * primitive_count * static_cast<std::size_t>(g.rows) *
                           static_cast<std::size_t>(g.cols),
                       0.0f);
  return maps;
}

}  // namespace

RewardVarianceMaps reward_variance_estimate(const ManipulationModelHandle& model, const OrthographicImage& image,
                                            const std::vector<float>& variance, const RewardMapConfig& map_config,
                                            const RewardUncertaintyConfig& config) {
  if (config.probes < 1) {
    throw std::invalid_argument("reward_variance_estimate: probes must be >= 1, got " + std::to_string(config.probes));
  }
  const auto start = std::chrono::steady_clock::now();
  ManipulationModel& module = torch_module(model);
  RewardVarianceMaps maps = empty_maps(reward_map_geometry(image, module->config(), map_config));
  const auto& g = maps.geometry;
  const VarianceSampler sampler(image, variance, module->config());
  const SubCanvases sub = sub_canvases(image, g, sampler, module->config(), map_config);
  if (sub.cells == 0) {
    maps.timing.total_ms = maps.timing.resample_ms = elapsed_ms(start);
    return maps;
  }
  const int64_t rotations = g.rotations();
  const int64_t probes = config.probes;
  const int64_t p = sub.size_px;
  const std::size_t values = static_cast<std::size_t>(p * p);
  // Directions Sigma ⊙ eps, with random signs only where Sigma > 0.
  std::vector<float> directions(static_cast<std::size_t>(rotations * probes) * values, 0.0f);
  std::mt19937_64 rng(config.seed);
  for (int64_t r = 0; r < rotations; ++r) {
    const float* var = sub.variances.data() + static_cast<std::size_t>(r) * values;
    for (int64_t s = 0; s < probes; ++s) {
      float* out = directions.data() + static_cast<std::size_t>(r * probes + s) * values;
      std::uint64_t bits = 0;
      int bits_left = 0;
      for (std::size_t k = 0; k < values; ++k) {
        if (var[k] <= 0.0f) continue;
        if (bits_left == 0) {
          bits = rng();
          bits_left = 64;
        }
        const float sigma = std::sqrt(var[k]);
        out[k] = (bits & 1u) != 0 ? sigma : -sigma;
        bits >>= 1;
        --bits_left;
      }
    }
  }
  maps.timing.resample_ms = elapsed_ms(start);

  const auto network_start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  std::vector<float> inputs = sub.inputs;
  const torch::Tensor x = torch::from_blob(inputs.data(), {rotations, 1, p, p});
  const torch::Tensor v = torch::from_blob(directions.data(), {rotations, probes, p, p});
  // One rotation (1 + S images) per pass: the activations of a pass stay in cache; one batch of all
  // rotations is memory-bound and several times slower.
  std::vector<torch::Tensor> estimates;
  for (int64_t r = 0; r < rotations; ++r) {
    torch::Tensor logits;
    const torch::Tensor jvp = module->reward_logit_jvp(x.narrow(0, r, 1), v.narrow(0, r, 1), &logits);
    const torch::Tensor reward = torch::sigmoid(logits);
    const torch::Tensor slope = reward * (1.0 - reward);  // d sigmoid / d logit
    estimates.push_back((jvp * slope.unsqueeze(1)).square().mean(1));
  }
  const torch::Tensor estimate = torch::cat(estimates, 0);  // [R, 6, n, n]
  const torch::Tensor variances = torch::from_blob(const_cast<float*>(sub.variances.data()), {rotations, 1, p, p});
  const torch::Tensor active = active_cells(variances, sub, g);
  maps.active_cells = static_cast<std::size_t>(active.sum().item<float>());
  scatter_blocks(estimate * active, sub, maps);
  maps.timing.network_ms = elapsed_ms(network_start);
  maps.timing.total_ms = elapsed_ms(start);
  return maps;
}

RewardVarianceMaps reward_variance_shortcut(const ManipulationModelHandle& model, const OrthographicImage& image,
                                            const std::vector<float>& variance, const RewardMapConfig& map_config) {
  const auto start = std::chrono::steady_clock::now();
  ManipulationModel& module = torch_module(model);
  RewardVarianceMaps maps = empty_maps(reward_map_geometry(image, module->config(), map_config));
  const auto& g = maps.geometry;
  const VarianceSampler sampler(image, variance, module->config());
  SubCanvases sub = sub_canvases(image, g, sampler, module->config(), map_config);
  maps.timing.resample_ms = elapsed_ms(start);
  if (sub.cells == 0) {
    maps.timing.total_ms = elapsed_ms(start);
    return maps;
  }
  const auto network_start = std::chrono::steady_clock::now();
  const int64_t rotations = g.rotations();
  const int64_t p = sub.size_px;
  const torch::Tensor variances = torch::from_blob(sub.variances.data(), {rotations, 1, p, p});
  const torch::Tensor active = active_cells(variances, sub, g);
  maps.active_cells = static_cast<std::size_t>(active.sum().item<float>());
  // Only cells of the map take part in the sum (the block may reach beyond it); every window that sees
  // a pixel with variance is in the block, so G there is that of the whole map.
  const torch::Tensor in_map = active_cells(torch::ones_like(variances), sub, g);
  const EvalMode eval(module);
  const torch::AutoGradMode autograd(true);
  const torch::Tensor x = torch::from_blob(sub.inputs.data(), {rotations, 1, p, p}).clone().requires_grad_(true);
  const torch::Tensor reward = torch::sigmoid(module->forward(x).reward_logits) * in_map;
  const torch::Tensor box = torch::ones({1, 1, manipulation_receptive_field_px, manipulation_receptive_field_px});
  std::vector<torch::Tensor> channels;
  for (int c = 0; c < primitive_count; ++c) {
    const torch::Tensor gradient =
        torch::autograd::grad({reward.select(1, c).sum()}, {x}, {}, /*retain_graph=*/c + 1 < primitive_count)[0];
    channels.push_back(torch::conv2d(gradient.square() * variances, box, {}, {manipulation_map_stride_px, manipulation_map_stride_px}));
  }
  scatter_blocks((torch::cat(channels, 1) * active).detach(), sub, maps);
  maps.timing.network_ms = elapsed_ms(network_start);
  maps.timing.total_ms = elapsed_ms(start);
  return maps;
}

std::vector<float> reward_variance_shortcut_at(const ManipulationModelHandle& model, const OrthographicImage& image,
                                               const std::vector<float>& variance, const RewardMapConfig& map_config,
                                               const std::vector<MapIndex>& cells) {
  ManipulationModel& module = torch_module(model);
  const RewardMapGeometry g = reward_map_geometry(image, module->config(), map_config);
  for (const auto& c : cells) check_cell(g, c);
  std::vector<float> result(cells.size(), 0.0f);
  const VarianceSampler sampler(image, variance, module->config());
  SubCanvases sub = sub_canvases(image, g, sampler, module->config(), map_config);
  if (sub.cells == 0) return result;
  const int64_t rotations = g.rotations();
  const int64_t p = sub.size_px;
  const torch::Tensor variances = torch::from_blob(sub.variances.data(), {rotations, 1, p, p});
  const torch::Tensor active = active_cells(variances, sub, g);
  const torch::Tensor in_map = active_cells(torch::ones_like(variances), sub, g);
  const torch::Tensor box = torch::ones({1, 1, manipulation_receptive_field_px, manipulation_receptive_field_px});
  const EvalMode eval(module);
  const torch::AutoGradMode autograd(true);
  // As reward_variance_shortcut, but only the rotations and primitives the cells ask for: one pass per
  // rotation, one backward per primitive of it (the shortcut's G of a rotation depends on its canvas only).
  std::map<int, std::map<int, std::vector<std::size_t>>> asked;  // rotation -> primitive -> cells
  for (std::size_t i = 0; i < cells.size(); ++i) asked[cells[i].rotation][index_of(cells[i].primitive)].push_back(i);
  for (const auto& [r, primitives] : asked) {
    const torch::Tensor x =
        torch::from_blob(sub.inputs.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(p * p), {1, 1, p, p})
            .clone()
            .requires_grad_(true);
    const torch::Tensor reward = torch::sigmoid(module->forward(x).reward_logits) * in_map.narrow(0, r, 1);
    std::size_t left = primitives.size();
    for (const auto& [primitive, members] : primitives) {
      const torch::Tensor gradient =
          torch::autograd::grad({reward.select(1, primitive).sum()}, {x}, {}, /*retain_graph=*/--left > 0)[0];
      const torch::Tensor sigma2 =
          (torch::conv2d(gradient.square() * variances.narrow(0, r, 1), box, {},
                         {manipulation_map_stride_px, manipulation_map_stride_px}) *
           active.narrow(0, r, 1))
              .detach()
              .contiguous();
      const auto values = sigma2.accessor<float, 4>();
      for (const std::size_t i : members) {
        const int bv = cells[i].v - sub.v0[static_cast<std::size_t>(r)];
        const int bu = cells[i].u - sub.u0[static_cast<std::size_t>(r)];
        if (bv >= 0 && bu >= 0 && bv < sub.cells && bu < sub.cells) result[i] = values[0][0][bv][bu];
      }
    }
  }
  return result;
}

}  // namespace pickahead
