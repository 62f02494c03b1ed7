#pragma once
// The parallel-jaw gripper (like the Franka Hand) as the planner sees it: finger geometry and the check
// that an action keeps the fingers clear of the bin walls.

#include "pickahead/core/types.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

struct GripperGeometry {
  static constexpr double finger_half_thickness_m = 0.005;  // along the closing direction (gripper x)
  static constexpr double finger_half_width_m = 0.01;       // along gripper y
  static constexpr double finger_half_length_m = 0.05;      // 10 cm fingers keep the palm above the walls
  static constexpr double max_opening_m = 0.086;
};

// True when a finger, at the primitive's opening (closed for shifts, swept along a shift's motion),
// would reach outside the bin's inner area below the top of its walls.
bool fingers_hit_wall(const Action& action, const BinGeometry& bin, double margin_m = 0.001);

}  // namespace pickahead
