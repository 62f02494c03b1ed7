// Grasps in controlled scenes: a lone cube, empty floor, two cubes at once.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "pickahead/robot/gripper.hpp"
#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;

// Friction grasps must hold with either friction cone (the default has changed between them).
class SimLoneCube : public ::testing::TestWithParam<std::string> {};

TEST_P(SimLoneCube, GraspAtItsCentreIsPickedAndPlacedInTheOtherBin) {
  SimConfig config = empty_scene_config();
  config.physics.cone = GetParam();
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(20240611);
  // Cube centres at least 4.5 cm from the inner walls: grasp_050's fingers reach 0.025 + 0.01 from the
  // centre along the closing direction and 0.01 across, 3.6 cm at any yaw.
  std::uniform_real_distribution<double> x_of(b.center_x_m - b.inner_size_x_m / 2 + 0.045,
                                              b.center_x_m + b.inner_size_x_m / 2 - 0.045);
  std::uniform_real_distribution<double> y_of(b.center_y_m - b.inner_size_y_m / 2 + 0.045,
                                              b.center_y_m + b.inner_size_y_m / 2 - 0.045);
  std::uniform_real_distribution<double> yaw_of(-pi, pi);
  constexpr int trials = 100;
  int held = 0, placed = 0;
  std::ostringstream failures;
  for (int trial = 0; trial < trials; ++trial) {
    robot.place_objects(0, {{make_object("block", rng), x_of(rng), y_of(rng), yaw_of(rng)}});
    const ObjectState cube = robot.objects().at(0);
    ASSERT_EQ(cube.bin, 0) << describe(cube);
    ASSERT_NEAR(cube.z, cube_size_m / 2, 0.001) << "the cube does not rest flat: " << describe(cube);
    const Action action = action_at(robot, 0, cube.x, cube.y, cube.yaw, Primitive::grasp_050);
    EXPECT_NEAR(action.pose.z, 0.01, 0.0015) << describe(action.pose);
    const Outcome outcome = robot.execute(action);
    ASSERT_FALSE(outcome.refused_collision) << describe(action.pose);
    EXPECT_FALSE(outcome.physics_reset);
    EXPECT_EQ(outcome.objects_lost, 0);
    const ObjectState after = robot.objects().at(0);
    if (outcome.reward == 1.0) {
      ++held;
      // Held between the fingers: the opening is the cube's width.
      EXPECT_NEAR(outcome.final_opening_m, cube_size_m, 0.003) << "trial " << trial;
      // A pick once it rests in the other bin. (With pyramidal cones, trial 74's cube left the fingers
      // moving at 0.5 m/s, the carry still ending, and came to rest on the far wall.)
      const bool in_other_bin = after.bin == 1 && after.z < robot.bin(1).wall_height_m;
      placed += in_other_bin ? 1 : 0;
      EXPECT_EQ(outcome.objects_moved_to_other_bin, in_other_bin ? 1 : 0)
          << "trial " << trial << ": " << describe(after);
      if (!in_other_bin) failures << "  trial " << trial << ": held, but came to rest at " << describe(after) << "\n";
    } else {
      EXPECT_EQ(outcome.reward, 0.0);
      EXPECT_EQ(outcome.objects_moved_to_other_bin, 0);
      failures << "  trial " << trial << ": " << describe(cube) << " -> " << describe(after) << ", opening "
               << outcome.final_opening_m << "\n";
    }
  }
  RecordProperty("held", held);
  RecordProperty("placed", placed);
  EXPECT_GE(held, 95) << "lone-cube grasps that failed:\n" << failures.str();
  EXPECT_GE(placed, 95) << "lone-cube grasps that failed:\n" << failures.str();
  EXPECT_EQ(robot.statistics().refused_actions, 0);
  EXPECT_EQ(robot.statistics().physics_resets, 0);
}

INSTANTIATE_TEST_SUITE_P(Cones, SimLoneCube, ::testing::Values("pyramidal", "elliptic"),
                         [](const auto& info) { return info.param; });

TEST(SimGrasp, GraspOnEmptyFloorFails) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  for (const Primitive p : {Primitive::grasp_025, Primitive::grasp_050, Primitive::grasp_086}) {
    const Action action = action_at(robot, 0, b.center_x_m + 0.01, b.center_y_m - 0.02, 0.7, p);
    EXPECT_NEAR(action.pose.z, ActionHeightRule{}.min_height_m, 1e-4);  // the floor rule: the minimum height
    const Outcome outcome = robot.execute(action);
    EXPECT_FALSE(outcome.refused_collision);
    EXPECT_EQ(outcome.reward, 0.0) << to_string(p);
    EXPECT_LT(outcome.final_opening_m, 0.004) << to_string(p);
    EXPECT_EQ(outcome.objects_moved_to_other_bin, 0);
  }
}

