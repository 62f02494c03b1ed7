// Fidelity of the simulated arm and contacts to the real one (docs/simulation.md, "Motions"): stiff
// contacts, descents that stop on the contact force, fingers at a hand's speed, edge grasps that slip,
// shifts that drag, releases at rest.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
constexpr double pi = std::numbers::pi;
constexpr double contact_bound_at_rest_m = 0.0002;
constexpr double contact_bound_in_action_m = 0.001;
constexpr double force_overshoot_bound_n = 3.0;

// Two cubes touching side by side along x in the middle of bin 0, both at yaw 0.
struct TwoCubes {
  SimRobot robot{empty_scene_config()};
  BinGeometry bin = robot.bin(0);
  TwoCubes() {
    std::mt19937_64 rng(5);
    robot.place_objects(0, {{make_object("block", rng), bin.center_x_m, bin.center_y_m, 0.0},
                            {make_object("block", rng), bin.center_x_m + cube_size_m + 0.0005, bin.center_y_m, 0.0}});
  }
};

TEST(SimContacts, ObjectsRestWithoutSinking) {
  TwoCubes scene;
  for (const ObjectState& cube : scene.robot.objects()) EXPECT_NEAR(cube.z, cube_size_m / 2, contact_bound_at_rest_m);
  EXPECT_LT(scene.robot.deepest_penetration_m(), contact_bound_at_rest_m);
  for (const char* set : {"blocks", "mixed"}) {
    SimRobot pile(pile_config(set, std::string(set) == "blocks" ? 40 : 25, 3));
    EXPECT_LT(pile.deepest_penetration_m(), contact_bound_at_rest_m) << set;
  }
}

// A grasp of the first cube closing along x: one finger comes down on the neighbour's top. The descent
// stops there on the force (the arm does not press the neighbour into the floor), so the other finger
// closes at the top edge of the first cube, and the grasp fails.
TEST(SimDescent, StopsOnTheForceWhenAFingerLandsOnANeighbour) {
  TwoCubes scene;
  const PhysicsConfig& physics = scene.robot.config().physics;
  const ObjectState first = scene.robot.objects().at(0);
  for (const Primitive grasp : {Primitive::grasp_025, Primitive::grasp_050}) {
    const auto start = scene.robot.save_state();
    const Action action = action_at(scene.robot, 0, first.x, first.y, 0.0, grasp);
    ASSERT_LT(action.pose.z, cube_size_m - 0.005) << "the rule should aim below the neighbour's top";
    const Outcome outcome = scene.robot.execute(action);
    const ActionTrace& trace = scene.robot.last_action_trace();
    const std::string name(to_string(grasp));
    EXPECT_TRUE(trace.descent_stopped_by_force) << name;
    EXPECT_GT(trace.descent_stop_force_n, physics.grasp_stop_force_n) << name;
    EXPECT_LE(trace.descent_peak_force_n, physics.grasp_stop_force_n + force_overshoot_bound_n) << name;
    EXPECT_GT(trace.descent_stop_z_m, cube_size_m - contact_bound_in_action_m) << name << ": stopped on the top";
    EXPECT_LT(trace.deepest_penetration_m, contact_bound_in_action_m) << name;
    EXPECT_EQ(outcome.reward, 0.0) << name << ": held by its top edge, opening " << outcome.final_opening_m;
    scene.robot.restore_state(*start);
  }
}

TEST(SimDescent, EndsAtTheComputedHeightInFreeSpace) {
  TwoCubes scene;
  const ObjectState first = scene.robot.objects().at(0);
  // Closing along y: both fingers come down beside the row, nothing under them.
  const Action action = action_at(scene.robot, 0, first.x, first.y, pi / 2, Primitive::grasp_050);
  const Outcome outcome = scene.robot.execute(action);
  const ActionTrace& trace = scene.robot.last_action_trace();
  EXPECT_FALSE(trace.descent_stopped_by_force);
  EXPECT_NEAR(trace.descent_stop_z_m, action.pose.z, 0.001);
  EXPECT_GT(outcome.reward, 0.5);
  EXPECT_EQ(outcome.objects_moved_to_other_bin, 1);
}

