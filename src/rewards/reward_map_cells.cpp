// Which cells of the reward maps to compute: the blocks of cells in the bin, and those that see a
// changed part of the image.
#include "pickahead/rewards/reward_maps.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pickahead/models/manipulation_config.hpp"

namespace pickahead {

namespace {

// Canvas pixels of a cell's window beyond its top-left pixel 2u (the window is 32 px, the last of which no
// output sees: manipulation_config.hpp).
constexpr int last_window_tap = manipulation_receptive_field_px - 1;

}  // namespace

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

CellBlock cells_seeing_points(const RewardMapGeometry& geometry, int rotation, const std::vector<ImagePoint>& points) {
  const auto& g = geometry;
  const double rho = g.pixel_density;
  const double half_canvas = 0.5 * g.canvas_px;
  const double c = std::cos(g.angles[static_cast<std::size_t>(rotation)]);
  const double s = std::sin(g.angles[static_cast<std::size_t>(rotation)]);
  double i_min = std::numeric_limits<double>::max(), i_max = -i_min, j_min = i_min, j_max = -i_min;
  for (const ImagePoint& p : points) {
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
  return CellBlock{std::max(0, first_cell(y0)), std::min(g.rows, last_cell(y1) + 1), std::max(0, first_cell(x0)),
                   std::min(g.cols, last_cell(x1) + 1)};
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
  for (int r = 0; r < g.rotations(); ++r) {
    const CellBlock b = cells_seeing_points(g, r, corners);
    if (!b.empty()) blocks[static_cast<std::size_t>(r)] = b;
  }
  return blocks;
}

}  // namespace pickahead
