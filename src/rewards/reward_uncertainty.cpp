#include "pickahead/rewards/reward_uncertainty.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pickahead/models/manipulation_model.hpp"
#include "reward_uncertainty_common.hpp"

namespace pickahead {

namespace reward_uncertainty {

namespace {

std::string cell_name(const MapIndex& c) {
  return "(rotation " + std::to_string(c.rotation) + ", primitive " + std::to_string(index_of(c.primitive)) +
         ", v " + std::to_string(c.v) + ", u " + std::to_string(c.u) + ")";
}

}  // namespace

void check_cell(const RewardMapGeometry& g, const MapIndex& c) {
  const int p = index_of(c.primitive);
  if (c.rotation < 0 || c.rotation >= g.rotations() || p < 0 || p >= primitive_count || c.v < 0 || c.v >= g.rows ||
      c.u < 0 || c.u >= g.cols) {
    throw std::invalid_argument("reward uncertainty: cell " + cell_name(c) + " is outside the maps of " +
                                std::to_string(g.rotations()) + " rotations x " + std::to_string(g.rows) + " x " +
                                std::to_string(g.cols) + " cells");
  }
}

}  // namespace reward_uncertainty

namespace {

using reward_uncertainty::EvalMode;
using reward_uncertainty::VarianceSampler;
using reward_uncertainty::check_cell;

constexpr int window_values = manipulation_window_px * manipulation_window_px;

// d sigmoid(logit of each window's own primitive) / d window, eval mode: [m, 1, 32, 32]. The windows of
// a batch are independent in eval mode, so the gradient of the sum is each window's own gradient.
torch::Tensor own_reward_gradients(ManipulationModel& module, const torch::Tensor& windows,
                                   const torch::Tensor& primitives) {
  const EvalMode eval(module);
  const torch::AutoGradMode autograd(true);
  const torch::Tensor x = windows.detach().clone().requires_grad_(true);
  const torch::Tensor logits = module->forward(x).reward_logits.flatten(1);
  const torch::Tensor own = torch::sigmoid(logits.gather(1, primitives.view({-1, 1})));
  return torch::autograd::grad({own.sum()}, {x})[0];
}

// How a window's own gradient g and canvas variance Sigma^2 make sigma_a^2.
enum class Propagation {
  squared_gradients,   // eq. 6: sum g^2 Sigma^2
  absolute_gradients,  // eq. 8 as written: (sum |g| Sigma)^2
};

// Exact sigma^2 of cells, as reward_variance_exact (or its eq. 8 form), with the geometry and sampler given.
std::vector<float> exact_variances(ManipulationModel& module, const OrthographicImage& image,
                                   const RewardMapGeometry& g, const VarianceSampler& sampler,
                                   const RewardMapConfig& config, const std::vector<MapIndex>& cells,
                                   int* gradients = nullptr,
                                   Propagation propagation = Propagation::squared_gradients) {
  for (const auto& c : cells) check_cell(g, c);
  const auto n = static_cast<int64_t>(cells.size());
  std::vector<float> result(cells.size(), 0.0f);
  std::vector<float> inputs(cells.size() * window_values);
  std::vector<float> variances(cells.size() * window_values);
  std::vector<std::uint8_t> active(cells.size(), 0);
  at::parallel_for(0, n, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const auto& c = cells[static_cast<std::size_t>(i)];
      const WindowPose pose = g.window_pose(c.rotation, c.v, c.u);
      if (!sampler.may_touch(pose, g.window_side_m)) continue;
      const std::vector<float> variance = sampler.window(pose, g.window_side_m, manipulation_window_px);
      if (std::none_of(variance.begin(), variance.end(), [](float value) { return value > 0.0f; })) continue;
      std::vector<float> depth = crop_window(image, pose, g.window_side_m, manipulation_window_px,
                                             static_cast<float>(config.outside_depth_m));
      normalize_depths(depth, module->config());
      const auto at = static_cast<std::ptrdiff_t>(i * window_values);
      std::copy(depth.begin(), depth.end(), inputs.begin() + at);
      std::copy(variance.begin(), variance.end(), variances.begin() + at);
      active[static_cast<std::size_t>(i)] = 1;
    }
  });
  std::vector<int64_t> chosen;
  for (int64_t i = 0; i < n; ++i) {
    if (active[static_cast<std::size_t>(i)] != 0) chosen.push_back(i);
  }
  if (gradients != nullptr) *gradients += static_cast<int>(chosen.size());
  if (chosen.empty()) return result;
  const auto m = static_cast<int64_t>(chosen.size());
  std::vector<int64_t> primitives;
  primitives.reserve(chosen.size());
  for (const int64_t i : chosen) primitives.push_back(index_of(cells[static_cast<std::size_t>(i)].primitive));
  const torch::Tensor index = torch::tensor(chosen, torch::kLong);
  const auto window_shape = std::vector<int64_t>{n, 1, manipulation_window_px, manipulation_window_px};
  const torch::Tensor all_inputs = torch::from_blob(inputs.data(), window_shape);
  const torch::Tensor all_variances = torch::from_blob(variances.data(), window_shape);
  const torch::Tensor gradient =
      own_reward_gradients(module, all_inputs.index_select(0, index), torch::tensor(primitives, torch::kLong));
  const torch::Tensor window_variances = all_variances.index_select(0, index);
  const torch::Tensor sigma2 =
      propagation == Propagation::squared_gradients
          ? (gradient.square() * window_variances).view({m, -1}).sum(1).contiguous()
          : (gradient.abs() * window_variances.sqrt()).view({m, -1}).sum(1).square().contiguous();
  const float* values = sigma2.data_ptr<float>();
  for (int64_t k = 0; k < m; ++k) result[static_cast<std::size_t>(chosen[static_cast<std::size_t>(k)])] = values[k];
  return result;
}

}  // namespace

