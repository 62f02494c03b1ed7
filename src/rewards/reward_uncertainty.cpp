#include "pickahead/rewards/reward_uncertainty.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {

namespace {

constexpr int window_values = manipulation_window_px * manipulation_window_px;

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

std::string cell_name(const MapIndex& c) {
  return "(rotation " + std::to_string(c.rotation) + ", primitive " + std::to_string(index_of(c.primitive)) +
         ", v " + std::to_string(c.v) + ", u " + std::to_string(c.u) + ")";
}

void check_cell(const RewardMapGeometry& g, const MapIndex& c) {
  const int p = index_of(c.primitive);
  if (c.rotation < 0 || c.rotation >= g.rotations() || p < 0 || p >= primitive_count || c.v < 0 || c.v >= g.rows ||
      c.u < 0 || c.u >= g.cols) {
    throw std::invalid_argument("reward uncertainty: cell " + cell_name(c) + " is outside the maps of " +
                                std::to_string(g.rotations()) + " rotations x " + std::to_string(g.rows) + " x " +
                                std::to_string(g.cols) + " cells");
  }
}

// Eval-mode semantics for autograd passes through forward(); restores the module's mode.
class EvalMode {
 public:
  explicit EvalMode(ManipulationModel& module) : module_(module), was_training_(module->is_training()) {
    module_->eval();
  }
  ~EvalMode() { module_->train(was_training_); }
  EvalMode(const EvalMode&) = delete;
  EvalMode& operator=(const EvalMode&) = delete;

 private:
  ManipulationModel& module_;
  bool was_training_;
};

// Resamples the variance image like crop_window resamples depth, but as a true area mean: crop_window
// skips zeros as "no measurement", and a variance of 0 is a value. So it samples 1 + Sigma^2 / peak
// (never 0; 1 outside the image) and subtracts the 1 again: exact for zero-variance pixels, float
// rounding of about 1e-7 of the peak variance elsewhere.
class VarianceSampler {
 public:
  VarianceSampler(const OrthographicImage& image, const std::vector<float>& variance,
                  const ManipulationModelConfig& model)
      : shifted_(image.width(), image.height(), image.pixel_density(), image.depth_min_m(), image.depth_max_m(),
                 image.camera()) {
    const std::size_t pixels = static_cast<std::size_t>(image.width()) * static_cast<std::size_t>(image.height());
    if (variance.size() != pixels) {
      throw std::invalid_argument("reward uncertainty: variance image has " + std::to_string(variance.size()) +
                                  " values, the depth image " + std::to_string(image.width()) + " x " +
                                  std::to_string(image.height()) + " = " + std::to_string(pixels));
    }
    int u_min = image.width(), u_max = -1, v_min = image.height(), v_max = -1;
    for (std::size_t k = 0; k < pixels; ++k) {
      const float value = variance[k];
      if (!(value >= 0.0f) || !std::isfinite(value)) {
        throw std::invalid_argument("reward uncertainty: variance of pixel (" + std::to_string(k % image.width()) +
                                    ", " + std::to_string(k / image.width()) + ") is " + std::to_string(value) +
                                    ", expected a finite value >= 0");
      }
      if (value > 0.0f) {
        peak_ = std::max(peak_, value);
        const int u = static_cast<int>(k % image.width());
        const int v = static_cast<int>(k / image.width());
        u_min = std::min(u_min, u);
        u_max = std::max(u_max, u);
        v_min = std::min(v_min, v);
        v_max = std::max(v_max, v);
      }
    }
    if (peak_ <= 0.0f) return;
    auto& values = shifted_.data();
    for (std::size_t k = 0; k < pixels; ++k) values[k] = 1.0f + variance[k] / peak_;
    const double range = model.depth_max_m - model.depth_min_m;
    scale_ = static_cast<float>(peak_ / (range * range));
    // Image-plane box of the non-zero pixels (their whole area).
    const ImagePoint a = image.point_of_pixel(u_min - 0.5, v_min - 0.5);
    const ImagePoint b = image.point_of_pixel(u_max + 0.5, v_max + 0.5);
    box_min_ = {std::min(a.x, b.x), std::min(a.y, b.y)};
    box_max_ = {std::max(a.x, b.x), std::max(a.y, b.y)};
  }