TEST(SimFingers, CloseAtTheHandsSpeedAndReleaseAtRest) {
  TwoCubes scene;
  const PhysicsConfig& physics = scene.robot.config().physics;
  const ObjectState first = scene.robot.objects().at(0);
  const Outcome outcome = scene.robot.execute(action_at(scene.robot, 0, first.x, first.y, pi / 2, Primitive::grasp_086));
  const ActionTrace& trace = scene.robot.last_action_trace();
  ASSERT_GT(outcome.reward, 0.5);
  // Each finger moves at half the opening's speed; the servo overshoots it a little when it starts.
  EXPECT_LT(trace.finger_peak_speed_m_per_s, 0.75 * physics.finger_speed_m_per_s);
  EXPECT_GT(trace.finger_peak_speed_m_per_s, 0.25 * physics.finger_speed_m_per_s);
  EXPECT_LT(trace.release_speed_m_per_s, 0.1);
  EXPECT_LT(trace.deepest_penetration_m, contact_bound_in_action_m);
  EXPECT_EQ(outcome.objects_lost, 0);
}

// Fingertips `depth_m` below the top of a lone cube, closing on it at the cube's yaw with a little
// jitter in position and yaw: how many of `trials` grasps lift it.
int edge_grasps_that_lift(double depth_m, int trials) {
  int lifted = 0;
  for (int t = 0; t < trials; ++t) {
    SimRobot robot(empty_scene_config(static_cast<std::uint64_t>(t + 1)));
    const BinGeometry b = robot.bin(0);
    std::mt19937_64 rng(static_cast<std::uint64_t>(t));
    std::uniform_real_distribution<double> offset(-0.003, 0.003), turn(-0.05, 0.05);
    robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, turn(rng)}});
    const ObjectState cube = robot.objects().at(0);
    Action action;
    action.bin = 0;
    action.primitive = Primitive::grasp_050;
    action.pose = {cube.x + offset(rng), cube.y + offset(rng), cube.z + cube_size_m / 2 - depth_m, cube.yaw + turn(rng)};
    lifted += robot.execute(action).reward > 0.5 ? 1 : 0;
  }
  return lifted;
}

TEST(SimEdgeGrasps, TwoMillimetresBelowTheTopSlipOffTenHold) {
  constexpr int trials = 10;
  EXPECT_LE(edge_grasps_that_lift(0.002, trials), 1) << "fingertips 2 mm below the top";
  EXPECT_EQ(edge_grasps_that_lift(0.010, trials), trials) << "fingertips 10 mm below the top";
}

// A shift whose closed fingers come down on the first cube's top drags it; one that starts beside the
// cube pushes it by its side. Neither goes into the floor.
TEST(SimShiftContact, DragsACubeFromItsTopAndPushesItBySide) {
  TwoCubes scene;
  const auto start = scene.robot.save_state();
  const ObjectState first = scene.robot.objects().at(0);
  {
    // shift_y at yaw 0 moves along +y, away from nothing: the neighbour is along x.
    const Action on_top = action_at(scene.robot, 0, first.x, first.y, 0.0, Primitive::shift_y);
    scene.robot.execute(on_top);
    const ActionTrace& trace = scene.robot.last_action_trace();
    scene.robot.take_image(0);
    const ObjectState after = scene.robot.objects().at(0);
    EXPECT_TRUE(trace.descent_stopped_by_force) << "the fingers should stop on the top";
    EXPECT_GT(trace.descent_stop_z_m, cube_size_m - contact_bound_in_action_m);
    EXPECT_GE(after.y - first.y, 0.015) << describe(first) << " -> " << describe(after);
    EXPECT_LT(trace.deepest_penetration_m, contact_bound_in_action_m);
  }
  scene.robot.restore_state(*start);
  {
    // Started 2.4 cm behind the cube: the closed fingers (2 cm along y) start 1.5 mm from its face.
    const Action beside = action_at(scene.robot, 0, first.x, first.y - 0.024, 0.0, Primitive::shift_y);
    scene.robot.execute(beside);
    const ActionTrace& trace = scene.robot.last_action_trace();
    scene.robot.take_image(0);
    const ObjectState after = scene.robot.objects().at(0);
    EXPECT_GE(trace.descent_stop_z_m, 0.0) << "the fingers went into the floor";
    EXPECT_GE(after.y - first.y, 0.025) << describe(first) << " -> " << describe(after);
    EXPECT_LT(after.y - first.y, 0.035) << describe(first) << " -> " << describe(after);
    EXPECT_NEAR(after.z, cube_size_m / 2, 0.001) << "pushed, not tipped";
  }
}

}  // namespace
}  // namespace pickahead::sim