TEST(SimGrasp, GraspBesideACubeLeavesItInPlace) {
  // The same cube that is picked at its centre is not picked by a grasp 6 cm away.
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(3);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.3}});
  const ObjectState before = robot.objects().at(0);
  const Outcome miss = robot.execute(action_at(robot, 0, before.x, before.y + 0.06, 0.3, Primitive::grasp_050));
  EXPECT_EQ(miss.reward, 0.0);
  const ObjectState after = robot.objects().at(0);
  EXPECT_LT(distance_xy(before, after), 0.001) << describe(after);
  const Outcome hit = robot.execute(action_at(robot, 0, after.x, after.y, after.yaw, Primitive::grasp_050));
  EXPECT_EQ(hit.reward, 1.0);
  EXPECT_EQ(robot.objects().at(0).bin, 1);
}

// Two cubes touching along the closing direction of a gripper at yaw a, centred at (x, y).
void place_cube_pair(SimRobot& robot, std::mt19937_64& rng, double x, double y, double a) {
  const double half = cube_size_m / 2 + 0.0001;
  robot.place_objects(0, {{make_object("block", rng), x - half * std::cos(a), y - half * std::sin(a), a},
                          {make_object("block", rng), x + half * std::cos(a), y + half * std::sin(a), a}});
}

// A grasp like the `multiple` policy's: the widest opening across two cubes lifts both, and both count
// as picks once they rest in the other bin.
TEST(SimGrasp, TwoCubesSideBySideArePickedTogether) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0), target = robot.bin(1);
  std::mt19937_64 rng(11);
  for (const double a : {0.0, 0.6, -1.2}) {
    place_cube_pair(robot, rng, b.center_x_m + 0.01, b.center_y_m - 0.03, a);
    const auto cubes = robot.objects();
    ASSERT_EQ(cubes.size(), 2u);
    ASSERT_NEAR(distance_xy(cubes[0], cubes[1]), cube_size_m, 0.002) << "the cubes do not touch";
    const double x = (cubes[0].x + cubes[1].x) / 2, y = (cubes[0].y + cubes[1].y) / 2;
    const double yaw = std::atan2(cubes[1].y - cubes[0].y, cubes[1].x - cubes[0].x);
    const Action action = action_at(robot, 0, x, y, yaw, Primitive::grasp_086);
    EXPECT_NEAR(action.pose.z, 0.01, 0.0015);
    const Outcome outcome = robot.execute(action);
    EXPECT_EQ(outcome.reward, 1.0) << "yaw " << a;
    EXPECT_GT(outcome.final_opening_m, 0.035) << "yaw " << a;
    // Not the full 5 cm: squeezed 1.5 cm below their tops, the held pair tilts (opening 4.0-4.2 cm).
    EXPECT_LT(outcome.final_opening_m, 2 * cube_size_m + 0.003) << "yaw " << a;
    EXPECT_EQ(outcome.objects_moved_to_other_bin, 2) << "yaw " << a;
    EXPECT_EQ(outcome.objects_lost, 0) << "yaw " << a;
    for (const auto& cube : robot.objects()) {
      EXPECT_EQ(cube.bin, 1) << "yaw " << a << ": " << describe(cube);
      EXPECT_LT(cube.z, target.wall_height_m) << "yaw " << a << ": " << describe(cube);
    }
    EXPECT_EQ(robot.objects_in_bin(0), 0);
    EXPECT_EQ(robot.objects_in_bin(1), 2);
  }
}

// After a grasp the objects at rest that the gripper does not hold sleep (cheaper carrying). Woken and
// settled, none of them moves: nothing was frozen in the air or in the middle of falling over. Spheres,
// cylinders and thin boxes (mixed, novel) are the ones that start to roll or tip slowly.
struct RestingPile {
  const char* set;
  int count;
  std::uint64_t seed;
  Primitive primitive;
  int min_picked;  // the grasps aim at the centre and yaw of the highest object: fine for cubes only
  // Largest displacement of a sleeper when woken. Rods and tripods of novel piles (up to 12 cm long)
  // settle 2.6-3.3 mm further at their ends after a wake (under 2 degrees); before the wake rule frozen
  // tips and leaners fell 5-19 mm.
  double tolerance_m;
};

class SimGraspPile : public ::testing::TestWithParam<RestingPile> {};

TEST_P(SimGraspPile, ObjectsLeftInAPileRestWhereTheySleep) {
  const RestingPile pile = GetParam();
  SimRobot robot(pile_config(pile.set, pile.count, pile.seed));
  int grasps = 0;
  int picked = 0;
  double largest = 0.0;
  for (int attempt = 0; attempt < 40 && grasps < 12; ++attempt) {
    const auto best = grasp_highest_object(robot, 0, pile.primitive);
    if (!best) break;
    const Outcome outcome = robot.execute(*best);
    ASSERT_FALSE(outcome.physics_reset) << "grasp " << grasps;
    ++grasps;
    picked += outcome.reward > 0.0;
    const double moved = robot.settle_all_awake();
    largest = std::max(largest, moved);
    EXPECT_LT(moved, pile.tolerance_m) << pile.set << " seed " << pile.seed << ", grasp " << grasps << " at " << describe(best->pose);
  }
  RecordProperty("largest_displacement_mm", std::to_string(1000 * largest));
  EXPECT_GE(grasps, 10);
  EXPECT_GE(picked, pile.min_picked);
}