  bool empty() const { return peak_ <= 0.0f; }
  const ImagePoint& box_min() const { return box_min_; }
  const ImagePoint& box_max() const { return box_max_; }

  // False only when the square footprint cannot reach a non-zero pixel (a cheap circle test).
  bool may_touch(const WindowPose& pose, double side_m) const {
    if (empty()) return false;
    const double dx = std::max({box_min_.x - pose.center.x, 0.0, pose.center.x - box_max_.x});
    const double dy = std::max({box_min_.y - pose.center.y, 0.0, pose.center.y - box_max_.y});
    const double reach = side_m * std::numbers::sqrt2 / 2.0 + 2.0 / shifted_.pixel_density();
    return dx * dx + dy * dy <= reach * reach;
  }

  // Canvas-pixel variance of the model input, normalised units^2.
  std::vector<float> window(const WindowPose& pose, double side_m, int size_px) const {
    if (empty()) return std::vector<float>(static_cast<std::size_t>(size_px) * size_px, 0.0f);
    std::vector<float> w = crop_window(shifted_, pose, side_m, size_px, 1.0f);
    for (float& value : w) value = std::max(0.0f, value - 1.0f) * scale_;
    return w;
  }

 private:
  OrthographicImage shifted_;
  float peak_ = 0.0f;
  float scale_ = 0.0f;
  ImagePoint box_min_;
  ImagePoint box_max_;
};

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
  constexpr int last_tap = manipulation_receptive_field_px - 1;  // window of cell u: canvas px 2u .. 2u + 30
  std::vector<int> v1(static_cast<std::size_t>(rotations), -1);
  std::vector<int> u1(static_cast<std::size_t>(rotations), -1);
  for (int r = 0; r < rotations; ++r) {
    const double c = std::cos(g.angles[static_cast<std::size_t>(r)]);
    const double s = std::sin(g.angles[static_cast<std::size_t>(r)]);
    double i_min = std::numeric_limits<double>::max(), i_max = -i_min, j_min = i_min, j_max = -i_min;
    for (const double px : {sampler.box_min().x, sampler.box_max().x}) {
      for (const double py : {sampler.box_min().y, sampler.box_max().y}) {
        // Inverse of RewardMapGeometry::window_pose: image-plane offset -> canvas frame -> canvas px.
        const double dx = px - g.center.x;
        const double dy = py - g.center.y;
        const double i = (dx * c - dy * s) * rho + half_canvas;
        const double j = (dx * s + dy * c) * rho + half_canvas;
        i_min = std::min(i_min, i);
        i_max = std::max(i_max, i);
        j_min = std::min(j_min, j);
        j_max = std::max(j_max, j);
      }
    }
    // Canvas pixels whose footprint may overlap the box, one pixel of margin for the sample points.
    const int x0 = static_cast<int>(std::floor(i_min)) - 1, x1 = static_cast<int>(std::floor(i_max)) + 1;
    const int y0 = static_cast<int>(std::floor(j_min)) - 1, y1 = static_cast<int>(std::floor(j_max)) + 1;
    const auto first_cell = [](int p) { return static_cast<int>(std::ceil((p - last_tap) / 2.0)); };
    const auto last_cell = [](int p) { return static_cast<int>(std::floor(p / 2.0)); };
    const int u_first = std::max(0, first_cell(x0)), u_last = std::min(g.cols - 1, last_cell(x1));
    const int v_first = std::max(0, first_cell(y0)), v_last = std::min(g.rows - 1, last_cell(y1));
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

std::vector<float> input_variance_window(const OrthographicImage& image, const std::vector<float>& variance,
                                         const WindowPose& pose, double side_m, int size_px,
                                         const ManipulationModelConfig& model) {
  return VarianceSampler(image, variance, model).window(pose, side_m, size_px);
}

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
