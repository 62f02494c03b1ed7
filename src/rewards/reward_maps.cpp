#include "pickahead/rewards/reward_maps.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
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
  maps.computed = all_cell_blocks(geometry);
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
