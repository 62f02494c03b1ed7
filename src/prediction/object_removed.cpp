#include "pickahead/prediction/object_removed.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "pickahead/robot/gripper.hpp"

namespace pickahead {

std::vector<float> object_removed_prediction(const std::vector<float>& before_window_m, int size_px, double side_m,
                                             Primitive primitive, double reward) {
  if (size_px < 1) {
    throw std::invalid_argument("object_removed_prediction: size_px must be >= 1, got " + std::to_string(size_px));
  }
  if (!(side_m > 0.0)) {
    throw std::invalid_argument("object_removed_prediction: side_m must be > 0, got " + std::to_string(side_m));
  }
  const std::size_t n = static_cast<std::size_t>(size_px);
  if (before_window_m.size() != n * n) {
    throw std::invalid_argument("object_removed_prediction: the window has " + std::to_string(before_window_m.size()) +
                                " values, expected " + std::to_string(size_px) + " x " + std::to_string(size_px));
  }
  std::vector<float> prediction = before_window_m;
  if (!is_grasp(primitive) || reward < success_reward_threshold) return prediction;

  // Pixel centre offsets from the window centre, in meters, as crop_window places them.
  const double pixel_m = side_m / size_px;
  const auto offset_m = [&](int index) { return (index + 0.5 - 0.5 * size_px) * pixel_m; };
  const double half_opening_m = 0.5 * pre_shaped_opening_m(primitive) + 2.0 * GripperGeometry::finger_half_thickness_m;
  constexpr double on_limit_m = 1e-9;  // a pixel centre exactly on a limit is inside despite rounding
  const auto between_jaws = [&](int column, int row) {
    return std::abs(offset_m(column)) <= half_opening_m + on_limit_m &&
           std::abs(offset_m(row)) <= object_half_length_m + on_limit_m;
  };
  const auto at = [&](int column, int row) { return before_window_m[static_cast<std::size_t>(row) * n + column]; };

  // Seed: the nearest valid pixel of the central 2 x 2 (1 x 1 for odd sizes); the grasped object lies
  // above whatever else is under the centre.
  int seed_column = -1, seed_row = -1;
  const int first = (size_px - 1) / 2, last = size_px / 2;
  for (int row = first; row <= last; ++row) {
    for (int column = first; column <= last; ++column) {
      const float depth = at(column, row);
      if (depth > 0.0f && (seed_column < 0 || depth < at(seed_column, seed_row))) {
        seed_column = column;
        seed_row = row;
      }
    }
  }
  if (seed_column < 0 || !between_jaws(seed_column, seed_row)) return prediction;

  // Breadth-first region growing; `state` marks region (1) and boundary ring (2) pixels.
  enum : std::uint8_t { unseen = 0, in_region = 1, on_ring = 2 };
  std::vector<std::uint8_t> state(n * n, unseen);
  std::vector<std::pair<int, int>> queue{{seed_column, seed_row}};
  state[static_cast<std::size_t>(seed_row) * n + seed_column] = in_region;
  constexpr std::array<std::pair<int, int>, 4> neighbours = {{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
  for (std::size_t next = 0; next < queue.size(); ++next) {
    const auto [column, row] = queue[next];
    for (const auto& [dc, dr] : neighbours) {
      const int c = column + dc, r = row + dr;
      if (c < 0 || r < 0 || c >= size_px || r >= size_px) continue;
      std::uint8_t& mark = state[static_cast<std::size_t>(r) * n + c];
      if (mark == in_region) continue;
      const float depth = at(c, r);
      if (depth > 0.0f && std::abs(depth - at(column, row)) < object_continuity_step_m && between_jaws(c, r)) {
        mark = in_region;
        queue.emplace_back(c, r);
      } else {
        mark = on_ring;  // may still join the region later through another neighbour
      }
    }
  }

  float fill_m = 0.0f;
  for (std::size_t k = 0; k < state.size(); ++k) {
    if (state[k] == on_ring && before_window_m[k] > 0.0f) fill_m = std::max(fill_m, before_window_m[k]);
  }
  if (fill_m == 0.0f) fill_m = *std::max_element(before_window_m.begin(), before_window_m.end());
  for (std::size_t k = 0; k < state.size(); ++k) {
    if (state[k] == in_region) prediction[k] = fill_m;
  }
  return prediction;
}

}  // namespace pickahead
