#include <gtest/gtest.h>

#include <numbers>

#include "pickahead/robot/gripper.hpp"

namespace pickahead {
namespace {

constexpr double pi = std::numbers::pi;

Action action(Primitive p, double x, double y, double z, double a) {
  Action act;
  act.primitive = p;
  act.pose = {x, y, z, a};
  return act;
}

// Bin 0 of the default layout: inner x in [-0.197, -0.025], y in [-0.1405, 0.1405].
BinGeometry bin0() {
  BinGeometry b;
  b.center_x_m = -0.111;
  return b;
}

TEST(FingersHitWall, GraspFingersReachHalfTheOpeningPlusTheFingerThickness) {
  const BinGeometry b = bin0();
  const double left = b.center_x_m - b.inner_size_x_m / 2;
  // grasp_086 at yaw 0: fingers reach 0.043 + 0.01 from the centre along x; margin 1 mm.
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::grasp_086, left + 0.0535, 0.0, 0.01, 0.0), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::grasp_086, left + 0.0545, 0.0, 0.01, 0.0), b));
  // grasp_025: 0.0125 + 0.01.
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::grasp_025, left + 0.023, 0.0, 0.01, 0.0), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::grasp_025, left + 0.024, 0.0, 0.01, 0.0), b));
  // Turned by pi/2 the closing direction is along y: only the finger width (1 cm) faces the x wall.
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::grasp_086, left + 0.012, 0.0, 0.01, pi / 2), b));
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::grasp_086, left + 0.010, 0.0, 0.01, pi / 2), b));
  const double top = b.center_y_m + b.inner_size_y_m / 2;
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::grasp_086, b.center_x_m, top - 0.05, 0.01, pi / 2), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::grasp_086, b.center_x_m, top - 0.055, 0.01, pi / 2), b));
}

TEST(FingersHitWall, AboveTheWallsNothingIsHit) {
  const BinGeometry b = bin0();
  const double left = b.center_x_m - b.inner_size_x_m / 2;
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::grasp_086, left, 0.0, b.wall_height_m + 0.004, 0.0), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::grasp_086, left, 0.0, b.wall_height_m + 0.005, 0.0), b));
}

TEST(FingersHitWall, ShiftsSweepTheirMotion) {
  const BinGeometry b = bin0();
  const double right = b.center_x_m + b.inner_size_x_m / 2;
  // Closed fingers reach 0.01 along x; shift_x sweeps them 0.03 further along gripper +x.
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::shift_x, right - 0.0415, 0.0, 0.007, 0.0), b));
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::shift_x, right - 0.0405, 0.0, 0.007, 0.0), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::shift_x, right - 0.0405, 0.0, 0.007, pi), b));
  // shift_y moves along gripper +y: at yaw -pi/2 that is world +x.
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::shift_y, right - 0.0405, 0.0, 0.007, -pi / 2), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::shift_y, right - 0.0405, 0.0, 0.007, pi / 2), b));
  // At yaw 0 shift_y moves along world +y.
  const double top = b.center_y_m + b.inner_size_y_m / 2;
  EXPECT_TRUE(fingers_hit_wall(action(Primitive::shift_y, b.center_x_m, top - 0.0405, 0.007, 0.0), b));
  EXPECT_FALSE(fingers_hit_wall(action(Primitive::shift_y, b.center_x_m, top - 0.0415, 0.007, 0.0), b));
}

TEST(FingersHitWall, MarginIsConfigurable) {
  const BinGeometry b = bin0();
  const double left = b.center_x_m - b.inner_size_x_m / 2;
  const Action a = action(Primitive::grasp_050, left + 0.04, 0.0, 0.01, 0.0);  // fingers reach left + 0.005
  EXPECT_FALSE(fingers_hit_wall(a, b));
  EXPECT_FALSE(fingers_hit_wall(a, b, 0.0049));
  EXPECT_TRUE(fingers_hit_wall(a, b, 0.0051));
}

}  // namespace
}  // namespace pickahead
