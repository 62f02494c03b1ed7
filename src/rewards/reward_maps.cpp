#include "pickahead/rewards/reward_maps.hpp"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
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

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// Also for configs set in code: the angles and the canvas size follow from these fields.
void check_config(const RewardMapConfig& config) { RewardMapConfig::schema().check_ranges(config, "maps"); }

// Canvas pixels of a cell's window beyond its top-left pixel 2u (the window is 32 px, the last of which no
// output sees: manipulation_config.hpp).
constexpr int last_window_tap = manipulation_receptive_field_px - 1;

// Blocks of several rotations run as one batch when padding them to the largest of them costs at most
// this fraction more canvas area than computing each alone (one forward per rotation pays a fixed cost
// per layer; padding pays FLOPs). Measured with BM_RewardMaps (bench/).
constexpr double max_batch_padding = 0.15;

std::string block_name(const CellBlock& b) {
  return "rows [" + std::to_string(b.v_begin) + ", " + std::to_string(b.v_end) + ") x columns [" +
         std::to_string(b.u_begin) + ", " + std::to_string(b.u_end) + ")";
}

// Sub-canvas pixels of n cells: 2 (n - 1) + 32.
int block_px(int cells) { return manipulation_map_stride_px * (cells - 1) + manipulation_window_px; }
double block_area(int rows, int cols) { return static_cast<double>(block_px(rows)) * block_px(cols); }

// Rotations whose blocks run as one batch, padded to `rows` x `cols` cells.
struct BlockBatch {
  std::vector<int> rotations;
  int rows = 0;
  int cols = 0;
};

// Greedy grouping, largest blocks first: a block joins the current batch while the padded area stays
// within max_batch_padding of the blocks' own.
std::vector<BlockBatch> batches_of(const CellBlocks& blocks) {
  std::vector<int> order;
  for (int r = 0; r < static_cast<int>(blocks.size()); ++r) {
    if (!blocks[static_cast<std::size_t>(r)].empty()) order.push_back(r);
  }
  const auto area = [&](int r) {
    const CellBlock& b = blocks[static_cast<std::size_t>(r)];
    return block_area(b.rows(), b.cols());
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area(a) > area(b); });
  std::vector<BlockBatch> batches;
  double own_area = 0.0;
  for (const int r : order) {
    const CellBlock& b = blocks[static_cast<std::size_t>(r)];
    if (!batches.empty()) {
      BlockBatch& last = batches.back();
      const int rows = std::max(last.rows, b.rows());
      const int cols = std::max(last.cols, b.cols());
      const double padded = block_area(rows, cols) * static_cast<double>(last.rotations.size() + 1);
      if (padded <= (1.0 + max_batch_padding) * (own_area + area(r))) {
        last.rotations.push_back(r);
        last.rows = rows;
        last.cols = cols;
        own_area += area(r);
        continue;
      }
    }
    batches.push_back({{r}, b.rows(), b.cols()});
    own_area = area(r);
  }
  return batches;
}