INSTANTIATE_TEST_SUITE_P(Piles, SimGraspPile,
                         ::testing::Values(RestingPile{"blocks", 40, 5, Primitive::grasp_050, 6, 0.002},
                                           RestingPile{"mixed", 25, 5, Primitive::grasp_070, 0, 0.002},
                                           RestingPile{"mixed", 25, 6, Primitive::grasp_070, 0, 0.002},
                                           RestingPile{"mixed", 25, 7, Primitive::grasp_070, 0, 0.002},
                                           RestingPile{"novel", 25, 6, Primitive::grasp_070, 0, 0.004},
                                           RestingPile{"novel", 25, 8, Primitive::grasp_070, 0, 0.004}),
                         [](const auto& info) { return std::string(info.param.set) + "_" + std::to_string(info.param.seed); });

// A blow-up is undone and does not come back: in a novel scene a rod spun about its own axis just above
// the blow-up bound when an action began; the restore used to put that spin back, and every later action
// of the scene blew up at its first step.
TEST(SimRecovery, ABlowUpIsUndoneWithTheObjectsAtRest) {
  SimConfig config = empty_scene_config();
  config.physics.max_object_angular_speed_rad_per_s = 200.0;  // the bound of that scene
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(7);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m - 0.04, b.center_y_m - 0.08, 0.0},
                          {make_object("block", rng), b.center_x_m + 0.02, b.center_y_m + 0.06, 0.3}});
  const auto before = robot.objects();
  const double bound_rad_per_s = config.physics.max_object_angular_speed_rad_per_s;
  // Far above the bound: in its first step on the stiff floor contact the cube loses more than half of
  // a spin of 250 rad/s.
  robot.set_object_velocity(0, {0, 0, 0, 0, 0, 10 * bound_rad_per_s});
  const Action grasp = action_at(robot, 0, before[1].x, before[1].y, before[1].yaw, Primitive::grasp_050);
  const Outcome blown = robot.execute(grasp);
  ASSERT_TRUE(blown.physics_reset);
  const auto restored = robot.objects();
  ASSERT_EQ(restored.size(), before.size());
  // Positions as objects() reports them (the body frames of the last step: one step of resting
  // contact, some micrometres, behind the restored state).
  constexpr double tolerance_m = 1e-4;
  for (std::size_t i = 0; i < before.size(); ++i) {
    EXPECT_NEAR(restored[i].x, before[i].x, tolerance_m) << i;
    EXPECT_NEAR(restored[i].y, before[i].y, tolerance_m) << i;
    EXPECT_NEAR(restored[i].z, before[i].z, tolerance_m) << i;
  }
  const Outcome again = robot.execute(grasp);
  EXPECT_FALSE(again.physics_reset) << "the restore kept the spin";
  EXPECT_GT(again.reward, 0.5);
  EXPECT_THROW(robot.set_object_velocity(2, {}), std::out_of_range);
}

// The blow-up bounds are the configured ones, on the object's speed and on its rate of turn: a cube set
// moving a quarter faster undoes the action, one a quarter slower does not.
TEST(SimRecovery, TheBlowUpBoundsAreTheConfiguredOnes) {
  SimConfig config = empty_scene_config();
  config.physics.max_object_speed_m_per_s = 2.0;
  config.physics.max_object_angular_speed_rad_per_s = 30.0;
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(4);
  struct Case {
    const char* what;
    std::array<double, 6> velocity;  // as set_object_velocity takes it
    bool blows_up;
  };
  const Case cases[] = {
      {"tossed up at 2.5 m/s", {0, 0, 2.5, 0, 0, 0}, true},
      {"tossed up at 1.5 m/s", {0, 0, 1.5, 0, 0, 0}, false},
      {"slid at 1.6 m/s along x and y (2.26 m/s)", {1.6, 1.6, 0, 0, 0, 0}, true},
      // Spun while tossed up at 1 m/s: in the air, friction does not slow the turn (on the floor it took
      // 2.5 rad/s off in the first step).
      {"spun at 37.5 rad/s", {0, 0, 1.0, 0, 0, 37.5}, true},
      {"spun at 22.5 rad/s", {0, 0, 1.0, 0, 0, 22.5}, false},
  };
  for (const Case& c : cases) {
    robot.place_objects(0, {{make_object("block", rng), b.center_x_m - 0.04, b.center_y_m - 0.08, 0.0}});
    robot.set_object_velocity(0, c.velocity);
    // A grasp on the empty floor, away from the cube, which is simulated meanwhile.
    const Outcome outcome =
        robot.execute(action_at(robot, 0, b.center_x_m + 0.04, b.center_y_m + 0.08, 0.0, Primitive::grasp_050));
    EXPECT_EQ(outcome.physics_reset, c.blows_up) << c.what;
  }
}

}  // namespace
}  // namespace pickahead::sim
