#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "pickahead/agent/policy.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {

namespace {

// Height above the floor at world (x, y), or a negative number when not measured / outside the image.
double height_at(const OrthographicImage& image, double x, double y) {
  double u, v;
  image.pixel_of_point(image.world_to_image(x, y), u, v);
  const int iu = static_cast<int>(std::floor(u)), iv = static_cast<int>(std::floor(v));
  if (iu < 0 || iv < 0 || iu >= image.width() || iv >= image.height()) return -1.0;
  const float d = image.at(iu, iv);
  return d > 0.0f ? image.height_of_depth(d) : -1.0;
}

}  // namespace

bool bin_looks_empty(const OrthographicImage& image, const BinGeometry& bin, double min_object_height_m) {
  const double step = 1.0 / image.pixel_density();
  // Count pixels above the floor; a few are noise.
  int above = 0;
  const double half_x = bin.inner_size_x_m / 2 - 0.004, half_y = bin.inner_size_y_m / 2 - 0.004;
  for (double y = -half_y; y <= half_y; y += step) {
    for (double x = -half_x; x <= half_x; x += step) {
      if (height_at(image, bin.center_x_m + x, bin.center_y_m + y) > min_object_height_m) ++above;
    }
  }
  return above < 20;
}

std::optional<Action> Policy::choose(const OrthographicImage& image, const BinGeometry& bin, int bin_index,
                                     std::mt19937_64& rng) {
  const auto choice = decide(Observation::measured(image, bin_index, bin), rng);
  if (!choice) return std::nullopt;
  return choice->action;
}

std::optional<Choice> RandomPolicy::decide(const Observation& observation, std::mt19937_64& rng) {
  const OrthographicImage& image = observation.image;
  const BinGeometry& bin = observation.bin_geometry;
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::uniform_int_distribution<int> grasp(0, grasp_primitive_count - 1);
  Action action;
  action.bin = observation.bin;
  action.pose.x = bin.center_x_m + unit(rng) * bin.inner_size_x_m;
  action.pose.y = bin.center_y_m + unit(rng) * bin.inner_size_y_m;
  action.pose.a = unit(rng) * std::numbers::pi;  // the gripper is symmetric under a half turn
  action.primitive = primitive_from_index(grasp(rng));
  action.pose.z = action_height(image, action.pose.x, action.pose.y, action.pose.a, action.primitive);
  return Choice{action, std::nullopt, std::nullopt};
}

std::optional<Choice> HeuristicPolicy::decide(const Observation& observation, std::mt19937_64& rng) {
  (void)rng;  // deterministic
  const OrthographicImage& image = observation.image;
  const BinGeometry& bin = observation.bin_geometry;
  const int bin_index = observation.bin;
  const auto& c = config_;
  // Height map on a coarse grid over the bin's inner area.
  const int nx = static_cast<int>(bin.inner_size_x_m / c.grid_m), ny = static_cast<int>(bin.inner_size_y_m / c.grid_m);
  auto cell_x = [&](int i) { return bin.center_x_m - bin.inner_size_x_m / 2 + (i + 0.5) * c.grid_m; };
  auto cell_y = [&](int j) { return bin.center_y_m - bin.inner_size_y_m / 2 + (j + 0.5) * c.grid_m; };
  std::vector<double> height(static_cast<std::size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) height[static_cast<std::size_t>(j) * nx + i] = height_at(image, cell_x(i), cell_y(j));
  }
  std::vector<char> used(height.size(), 0);
  std::vector<int> order(height.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return height[a] > height[b] || (height[a] == height[b] && a < b); });

  struct Candidate {
    Action action;
    double score;
  };
  std::optional<Candidate> best;
  int faces = 0;
  for (const int seed : order) {
    if (faces >= c.max_candidates) break;
    const double top = height[static_cast<std::size_t>(seed)];
    if (top < c.min_object_height_m) break;
    if (used[static_cast<std::size_t>(seed)]) continue;
    // Flood fill the face: connected cells within the tolerance below its top.
    std::vector<int> face = {seed}, stack = {seed};
    used[static_cast<std::size_t>(seed)] = 1;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const int i = k % nx, j = k / nx;
      const int neighbours[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
      for (const auto& n : neighbours) {
        if (n[0] < 0 || n[1] < 0 || n[0] >= nx || n[1] >= ny) continue;
        const int m = n[1] * nx + n[0];
        if (used[static_cast<std::size_t>(m)] || height[static_cast<std::size_t>(m)] < top - c.face_tolerance_m) continue;
        used[static_cast<std::size_t>(m)] = 1;
        face.push_back(m);
        stack.push_back(m);
      }
    }
    ++faces;
    if (face.size() < 12) continue;  // specks: noise or an edge
    // Centroid and principal axes of the face.
    double mx = 0, my = 0;
    for (const int k : face) {
      mx += cell_x(k % nx);
      my += cell_y(k / nx);
    }
    mx /= static_cast<double>(face.size());
    my /= static_cast<double>(face.size());
    double sxx = 0, syy = 0, sxy = 0;
    for (const int k : face) {
      const double dx = cell_x(k % nx) - mx, dy = cell_y(k / nx) - my;
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
    const double major = 0.5 * std::atan2(2 * sxy, sxx - syy);
    // Close across the narrow side (perpendicular to the major axis); try the other way as well.
    for (const double a : {major + std::numbers::pi / 2, major}) {
      const double ux = std::cos(a), uy = std::sin(a);
      double lo = 1e9, hi = -1e9;
      for (const int k : face) {
        const double p = (cell_x(k % nx) - mx) * ux + (cell_y(k / nx) - my) * uy;
        lo = std::min(lo, p);
        hi = std::max(hi, p);
      }
      const double width = hi - lo + c.grid_m;
      const double cx = mx + ux * (lo + hi) / 2, cy = my + uy * (lo + hi) / 2;
      for (int g = 0; g < grasp_primitive_count; ++g) {
        const Primitive primitive = primitive_from_index(g);
        if (pre_shaped_opening_m(primitive) < width + 2 * c.jaw_clearance_m) continue;
        Action action;
        action.bin = bin_index;
        action.primitive = primitive;
        // Keep the yaw in (-pi/2, pi/2]: a half turn is the same grasp.
        double yaw = std::remainder(a, std::numbers::pi);
        action.pose = {cx, cy, 0.0, yaw};
        action.pose.z = action_height(image, cx, cy, yaw, primitive);
        if (fingers_hit_wall(action, bin)) continue;
        const double grip_depth = top - action.pose.z;
        if (grip_depth < c.min_grip_depth_m) continue;  // a jaw would land on something
        // Highest faces first; among them prefer a deep grip and a small opening.
        const double score = top + 0.3 * std::min(grip_depth, 0.02) - 0.05 * pre_shaped_opening_m(primitive);
        if (!best || score > best->score) best = Candidate{action, score};
        break;  // the smallest opening that clears is the one a practitioner picks
      }
    }
  }
  // Nothing when the bin is empty, and when objects are there but without a clean grasp (e.g. only in
  // corners): the caller moves on.
  if (!best) return std::nullopt;
  return Choice{best->action, std::nullopt, std::nullopt};
}

}  // namespace pickahead
