// Shifts: closed fingers push objects along the gripper's x or y axis by shift_distance_m.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;

// Closed fingers: 2 x 1 cm pads side by side, together 2 cm along gripper x and 2 cm along gripper y.
constexpr double closed_half_x_m = 0.01;
// Gripper centre this far on the -x side of the cube centre: the pads' front face is 1.5 mm from the
// cube's face (0.024 - 0.01 - 0.0125), and the 3 cm shift pushes the cube by about 3 - 0.15 = 2.85 cm.
constexpr double start_offset_m = 0.024;

struct ShiftResult {
  ObjectState before, after;
  Action action;
  Outcome outcome;
};

// A lone cube at (x, y) with yaw `a`, and a shift of `primitive` starting `start_offset_m` behind it
// along the shift direction (gripper yaw a).
ShiftResult shift_lone_cube(Primitive primitive, double a, double side_offset_m = 0.0) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(5);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, a}});
  ShiftResult r;
  r.before = robot.objects().at(0);
  // Shift direction in the world: gripper +x for shift_x, gripper +y for shift_y.
  const double d = primitive == Primitive::shift_x ? a : a + pi / 2;
  const double ux = std::cos(d), uy = std::sin(d);
  const double x = r.before.x - start_offset_m * ux - side_offset_m * uy;
  const double y = r.before.y - start_offset_m * uy + side_offset_m * ux;
  r.action = action_at(robot, 0, x, y, a, primitive);
  r.outcome = robot.execute(r.action);
  robot.take_image(0);  // the cube has come to rest when the robot looks again
  r.after = robot.objects().at(0);
  return r;
}

TEST(SimShift, ShiftXPushesALoneCube) {
  static_assert(start_offset_m - closed_half_x_m - cube_size_m / 2 > 0, "the fingers must start clear of the cube");
  const ShiftResult r = shift_lone_cube(Primitive::shift_x, 0.0);
  // The centre patch under the start pose sees only the floor: 7 mm below it is below the floor, so the
  // rule's lowest height.
  EXPECT_NEAR(r.action.pose.z, ActionHeightRule{}.min_height_m, 1e-4);
  EXPECT_FALSE(r.outcome.refused_collision);
  EXPECT_FALSE(r.outcome.physics_reset);
  EXPECT_EQ(r.outcome.reward, 0.0);
  EXPECT_LT(r.outcome.final_opening_m, 0.004);  // fingers stay closed
  const double dx = r.after.x - r.before.x, dy = r.after.y - r.before.y;
  EXPECT_GE(dx, 0.02) << describe(r.before) << " -> " << describe(r.after);
  EXPECT_LE(dx, 0.04) << describe(r.before) << " -> " << describe(r.after);
  EXPECT_LT(std::abs(dy), 0.005);
  EXPECT_NEAR(r.after.z, cube_size_m / 2, 0.001) << "pushed, not tipped: " << describe(r.after);
  EXPECT_EQ(r.after.bin, 0);
}

TEST(SimShift, ShiftsFollowTheGripperYaw) {
  // shift_x at yaw 0.8 pushes along (cos 0.8, sin 0.8); shift_y at yaw 0.3 along (-sin 0.3, cos 0.3).
  for (const auto& [primitive, a] : {std::pair{Primitive::shift_x, 0.8}, std::pair{Primitive::shift_y, 0.3}}) {
    const ShiftResult r = shift_lone_cube(primitive, a);
    const double d = primitive == Primitive::shift_x ? a : a + pi / 2;
    const double dx = r.after.x - r.before.x, dy = r.after.y - r.before.y;
    const double along = dx * std::cos(d) + dy * std::sin(d);
    const double across = -dx * std::sin(d) + dy * std::cos(d);
    EXPECT_GE(along, 0.02) << to_string(primitive) << ": " << describe(r.before) << " -> " << describe(r.after);
    EXPECT_LE(along, 0.04) << to_string(primitive);
    EXPECT_LT(std::abs(across), 0.006) << to_string(primitive);
  }
}

TEST(SimShift, ShiftPastACubeLeavesItInPlace) {
  // The same motion 4 cm to the side (fingers 2 cm wide, cube 2.5 cm) does not touch the cube.
  const ShiftResult r = shift_lone_cube(Primitive::shift_x, 0.0, 0.04);
  EXPECT_FALSE(r.outcome.refused_collision);
  EXPECT_LT(distance_xy(r.before, r.after), 0.001) << describe(r.before) << " -> " << describe(r.after);
}

}  // namespace
}  // namespace pickahead::sim