// M on the cells of `blocks` (one per rotation), written into maps (whose geometry is the image's);
// cells outside the blocks are left alone. Adds to maps.timing.
void compute_blocks(ManipulationModel& module, const OrthographicImage& image, const RewardMapConfig& config,
                    const CellBlocks& blocks, RewardMaps& maps) {
  const auto& g = maps.geometry;
  if (blocks.size() != g.angles.size()) {
    throw std::invalid_argument("reward maps: " + std::to_string(blocks.size()) + " cell blocks for " +
                                std::to_string(g.rotations()) + " rotations");
  }
  for (const CellBlock& b : blocks) {
    if (!b.empty() && (b.v_begin < 0 || b.u_begin < 0 || b.v_end > g.rows || b.u_end > g.cols)) {
      throw std::invalid_argument("reward maps: cell block " + block_name(b) + " leaves the maps of " +
                                  std::to_string(g.rows) + " x " + std::to_string(g.cols) + " cells");
    }
  }
  torch::NoGradGuard no_grad;
  const std::size_t plane = static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols);
  for (const BlockBatch& batch : batches_of(blocks)) {
    const auto start = std::chrono::steady_clock::now();
    const int height = block_px(batch.rows);
    const int width = block_px(batch.cols);
    const std::size_t canvas_values = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
    const auto n = static_cast<int64_t>(batch.rotations.size());
    std::vector<float> input(canvas_values * batch.rotations.size());
    // One sub-canvas per task (a block padded beyond the map continues the canvas's pixel grid).
    at::parallel_for(0, n, 1, [&](int64_t begin, int64_t end) {
      for (int64_t k = begin; k < end; ++k) {
        const int r = batch.rotations[static_cast<std::size_t>(k)];
        const CellBlock& b = blocks[static_cast<std::size_t>(r)];
        const int col = manipulation_map_stride_px * b.u_begin;
        const int row = manipulation_map_stride_px * b.v_begin;
        std::vector<float> canvas =
            crop_window_part(image, g.canvas_pose(r), g.canvas_side_m(), g.canvas_px, col, col + width, row,
                             row + height, static_cast<float>(config.outside_depth_m));
        normalize_depths(canvas, module->config());
        std::copy(canvas.begin(), canvas.end(), input.begin() + static_cast<std::ptrdiff_t>(k * canvas_values));
      }
    });
    maps.timing.resample_ms += elapsed_ms(start);

    const auto forward_start = std::chrono::steady_clock::now();
    const torch::Tensor tensor = torch::from_blob(input.data(), {n, 1, height, width});
    const ManipulationOutput output = module->infer(tensor);
    maps.timing.forward_ms += elapsed_ms(forward_start);

    const auto output_start = std::chrono::steady_clock::now();
    const torch::Tensor rewards = output.rewards().contiguous();
    const torch::Tensor types = output.type_probabilities().contiguous();
    if (rewards.size(2) != batch.rows || rewards.size(3) != batch.cols) {
      throw std::logic_error("reward maps: the model gave " + std::to_string(rewards.size(2)) + " x " +
                             std::to_string(rewards.size(3)) + " cells for a sub-canvas of " +
                             std::to_string(batch.rows) + " x " + std::to_string(batch.cols));
    }
    const std::size_t block_plane = static_cast<std::size_t>(batch.rows) * static_cast<std::size_t>(batch.cols);
    const auto copy_out = [&](const torch::Tensor& values, int channels, std::vector<float>& target) {
      const float* data = values.data_ptr<float>();
      for (int64_t k = 0; k < n; ++k) {
        const int r = batch.rotations[static_cast<std::size_t>(k)];
        const CellBlock& b = blocks[static_cast<std::size_t>(r)];
        for (int c = 0; c < channels; ++c) {
          const float* from = data + (static_cast<std::size_t>(k) * channels + static_cast<std::size_t>(c)) * block_plane;
          float* to = target.data() + (static_cast<std::size_t>(r) * channels + static_cast<std::size_t>(c)) * plane;
          for (int v = b.v_begin; v < b.v_end; ++v) {
            const float* row = from + static_cast<std::size_t>(v - b.v_begin) * batch.cols;
            std::copy(row, row + b.cols(), to + static_cast<std::size_t>(v) * g.cols + b.u_begin);
          }
        }
      }
    };
    copy_out(rewards, primitive_count, maps.rewards);
    copy_out(types, manipulation_type_count, maps.types);
    maps.timing.output_ms += elapsed_ms(output_start);
  }
}

std::int64_t weights_version(const ManipulationModelHandle& model) { return torch_module(model)->weights_version(); }

bool same_image_geometry(const OrthographicImage& a, const OrthographicImage& b) {
  const CameraPose& ca = a.camera();
  const CameraPose& cb = b.camera();
  return a.width() == b.width() && a.height() == b.height() && a.pixel_density() == b.pixel_density() &&
         a.depth_min_m() == b.depth_min_m() && a.depth_max_m() == b.depth_max_m() && ca.x == cb.x && ca.y == cb.y &&
         ca.z == cb.z && ca.a == cb.a;
}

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

