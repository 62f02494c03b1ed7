// The arranged scene row3 (the paper's IV-D): three cubes in a row against a side wall of bin 0, none
// of which can be grasped first.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "pickahead/sim/arranged_scenes.hpp"
#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;

SimConfig row3_config(std::uint64_t seed) {
  SimConfig config;
  config.scene.object_set = std::string(row3_scene_name);
  config.seed = seed;
  return config;
}

// Half extent of a 2.5 cm cube along world x (or y) at yaw `yaw`.
double cube_half_extent(double yaw) { return cube_size_m / 2 * (std::abs(std::cos(yaw)) + std::abs(std::sin(yaw))); }

TEST(SimRow3, IsAValidObjectSetWhoseCountIsIgnored) {
  const SimConfig c = SimConfig::from_json(nlohmann::json::parse(R"({"scene": {"object_set": "row3", "object_count": 40}})"));
  EXPECT_EQ(c.scene.object_set, "row3");
  SimRobot robot(c);
  EXPECT_EQ(robot.objects().size(), 3u);
  EXPECT_EQ(robot.config().scene.object_count, 3);
}

TEST(SimRow3, CubesSettleInARowTouchingEachOtherAndTheWall) {
  std::set<double> first_yaws;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    SimRobot robot(row3_config(seed));
    const BinGeometry b = robot.bin(0);
    std::mt19937_64 rng(seed);  // the robot's generator, whose first numbers placed the row
    const std::vector<SimRobot::Placement> placements = row3_placements(b, rng);
    const std::vector<ObjectState> cubes = robot.objects();
    ASSERT_EQ(cubes.size(), 3u);
    const double wall_x = b.center_x_m - b.inner_size_x_m / 2;
    const std::string in_seed = "seed " + std::to_string(seed) + ", cube ";
    for (std::size_t i = 0; i < cubes.size(); ++i) {
      const ObjectState& c = cubes[i];
      EXPECT_EQ(c.family, "block");
      EXPECT_EQ(c.bin, 0) << in_seed << i << ": " << describe(c);
      EXPECT_NEAR(c.x, placements[i].x, 0.001) << in_seed << i << ": " << describe(c);
      EXPECT_NEAR(c.y, placements[i].y, 0.001) << in_seed << i << ": " << describe(c);
      EXPECT_NEAR(c.yaw, placements[i].yaw, 0.01) << in_seed << i << ": " << describe(c);
      EXPECT_NEAR(c.z, cube_size_m / 2, 0.0005) << in_seed << i << " does not rest flat: " << describe(c);
      EXPECT_LE(std::abs(c.yaw), row3_max_yaw_rad + 0.01) << in_seed << i;
      // The face towards the wall (of the cube's bounding square) touches it.
      const double wall_gap = c.x - cube_half_extent(c.yaw) - wall_x;
      EXPECT_GT(wall_gap, -0.0005) << in_seed << i << ": " << describe(c);
      EXPECT_LT(wall_gap, 0.0015) << in_seed << i << ": " << describe(c);
    }
    for (std::size_t i = 0; i + 1 < cubes.size(); ++i) {
      EXPECT_LT(cubes[i].y, cubes[i + 1].y) << "seed " << seed << ": cubes in order of y";
      const double gap = cubes[i + 1].y - cube_half_extent(cubes[i + 1].yaw) - cubes[i].y - cube_half_extent(cubes[i].yaw);
      EXPECT_GT(gap, -0.0005) << in_seed << i << " and its neighbour overlap";
      EXPECT_LT(gap, 0.0015) << in_seed << i << " and its neighbour do not touch";
      EXPECT_NEAR(distance_xy(cubes[i], cubes[i + 1]), cube_size_m, 0.002) << in_seed << i;
    }
    EXPECT_NEAR(cubes[1].y, b.center_y_m, row3_max_shift_m + 0.002) << "seed " << seed << ": the row is centred";
    EXPECT_LT(robot.settle_all_awake(), 0.0005) << "seed " << seed << ": a cube slept unsupported";
    first_yaws.insert(placements[0].yaw);
  }
  EXPECT_EQ(first_yaws.size(), 5u) << "the seed should change the jitter";
}

// Across the row (closing direction along x, against the wall) one finger would have to go into the
// wall; along it, the fingers meet the neighbours: the height rule puts them on the neighbours' tops
// (at the cube's centre its jaw patches also reach the wall's top, 4 mm away from the wall they do not).
TEST(SimRow3, TheMiddleCubeCannotBeGraspedFirst) {
  SimRobot robot(row3_config(1));
  const auto start = robot.save_state();
  const std::uint64_t start_hash = robot.state_hash();
  const ObjectState middle = robot.objects().at(1);
  for (const Primitive grasp : {Primitive::grasp_025, Primitive::grasp_050, Primitive::grasp_070, Primitive::grasp_086}) {
    const std::string name(to_string(grasp));
    for (const double a : {middle.yaw, middle.yaw + pi}) {
      const Outcome across = robot.execute(action_at(robot, 0, middle.x, middle.y, a, grasp));
      EXPECT_TRUE(across.refused_collision || (across.reward == 0.0 && across.objects_moved_to_other_bin == 0))
          << name << " across the row at yaw " << a << ": reward " << across.reward;
      robot.restore_state(*start);
    }
    if (grasp == Primitive::grasp_086) continue;  // wider than the row: it takes all three (see the report)
    for (const double off_wall : {0.0, 0.004}) {
      const std::string along_name = name + " along the row, " + std::to_string(off_wall) + " m off the centre";
      const Action action = action_at(robot, 0, middle.x + off_wall, middle.y, middle.yaw + pi / 2, grasp);
      // The rule's clearance over the lower jaw patch is 0 (action_height.hpp): the tips at the
      // neighbours' tops, within a millimetre of the measured depth.
      EXPECT_GT(action.pose.z, cube_size_m - 0.001) << along_name << ": the fingers should stay on the neighbours";
      const Outcome along = robot.execute(action);
      EXPECT_FALSE(along.refused_collision) << along_name;
      EXPECT_EQ(along.reward, 0.0) << along_name << " held something, opening " << along.final_opening_m;
      EXPECT_EQ(along.objects_moved_to_other_bin, 0) << along_name;
      EXPECT_EQ(robot.objects_in_bin(0), 3) << along_name;
      robot.restore_state(*start);
      EXPECT_EQ(robot.state_hash(), start_hash);
    }
  }
}

}  // namespace
}  // namespace pickahead::sim
