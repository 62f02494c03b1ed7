#include "pickahead/sim/arranged_scenes.hpp"

#include <cmath>

namespace pickahead::sim {

std::vector<SimRobot::Placement> row3_placements(const BinGeometry& bin, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> yaw_of(-row3_max_yaw_rad, row3_max_yaw_rad);
  std::uniform_real_distribution<double> gap_of(0.0, row3_max_gap_m);
  std::uniform_real_distribution<double> shift_of(-row3_max_shift_m, row3_max_shift_m);
  std::vector<SimRobot::Placement> row;
  std::vector<double> half_extent;  // of each cube's bounding square (the same along x and y)
  for (int i = 0; i < row3_cube_count; ++i) {
    SimRobot::Placement p{make_object("block", rng), 0.0, 0.0, yaw_of(rng)};
    const double half_size = p.object.geoms.at(0).size[0];
    half_extent.push_back(half_size * (std::abs(std::cos(p.yaw)) + std::abs(std::sin(p.yaw))));
    p.x = bin.center_x_m - bin.inner_size_x_m / 2 + gap_of(rng) + half_extent.back();
    row.push_back(p);
  }
  // Bounding squares that do not overlap leave the cubes apart, so that they settle without a push.
  std::vector<double> gaps(row.size() - 1);
  for (double& g : gaps) g = gap_of(rng);
  double length = 0.0;
  for (std::size_t i = 0; i < row.size(); ++i) length += 2 * half_extent[i] + (i < gaps.size() ? gaps[i] : 0.0);
  double y = bin.center_y_m + shift_of(rng) - length / 2;
  for (std::size_t i = 0; i < row.size(); ++i) {
    row[i].y = y + half_extent[i];
    y += 2 * half_extent[i] + (i < gaps.size() ? gaps[i] : 0.0);
  }
  return row;
}

}  // namespace pickahead::sim