std::vector<float> reward_variance_exact(const ManipulationModelHandle& model, const RewardMapGeometry& geometry,
                                         const OrthographicImage& image, const std::vector<float>& variance,
                                         const RewardMapConfig& config, const std::vector<MapIndex>& cells) {
  ManipulationModel& module = torch_module(model);
  const VarianceSampler sampler(image, variance, module->config());
  return exact_variances(module, image, geometry, sampler, config, cells);
}

std::vector<float> reward_variance_exact(const ManipulationModelHandle& model, const OrthographicImage& image,
                                         const std::vector<float>& variance, const RewardMapConfig& config,
                                         const std::vector<MapIndex>& cells) {
  return reward_variance_exact(model, reward_map_geometry(image, model.config(), config), image, variance, config,
                               cells);
}

std::vector<float> reward_variance_literal(const ManipulationModelHandle& model, const RewardMapGeometry& geometry,
                                           const OrthographicImage& image, const std::vector<float>& variance,
                                           const RewardMapConfig& config, const std::vector<MapIndex>& cells) {
  ManipulationModel& module = torch_module(model);
  const VarianceSampler sampler(image, variance, module->config());
  return exact_variances(module, image, geometry, sampler, config, cells, nullptr, Propagation::absolute_gradients);
}

std::vector<float> reward_variance_brute_force(const ManipulationModelHandle& model, const OrthographicImage& image,
                                               const std::vector<float>& variance, const RewardMapConfig& config,
                                               const std::vector<MapIndex>& cells) {
  ManipulationModel& module = torch_module(model);
  const RewardMapGeometry g = reward_map_geometry(image, module->config(), config);
  std::vector<float> result;
  result.reserve(cells.size());
  for (const auto& c : cells) {
    check_cell(g, c);
    const WindowPose pose = g.window_pose(c.rotation, c.v, c.u);
    std::vector<float> depth = crop_window(image, pose, g.window_side_m, manipulation_window_px,
                                           static_cast<float>(config.outside_depth_m));
    normalize_depths(depth, module->config());
    const std::vector<float> window_variance =
        input_variance_window(image, variance, pose, g.window_side_m, manipulation_window_px, module->config());
    const torch::Tensor gradient =
        own_reward_gradients(module, windows_to_tensor(depth), torch::tensor({int64_t{index_of(c.primitive)}}));
    const torch::Tensor sigma2 = (gradient.square().flatten() * torch::tensor(window_variance)).sum();
    result.push_back(sigma2.item<float>());
  }
  return result;
}

