// Refused actions and the robot-time model.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;

Action make_action(Primitive p, double x, double y, double z, double a) {
  Action action;
  action.primitive = p;
  action.pose = {x, y, z, a};
  return action;
}

TEST(SimRefusal, FingersThatWouldHitAWallAreRefusedAtNoCost) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(2);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.0}});
  const auto before = robot.objects();
  const long long steps = robot.statistics().physics_steps;
  const double inner_left = b.center_x_m - b.inner_size_x_m / 2;
  // grasp_086 1 cm inside the -x wall at yaw 0: its -x finger (0.043..0.053 from the centre) is in the wall.
  const Outcome outcome = robot.execute(make_action(Primitive::grasp_086, inner_left + 0.01, 0.0, 0.01, 0.0));
  EXPECT_TRUE(outcome.refused_collision);
  EXPECT_EQ(outcome.reward, 0.0);
  EXPECT_EQ(outcome.robot_time_s, 0.0);
  EXPECT_EQ(robot.robot_time_s(), 0.0);
  EXPECT_EQ(robot.statistics().refused_actions, 1);
  EXPECT_EQ(robot.statistics().physics_steps, steps) << "a refused action is not simulated";
  const auto after = robot.objects();
  EXPECT_EQ(after[0].x, before[0].x);
  EXPECT_EQ(after[0].y, before[0].y);

  // The same along the y walls (yaw pi/2 turns the closing direction onto world y) ...
  const double inner_top = b.center_y_m + b.inner_size_y_m / 2;
  EXPECT_TRUE(robot.execute(make_action(Primitive::grasp_070, b.center_x_m, inner_top - 0.02, 0.01, pi / 2))
                  .refused_collision);
  // ... and for a shift whose motion ends in the +x wall (fingers 1.5 cm inside at the start).
  const double inner_right = b.center_x_m + b.inner_size_x_m / 2;
  EXPECT_TRUE(robot.execute(make_action(Primitive::shift_x, inner_right - 0.025, 0.0, 0.007, 0.0)).refused_collision);
  EXPECT_EQ(robot.statistics().refused_actions, 3);
  EXPECT_EQ(robot.robot_time_s(), 0.0);
  EXPECT_EQ(robot.statistics().physics_steps, steps);
}

TEST(SimRefusal, ActionsClearOfTheWallsAreExecuted) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  const double inner_left = b.center_x_m - b.inner_size_x_m / 2;
  const double inner_right = b.center_x_m + b.inner_size_x_m / 2;
  const RobotTimeModel& t = robot.time_model();
  // Same place as the refused grasp, but above the walls.
  Outcome o = robot.execute(make_action(Primitive::grasp_086, inner_left + 0.01, 0.0, 0.09, 0.0));
  EXPECT_FALSE(o.refused_collision);
  EXPECT_EQ(o.robot_time_s, t.grasp_s);
  // grasp_086 at yaw pi/2 near the -x wall: the fingers are along y, 1 cm wide: clear of the wall.
  o = robot.execute(make_action(Primitive::grasp_086, inner_left + 0.02, 0.0, 0.01, pi / 2));
  EXPECT_FALSE(o.refused_collision);
  // The shift that was refused towards the +x wall is fine away from it (yaw pi: along world -x).
  o = robot.execute(make_action(Primitive::shift_x, inner_right - 0.025, 0.0, 0.007, pi));
  EXPECT_FALSE(o.refused_collision);
  EXPECT_EQ(robot.statistics().refused_actions, 0);
  EXPECT_EQ(robot.robot_time_s(), 2 * t.grasp_s + t.shift_s);
}

TEST(SimRobotTime, EachActionCostsItsModelTime) {
  SimConfig config = empty_scene_config();
  config.time.image_s = 0.25;
  config.time.grasp_s = 1.5;
  config.time.shift_s = 0.75;
  SimRobot robot(config);
  EXPECT_EQ(robot.robot_time_s(), 0.0) << "building the scene is free";
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(9);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.4},
                          {make_object("block", rng), b.center_x_m, b.center_y_m + 0.08, 0.0}});
  EXPECT_EQ(robot.robot_time_s(), 0.0) << "placing objects is free";
  robot.render_depth(0, true);
  robot.take_color_image(0);
  EXPECT_EQ(robot.robot_time_s(), 0.0) << "ground-truth and colour images are free";

  robot.take_image(0);
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 0.25);
  robot.take_image(1);
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 0.5);

  const ObjectState cube = robot.objects().at(0);
  Outcome o = robot.execute(action_at(robot, 0, cube.x, cube.y, cube.yaw, Primitive::grasp_050));
  EXPECT_EQ(o.reward, 1.0);
  EXPECT_EQ(o.robot_time_s, 1.5);
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 2.0);

  o = robot.execute(action_at(robot, 0, b.center_x_m + 0.04, b.center_y_m - 0.08, 0.0, Primitive::grasp_025));
  EXPECT_EQ(o.reward, 0.0);
  EXPECT_EQ(o.robot_time_s, 1.5) << "a failed grasp costs as much";
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 3.5);

  const ObjectState other = robot.objects().at(1);
  o = robot.execute(action_at(robot, 0, other.x - 0.024, other.y, 0.0, Primitive::shift_x));
  EXPECT_EQ(o.robot_time_s, 0.75);
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 4.25);
  o = robot.execute(action_at(robot, 0, other.x, other.y - 0.05, 0.0, Primitive::shift_y));
  EXPECT_EQ(o.robot_time_s, 0.75);
  EXPECT_DOUBLE_EQ(robot.robot_time_s(), 5.0);
  EXPECT_EQ(&robot.time_model(), &robot.config().time);
  EXPECT_EQ(robot.time_model().grasp_s, 1.5);
}

}  // namespace
}  // namespace pickahead::sim
