// The pick count: an object counts once it rests inside the other bin, not when the fingers open.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;

// A heavy fixture of one geom, `size_x` by `size_y` and at most `height_m` high: a falling cube does not
// move it.
ObjectSpec fixture(const std::string& family, const GeomSpec& geom, double size_x_m, double size_y_m,
                   double height_m) {
  ObjectSpec object;
  object.family = family;
  object.geoms = {geom};
  object.density_kg_per_m3 = 20000.0;
  object.bounding_radius_m = std::hypot(size_x_m / 2, size_y_m / 2, height_m);
  object.bounding_box_volume_m3 = size_x_m * size_y_m * height_m;
  return object;
}

// A prism whose top slopes from `high_m` at -x down to `low_m` at +x.
ObjectSpec ramp(double size_x_m, double size_y_m, double high_m, double low_m) {
  const double hx = size_x_m / 2, hy = size_y_m / 2;
  GeomSpec prism;
  prism.shape = GeomShape::mesh;
  prism.mesh_vertices = {-hx, -hy, 0, -hx, hy, 0, hx, -hy, 0, hx, hy, 0,
                         -hx, -hy, high_m, -hx, hy, high_m, hx, -hy, low_m, hx, hy, low_m};
  return fixture("ramp", prism, size_x_m, size_y_m, high_m);
}

// A box standing on the floor. (Not a mesh: MuJoCo 2.2.2 gives one contact between a mesh and a cube,
// which then does not rest flat on it.)
ObjectSpec pedestal(double size_x_m, double size_y_m, double height_m) {
  GeomSpec box;
  box.shape = GeomShape::box;
  box.size = {size_x_m / 2, size_y_m / 2, height_m / 2};
  return fixture("pedestal", box, size_x_m, size_y_m, height_m);
}

// A cube in bin 0 4 cm inside its +x wall; a grasp across it (closing along y) releases it above the
// same place of bin 1.
struct CubeToCarry {
  SimRobot::Placement placement;
  double release_x_m = 0;  // where the fingers open, above bin 1
};

CubeToCarry cube_near_the_plus_x_wall(const SimRobot& robot, std::mt19937_64& rng) {
  const BinGeometry from = robot.bin(0), to = robot.bin(1);
  const double inset_x = from.inner_size_x_m / 2 - 0.04;
  return {{make_object("block", rng), from.center_x_m + inset_x, from.center_y_m, 0.0}, to.center_x_m + inset_x};
}

// Grasps the cube (object 0) across, expects it held and carried off with these counts and its final
// bin (-1: none); returns where it rests.
ObjectState carry_cube(SimRobot& robot, int expected_picks, int expected_lost, int expected_bin) {
  const ObjectState cube = robot.objects().at(0);
  const Outcome outcome =
      robot.execute(action_at(robot, 0, cube.x, cube.y, cube.yaw + pi / 2, Primitive::grasp_050));
  EXPECT_EQ(outcome.reward, 1.0) << "the cube was not held";
  EXPECT_EQ(outcome.objects_moved_to_other_bin, expected_picks);
  EXPECT_EQ(outcome.objects_lost, expected_lost);
  const ObjectState after = robot.objects().at(0);
  EXPECT_EQ(after.bin, expected_bin) << describe(after);
  return after;
}

// Low friction lets a cube slide down a 30 degree slope; the fingers (friction 1.2) still hold it.
SimConfig slippery_config() {
  SimConfig config = empty_scene_config();
  config.physics.object_friction = 0.3;
  return config;
}

TEST(SimPicks, ACubeReleasedAboveTheOtherBinIsAPick) {
  // The control for the cases below: the same cube and grasp without anything in bin 1.
  SimRobot robot(slippery_config());
  std::mt19937_64 rng(21);
  robot.place_objects(0, {cube_near_the_plus_x_wall(robot, rng).placement});
  const ObjectState cube = carry_cube(robot, /*expected_picks=*/1, /*expected_lost=*/0, /*expected_bin=*/1);
  EXPECT_NEAR(cube.z, cube_size_m / 2, 0.002) << describe(cube);
}

TEST(SimPicks, ACubeThatSlidesOutOfTheOtherBinIsLostNotPicked) {
  // A ramp in bin 1 against its +x wall, its low edge above the wall top: the released cube lands on
  // the slope, slides over the wall and falls to the floor outside. When the fingers open it is above
  // bin 1 (where the old count, 0.02 s later, saw a pick).
  SimRobot robot(slippery_config());
  std::mt19937_64 rng(21);
  const CubeToCarry carry = cube_near_the_plus_x_wall(robot, rng);
  const BinGeometry to = robot.bin(1);
  const double ramp_length_m = 0.06, wall_x = to.center_x_m + to.inner_size_x_m / 2;
  ASSERT_LT(wall_x - ramp_length_m, carry.release_x_m) << "the cube must fall onto the ramp";
  robot.place_objects({carry.placement,
                       {ramp(ramp_length_m, 0.08, 0.11, to.wall_height_m + 0.007), wall_x - ramp_length_m / 2 - 0.001,
                        to.center_y_m, 0.0}});
  const ObjectState cube = carry_cube(robot, /*expected_picks=*/0, /*expected_lost=*/1, /*expected_bin=*/-1);
  EXPECT_GT(cube.x, wall_x + to.wall_thickness_m) << describe(cube);
  EXPECT_EQ(robot.objects().at(1).bin, 1) << "the ramp stays: " << describe(robot.objects().at(1));
  // The next action drops the cube back into its bin; it is not counted as lost again.
  const Outcome next = robot.execute(action_at(robot, 0, robot.bin(0).center_x_m, 0.0, 0.0, Primitive::grasp_025));
  EXPECT_EQ(next.objects_lost, 0);
  EXPECT_EQ(robot.statistics().objects_lost, 1);
  EXPECT_EQ(robot.objects().at(0).bin, 0);
}

TEST(SimPicks, ACubeRestingAboveTheWallTopIsNoPick) {
  // A block taller than the walls stands under the release point in bin 1: the cube comes to rest on
  // it, over the bin but not in it.
  SimRobot robot(empty_scene_config());
  std::mt19937_64 rng(22);
  const CubeToCarry carry = cube_near_the_plus_x_wall(robot, rng);
  const BinGeometry to = robot.bin(1);
  robot.place_objects({carry.placement, {pedestal(0.06, 0.06, to.wall_height_m + 0.02), carry.release_x_m,
                                          to.center_y_m, 0.0}});
  const ObjectState cube = carry_cube(robot, /*expected_picks=*/0, /*expected_lost=*/0, /*expected_bin=*/1);
  EXPECT_GT(cube.z, to.wall_height_m) << describe(cube);
}

}  // namespace
}  // namespace pickahead::sim