CellBlocks all_cell_blocks(const RewardMapGeometry& geometry) {
  return CellBlocks(geometry.angles.size(), CellBlock{0, geometry.rows, 0, geometry.cols});
}

CellBlocks cells_in_bin(const RewardMapGeometry& geometry, const OrthographicImage& image, const BinGeometry& bin,
                        int margin_cells) {
  const auto& g = geometry;
  CellBlocks blocks(g.angles.size());
  // The inner area's corners in the image plane.
  std::vector<ImagePoint> corners;
  for (const double sx : {-0.5, 0.5}) {
    for (const double sy : {-0.5, 0.5}) {
      corners.push_back(image.world_to_image(bin.center_x_m + sx * bin.inner_size_x_m,
                                             bin.center_y_m + sy * bin.inner_size_y_m));
    }
  }
  const auto inside = [&](int r, int v, int u) {
    const Pose p = g.pose(image, r, v, u);
    return bin.contains_xy(p.x, p.y);
  };
  for (int r = 0; r < g.rotations(); ++r) {
    // The corners' cell coordinates (inverse of RewardMapGeometry::window_pose); the area is convex, so
    // their bounding box holds every centre in it. One cell more on each side absorbs rounding.
    const double a = g.angles[static_cast<std::size_t>(r)];
    const double c = std::cos(a);
    const double s = std::sin(a);
    double u_min = std::numeric_limits<double>::max(), u_max = -u_min, v_min = u_min, v_max = -u_min;
    for (const ImagePoint& p : corners) {
      const double dx = p.x - g.center.x;
      const double dy = p.y - g.center.y;
      const double u = (dx * c - dy * s) / g.spacing_m + 0.5 * (g.cols - 1);
      const double v = (dx * s + dy * c) / g.spacing_m + 0.5 * (g.rows - 1);
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    CellBlock b;
    b.u_begin = std::max(0, static_cast<int>(std::floor(u_min)) - 1);
    b.u_end = std::min(g.cols, static_cast<int>(std::floor(u_max)) + 2);
    b.v_begin = std::max(0, static_cast<int>(std::floor(v_min)) - 1);
    b.v_end = std::min(g.rows, static_cast<int>(std::floor(v_max)) + 2);
    // Shrink to the exact bounding block of the cells the policy counts as inside.
    const auto row_has = [&](int v) {
      for (int u = b.u_begin; u < b.u_end; ++u) {
        if (inside(r, v, u)) return true;
      }
      return false;
    };
    const auto col_has = [&](int u) {
      for (int v = b.v_begin; v < b.v_end; ++v) {
        if (inside(r, v, u)) return true;
      }
      return false;
    };
    while (!b.empty() && !row_has(b.v_begin)) ++b.v_begin;
    while (!b.empty() && !row_has(b.v_end - 1)) --b.v_end;
    while (!b.empty() && !col_has(b.u_begin)) ++b.u_begin;
    while (!b.empty() && !col_has(b.u_end - 1)) --b.u_end;
    if (b.empty()) {
      b = {};
    } else if (margin_cells > 0) {
      b.v_begin = std::max(0, b.v_begin - margin_cells);
      b.u_begin = std::max(0, b.u_begin - margin_cells);
      b.v_end = std::min(g.rows, b.v_end + margin_cells);
      b.u_end = std::min(g.cols, b.u_end + margin_cells);
    }
    blocks[static_cast<std::size_t>(r)] = b;
  }
  return blocks;
}

CellBlocks intersect(const CellBlocks& a, const CellBlocks& b) {
  if (a.size() != b.size()) {
    throw std::invalid_argument("intersect: " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                                " cell blocks");
  }
  CellBlocks both(a.size());
  for (std::size_t r = 0; r < a.size(); ++r) {
    CellBlock c{std::max(a[r].v_begin, b[r].v_begin), std::min(a[r].v_end, b[r].v_end),
                std::max(a[r].u_begin, b[r].u_begin), std::min(a[r].u_end, b[r].u_end)};
    if (!c.empty() && !a[r].empty() && !b[r].empty()) both[r] = c;
  }
  return both;
}

std::size_t cell_count(const CellBlocks& blocks) {
  std::size_t count = 0;
  for (const CellBlock& b : blocks) count += b.cells();
  return count;
}

std::vector<PixelBox> changed_pixels(const OrthographicImage& before, const OrthographicImage& after) {
  if (before.width() != after.width() || before.height() != after.height()) {
    throw std::invalid_argument("changed_pixels: images of " + std::to_string(before.width()) + " x " +
                                std::to_string(before.height()) + " and " + std::to_string(after.width()) + " x " +
                                std::to_string(after.height()) + " px");
  }
  std::vector<PixelBox> rows;
  const float* a = before.data().data();
  const float* b = after.data().data();
  for (int v = 0; v < after.height(); ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(after.width());
    int first = -1;
    int last = -1;
    for (int u = 0; u < after.width(); ++u) {
      if (a[row + u] != b[row + u]) {
        if (first < 0) first = u;
        last = u;
      }
    }
    if (first >= 0) rows.push_back({first, last + 1, v, v + 1});
  }
  return rows;
}

CellBlocks cells_seeing(const RewardMapGeometry& geometry, const OrthographicImage& image,
                        const std::vector<PixelBox>& boxes) {
  const auto& g = geometry;
  CellBlocks blocks(g.angles.size());
  // The boxes' areas grown by one pixel (bilinear sampling of a coarse image reaches the neighbours).
  std::vector<ImagePoint> corners;
  for (const PixelBox& box : boxes) {
    if (box.empty()) continue;
    const ImagePoint p0 = image.point_of_pixel(box.u_begin - 1.5, box.v_begin - 1.5);
    const ImagePoint p1 = image.point_of_pixel(box.u_end + 0.5, box.v_end + 0.5);
    corners.insert(corners.end(), {p0, {p1.x, p0.y}, {p0.x, p1.y}, p1});
  }
  if (corners.empty()) return blocks;
  const double rho = g.pixel_density;
  const double half_canvas = 0.5 * g.canvas_px;
  for (int r = 0; r < g.rotations(); ++r) {
    const double c = std::cos(g.angles[static_cast<std::size_t>(r)]);
    const double s = std::sin(g.angles[static_cast<std::size_t>(r)]);
    double i_min = std::numeric_limits<double>::max(), i_max = -i_min, j_min = i_min, j_max = -i_min;
    for (const ImagePoint& p : corners) {
      // Image-plane offset -> canvas frame -> canvas px (inverse of the canvas's WindowPose).
      const double dx = p.x - g.center.x;
      const double dy = p.y - g.center.y;
      const double i = (dx * c - dy * s) * rho + half_canvas;
      const double j = (dx * s + dy * c) * rho + half_canvas;
      i_min = std::min(i_min, i);
      i_max = std::max(i_max, i);
      j_min = std::min(j_min, j);
      j_max = std::max(j_max, j);
    }
    // Canvas pixels whose footprint may overlap the box, one more on each side.
    const int x0 = static_cast<int>(std::floor(i_min)) - 1, x1 = static_cast<int>(std::floor(i_max)) + 1;
    const int y0 = static_cast<int>(std::floor(j_min)) - 1, y1 = static_cast<int>(std::floor(j_max)) + 1;
    // Cell u sees canvas pixels 2u .. 2u + 30.
    const auto first_cell = [](int p) {
      return static_cast<int>(std::ceil((p - last_window_tap) / static_cast<double>(manipulation_map_stride_px)));
    };
    const auto last_cell = [](int p) {
      return static_cast<int>(std::floor(p / static_cast<double>(manipulation_map_stride_px)));
    };
    CellBlock b{std::max(0, first_cell(y0)), std::min(g.rows, last_cell(y1) + 1), std::max(0, first_cell(x0)),
                std::min(g.cols, last_cell(x1) + 1)};
    if (!b.empty()) blocks[static_cast<std::size_t>(r)] = b;
  }
  return blocks;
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
  return compute_reward_maps(model, image, config, all_cell_blocks(reward_map_geometry(image, model.config(), config)));
}

RewardMaps compute_reward_maps(const ManipulationModelHandle& model, const OrthographicImage& image,
                               const RewardMapConfig& config, const CellBlocks& cells) {
  const auto start = std::chrono::steady_clock::now();
  RewardMaps maps = RewardMaps::zeros(reward_map_geometry(image, model.config(), config));
  maps.computed = cells;
  compute_blocks(torch_module(model), image, config, cells, maps);
  maps.timing.total_ms = elapsed_ms(start);
  return maps;
}

void recompute_cells(RewardMaps& maps, const ManipulationModelHandle& model, const OrthographicImage& image,
                     const RewardMapConfig& config, const CellBlocks& cells) {
  const auto start = std::chrono::steady_clock::now();
  const RewardMapGeometry g = reward_map_geometry(image, model.config(), config);
  if (g.rows != maps.geometry.rows || g.cols != maps.geometry.cols || g.angles != maps.geometry.angles ||
      g.canvas_px != maps.geometry.canvas_px) {
    throw std::invalid_argument("recompute_cells: the image and config give maps of " +
                                std::to_string(g.rotations()) + " x " + std::to_string(g.rows) + " x " +
                                std::to_string(g.cols) + " cells, the maps have " +
                                std::to_string(maps.geometry.rotations()) + " x " + std::to_string(maps.geometry.rows) +
                                " x " + std::to_string(maps.geometry.cols));
  }
  const auto within = [&](std::size_t r) {
    const CellBlock& b = cells[r];
    const CellBlock& c = maps.computed[r];
    return b.empty() || (b.v_begin >= c.v_begin && b.v_end <= c.v_end && b.u_begin >= c.u_begin && b.u_end <= c.u_end);
  };
  for (std::size_t r = 0; r < cells.size() && r < maps.computed.size(); ++r) {
    if (!within(r)) {
      throw std::invalid_argument("recompute_cells: cells " + block_name(cells[r]) + " of rotation " +
                                  std::to_string(r) + " leave the computed cells " + block_name(maps.computed[r]));
    }
  }
  maps.timing = {};
  compute_blocks(torch_module(model), image, config, cells, maps);
  maps.timing.total_ms = elapsed_ms(start);
}

const RewardMaps& RewardMapCache::compute(const ManipulationModelHandle& model, const OrthographicImage& image,
                                          const RewardMapConfig& config, const CellBlocks& region) {
  update_ = {};
  update_.region_cells = cell_count(region);
  if (!fits(model, image, config, region)) {
    maps_ = compute_reward_maps(model, image, config, region);
    image_ = image;
    config_ = config;
    region_ = region;
    model_ = model;
    weights_version_ = weights_version(model);
    update_.full = true;
    update_.recomputed = update_.region_cells;
    return maps_;
  }
  const CellBlocks changed = intersect(cells_seeing(maps_.geometry, image, changed_pixels(image_, image)), region_);
  update_.recomputed = cell_count(changed);
  if (update_.recomputed == 0) {
    maps_.timing = {};
  } else {
    recompute_cells(maps_, model, image, config, changed);
  }
  image_ = image;
  return maps_;
}

void RewardMapCache::clear() { *this = RewardMapCache(); }

bool RewardMapCache::fits(const ManipulationModelHandle& model, const OrthographicImage& image,
                          const RewardMapConfig& config, const CellBlocks& region) const {
  return !model_.empty() && model_.impl() == model.impl() && weights_version_ == weights_version(model) &&
         config_.to_json() == config.to_json() && region_ == region && same_image_geometry(image_, image);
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