LowerBoundChoice lower_confidence_bound_choice(const RewardMaps& maps, const ManipulationModelHandle& model,
                                               const OrthographicImage& image, const std::vector<float>& variance,
                                               const RewardMapConfig& map_config, double alpha,
                                               const RewardUncertaintyConfig& config,
                                               const std::vector<std::uint8_t>* allowed) {
  if (!(alpha >= 0.0) || !std::isfinite(alpha)) {
    throw std::invalid_argument("lower_confidence_bound_choice: alpha must be finite and >= 0, got " +
                                std::to_string(alpha));
  }
  if (config.initial_candidates < 1) {
    throw std::invalid_argument("lower_confidence_bound_choice: initial_candidates must be >= 1, got " +
                                std::to_string(config.initial_candidates));
  }
  ManipulationModel& module = torch_module(model);
  // The maps carry their geometry: the one compute_reward_maps used for this image and map config.
  const RewardMapGeometry& g = maps.geometry;
  const std::size_t plane = static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols);
  const std::size_t total = plane * primitive_count * static_cast<std::size_t>(g.rotations());
  if (maps.rewards.size() != total) {
    throw std::invalid_argument("lower_confidence_bound_choice: the maps hold " + std::to_string(maps.rewards.size()) +
                                " rewards, their geometry " + std::to_string(total));
  }
  if (allowed != nullptr && allowed->size() != total) {
    throw std::invalid_argument("lower_confidence_bound_choice: allowed mask has " + std::to_string(allowed->size()) +
                                " values, the maps " + std::to_string(total));
  }
  const VarianceSampler sampler(image, variance, module->config());

  std::vector<std::uint32_t> order;
  order.reserve(total);
  for (std::size_t k = 0; k < total; ++k) {
    if (allowed == nullptr || (*allowed)[k] != 0) order.push_back(static_cast<std::uint32_t>(k));
  }
  if (order.empty()) throw std::invalid_argument("lower_confidence_bound_choice: no allowed cell");
  const auto& psi = maps.rewards;
  const auto by_reward = [&](std::uint32_t a, std::uint32_t b) { return psi[a] > psi[b] || (psi[a] == psi[b] && a < b); };
  const auto cell_of = [&](std::uint32_t k) {
    const auto rest = k % (plane * primitive_count);
    return MapIndex{static_cast<int>(k / (plane * primitive_count)),
                    primitive_from_index(static_cast<int>(rest / plane)), static_cast<int>(rest % plane / g.cols),
                    static_cast<int>(rest % g.cols)};
  };

  LowerBoundChoice best;
  best.lower_bound = -std::numeric_limits<double>::infinity();
  std::uint32_t best_key = 0;
  std::size_t done = 0;
  std::size_t k = std::min(order.size(), static_cast<std::size_t>(config.initial_candidates));
  while (true) {
    ++best.rounds;
    // The next block of candidates by psi, in order (O(n) selection instead of a full sort).
    const auto first = order.begin() + static_cast<std::ptrdiff_t>(done);
    const auto last = order.begin() + static_cast<std::ptrdiff_t>(k);
    std::nth_element(first, last - 1, order.end(), by_reward);
    std::sort(first, last, by_reward);
    std::vector<MapIndex> cells;
    for (auto it = first; it != last; ++it) cells.push_back(cell_of(*it));
    const std::vector<float> sigma2 = exact_variances(module, image, g, sampler, map_config, cells, &best.gradients);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::uint32_t key = order[done + i];
      const float sigma = std::sqrt(sigma2[i]);
      const double bound = psi[key] - alpha * sigma;
      // Ties: larger psi, then map order (candidates come in that order).
      if (bound > best.lower_bound || (bound == best.lower_bound && by_reward(key, best_key))) {
        best.lower_bound = bound;
        best.index = cells[i];
        best.reward = psi[key];
        best.sigma = sigma;
        best_key = key;
      }
    }
    done = k;
    best.evaluated = static_cast<int>(done);
    if (done == order.size()) break;
    // Every cell left out has psi (an upper bound of its lower bound) below the largest left out.
    const float largest_left = psi[*std::max_element(last, order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return psi[a] < psi[b];
    })];
    if (largest_left < best.lower_bound) break;
    k = std::min(order.size(), 2 * k);
  }
  return best;
}

}  // namespace pickahead
