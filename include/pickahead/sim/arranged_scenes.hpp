#pragma once
// Arranged scenes: a few objects at chosen places instead of a random pile. Each is named like an object
// set (SceneConfig::object_set, `--objects`); SceneConfig::object_count is then ignored.

#include <random>
#include <string_view>
#include <vector>

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::sim {

// row3 (the paper's IV-D): three 2.5 cm cubes (family "block") in a row along y, touching each other,
// the row against the bin's low-x side wall (x = center_x - inner_size_x / 2) and centred along it, so
// that the fingers reach round the row's ends. Across the row one finger would have to go into the
// wall (refused); along it the fingers meet the neighbours, so the paper shifts the middle cube first.
// In this simulation the finger over a neighbour stops on its top (guarded descent), but grasp_086
// along the row over the middle cube lifts all three at once, and a grasp of an outer cube turned
// about 16 degrees from the row clears the middle cube and holds (docs/results/simulation.md).
inline constexpr int row3_cube_count = 3;

// Seeded jitter: yaw uniform within +-row3_max_yaw_rad; gaps (between axis-aligned bounding squares)
// uniform in [0, row3_max_gap_m] to the wall and between neighbours; the row's centre within
// +-row3_max_shift_m of the bin centre along y. Cubes in order of y, the middle one second.
inline constexpr double row3_max_yaw_rad = 2.5 * 3.14159265358979323846 / 180.0;
inline constexpr double row3_max_gap_m = 0.0005;
inline constexpr double row3_max_shift_m = 0.002;

std::vector<SimRobot::Placement> row3_placements(const BinGeometry& bin, std::mt19937_64& rng);

}  // namespace pickahead::sim
