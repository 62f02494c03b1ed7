#include "pickahead/agent/reward_maps.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "pickahead/models/manipulation_model.hpp"

namespace pickahead {

namespace {

// Ranges accepted when reading a RewardMapConfig.
constexpr int max_rotations = 360;
constexpr double max_region_side_m = 2.0;
constexpr double max_outside_depth_m = 5.0;
// Guards the cell count against rounding when the extent is an exact multiple of the spacing.
constexpr double cell_count_tolerance = 1e-9;

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Also for configs set in code: the angles and the canvas size follow from these fields.
void check_config(const RewardMapConfig& config) { RewardMapConfig::schema().check_ranges(config, "maps"); }

}  // namespace

const ConfigSchema<RewardMapConfig>& RewardMapConfig::schema() {
  using C = RewardMapConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("rotations", &C::rotations, 1, max_rotations, "R, the rotations of the image")
          .field("max_angle_rad", &C::max_angle_rad, 0.0, std::numbers::pi, "angles linspace(-max, max, R)")
          .field("region_side_m", &C::region_side_m, 0.0, max_region_side_m, "centres covered, 0 = the whole image")
          .field("outside_depth_m", &C::outside_depth_m, 0.0, max_outside_depth_m, "depth outside the image");
  return schema;
}

void RewardMapConfig::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json RewardMapConfig::to_json() const { return schema().to_json(*this); }

std::vector<double> reward_map_angles(const RewardMapConfig& config) {
  check_config(config);
  std::vector<double> angles(static_cast<std::size_t>(config.rotations), 0.0);
  if (config.rotations == 1) return angles;
  const double step = 2.0 * config.max_angle_rad / (config.rotations - 1);
  for (int r = 0; r < config.rotations; ++r) angles[static_cast<std::size_t>(r)] = -config.max_angle_rad + r * step;
  return angles;
}

WindowPose RewardMapGeometry::window_pose(int rotation, int v, int u) const {
  const double a = angles.at(static_cast<std::size_t>(rotation));
  const double dx = (u - 0.5 * (cols - 1)) * spacing_m;
  const double dy = (v - 0.5 * (rows - 1)) * spacing_m;
  const double c = std::cos(a);
  const double s = std::sin(a);
  return {{center.x + dx * c + dy * s, center.y - dx * s + dy * c}, a};
}

Pose RewardMapGeometry::pose(const OrthographicImage& image, int rotation, int v, int u) const {
  const WindowPose window = window_pose(rotation, v, u);
  Pose pose;
  image.image_to_world(window.center, pose.x, pose.y);
  pose.a = image.camera().a + window.a;
  return pose;
}

WindowPose RewardMapGeometry::canvas_pose(int rotation) const {
  return {center, angles.at(static_cast<std::size_t>(rotation))};
}

RewardMapGeometry reward_map_geometry(const OrthographicImage& image, const ManipulationModelConfig& model,
                                      const RewardMapConfig& config) {
  if (image.empty()) throw std::invalid_argument("reward maps: empty image");
  RewardMapGeometry geometry;
  geometry.angles = reward_map_angles(config);
  geometry.pixel_density = model.pixel_density();
  geometry.spacing_m = manipulation_map_stride_px / geometry.pixel_density;
  geometry.window_side_m = model.window_side_m;
  geometry.center = {0.0, 0.0};  // the image centre
  double extent_m = config.region_side_m;
  if (extent_m <= 0.0) {
    // The rotated bounding box of the image, largest over the rotations (canvases are square).
    const double w = image.width() / image.pixel_density();
    const double h = image.height() / image.pixel_density();
    for (const double a : geometry.angles) {
      const double c = std::abs(std::cos(a));
      const double s = std::abs(std::sin(a));
      extent_m = std::max({extent_m, w * c + h * s, w * s + h * c});
    }
  }
  const int cells = static_cast<int>(std::ceil(extent_m / geometry.spacing_m - cell_count_tolerance)) + 1;
  geometry.rows = cells;
  geometry.cols = cells;
  geometry.canvas_px = manipulation_map_stride_px * (cells - 1) + manipulation_window_px;
  return geometry;
}

RewardMaps RewardMaps::zeros(const RewardMapGeometry& geometry) {
  RewardMaps maps;
  maps.geometry = geometry;
  const std::size_t plane = static_cast<std::size_t>(geometry.rows) * static_cast<std::size_t>(geometry.cols);
  maps.rewards.assign(plane * geometry.angles.size() * primitive_count, 0.0f);
  maps.types.assign(plane * geometry.angles.size() * manipulation_type_count, 0.0f);
  return maps;
}

std::vector<float> reward_map_input(const OrthographicImage& image, const RewardMapGeometry& geometry,
                                    const ManipulationModelConfig& model, const RewardMapConfig& config) {
  const std::size_t canvas_values =
      static_cast<std::size_t>(geometry.canvas_px) * static_cast<std::size_t>(geometry.canvas_px);
  std::vector<float> input(canvas_values * geometry.angles.size());
  // One canvas per task; crop_window is a pure function of its arguments.
  at::parallel_for(0, geometry.rotations(), 1, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      std::vector<float> canvas =
          crop_window(image, geometry.canvas_pose(static_cast<int>(r)), geometry.canvas_side_m(), geometry.canvas_px,
                      static_cast<float>(config.outside_depth_m));
      normalize_depths(canvas, model);
      std::copy(canvas.begin(), canvas.end(), input.begin() + static_cast<std::ptrdiff_t>(r * canvas_values));
    }
  });
  return input;
}

RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config) {
  const auto start = std::chrono::steady_clock::now();
  ManipulationModel& module = torch_module(model);
  RewardMaps maps;
  maps.geometry = reward_map_geometry(image, module->config(), config);
  const auto& g = maps.geometry;

  std::vector<float> input = reward_map_input(image, g, module->config(), config);
  maps.timing.resample_ms = elapsed_ms(start);

  const auto forward_start = std::chrono::steady_clock::now();
  torch::NoGradGuard no_grad;
  const torch::Tensor batch = torch::from_blob(input.data(), {g.rotations(), 1, g.canvas_px, g.canvas_px});
  const ManipulationOutput output = module->infer(batch);
  maps.timing.forward_ms = elapsed_ms(forward_start);

  const auto output_start = std::chrono::steady_clock::now();
  const torch::Tensor rewards = output.rewards().contiguous();
  const torch::Tensor types = output.type_probabilities().contiguous();
  if (rewards.size(2) != g.rows || rewards.size(3) != g.cols) {
    throw std::logic_error("reward maps: the model gave " + std::to_string(rewards.size(2)) + " x " +
                           std::to_string(rewards.size(3)) + " cells, the geometry expects " + std::to_string(g.rows) +
                           " x " + std::to_string(g.cols));
  }
  maps.rewards.assign(rewards.data_ptr<float>(), rewards.data_ptr<float>() + rewards.numel());
  maps.types.assign(types.data_ptr<float>(), types.data_ptr<float>() + types.numel());
  maps.timing.output_ms = elapsed_ms(output_start);
  maps.timing.total_ms = elapsed_ms(start);
  return maps;
}

Action map_action(const RewardMapGeometry& geometry, const OrthographicImage& image, const MapIndex& index,
                  int bin_index, const ActionHeightRule& rule) {
  Action action;
  action.pose = geometry.pose(image, index.rotation, index.v, index.u);
  action.primitive = index.primitive;
  action.bin = bin_index;
  action.pose.z = action_height(image, action.pose.x, action.pose.y, action.pose.a, index.primitive, rule);
  return action;
}

}  // namespace pickahead
