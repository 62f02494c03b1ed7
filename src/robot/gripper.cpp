#include "pickahead/robot/gripper.hpp"

#include <array>
#include <cmath>
#include <vector>

namespace pickahead {

bool fingers_hit_wall(const Action& action, const BinGeometry& bin, double margin_m) {
  using G = GripperGeometry;
  if (action.pose.z >= bin.wall_height_m + 0.005) return false;  // above the walls
  const bool grasp = is_grasp(action.primitive);
  const double half_opening = grasp ? pre_shaped_opening_m(action.primitive) / 2 : 0.0;
  // Finger outlines in the gripper frame (x = closing direction), swept along a shift's motion.
  std::vector<std::array<double, 2>> corners;
  for (const double side : {-1.0, 1.0}) {
    for (const double dx : {0.0, 2 * G::finger_half_thickness_m}) {
      for (const double dy : {-G::finger_half_width_m, G::finger_half_width_m}) {
        corners.push_back({side * (half_opening + dx), dy});
      }
    }
  }
  if (!grasp) {
    const double sx = action.primitive == Primitive::shift_x ? shift_distance_m : 0.0;
    const double sy = action.primitive == Primitive::shift_y ? shift_distance_m : 0.0;
    const std::size_t n = corners.size();
    for (std::size_t i = 0; i < n; ++i) corners.push_back({corners[i][0] + sx, corners[i][1] + sy});
  }
  const double c = std::cos(action.pose.a), s = std::sin(action.pose.a);
  for (const auto& p : corners) {
    const double x = action.pose.x + c * p[0] - s * p[1];
    const double y = action.pose.y + s * p[0] + c * p[1];
    if (!bin.contains_xy(x, y, margin_m)) return true;
  }
  return false;
}

}  // namespace pickahead
