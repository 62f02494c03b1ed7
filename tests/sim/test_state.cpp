// Saved states: after restore_state the simulation goes on exactly as from the moment it was saved
// (physics, sleeping objects, robot time, the sensor model's random numbers, statistics).

#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;

SimConfig noisy_pile_config(std::uint64_t seed) {
  SimConfig config = pile_config("blocks", 20, seed);
  config.camera.sensor_model = true;  // take_image draws from the scene's random generator
  return config;
}

// A shift through the highest object's centre along one of its sides whose sweep clears the walls.
std::optional<Action> shift_highest_object(SimRobot& robot) {
  auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_050);
  if (!grasp) return std::nullopt;
  for (int quarter = 0; quarter < 4; ++quarter) {
    const double a = grasp->pose.a + quarter * std::numbers::pi / 2;
    Action shift = action_at(robot, 0, grasp->pose.x, grasp->pose.y, a, Primitive::shift_x);
    if (!fingers_hit_wall(shift, robot.bin(0))) return shift;
  }
  return std::nullopt;
}

// Everything one can observe around an action: the image before it, its outcome, the objects afterwards
// and the next image.
struct Observation {
  std::vector<float> image_before;
  Outcome outcome;
  std::vector<ObjectState> objects;
  std::vector<float> image;
  double robot_time_s = 0.0;
};

Observation act_and_look(SimRobot& robot, const Action& action) {
  Observation o;
  o.image_before = robot.take_image(0).data();
  o.outcome = robot.execute(action);
  o.objects = robot.objects();
  o.image = robot.take_image(0).data();
  o.robot_time_s = robot.robot_time_s();
  return o;
}

void expect_identical(const Observation& a, const Observation& b, const std::string& what) {
  EXPECT_TRUE(a.image_before == b.image_before) << what << ": the images before the action differ";
  EXPECT_EQ(a.outcome.reward, b.outcome.reward) << what;
  EXPECT_EQ(a.outcome.refused_collision, b.outcome.refused_collision) << what;
  EXPECT_EQ(a.outcome.final_opening_m, b.outcome.final_opening_m) << what;
  EXPECT_EQ(a.outcome.objects_moved_to_other_bin, b.outcome.objects_moved_to_other_bin) << what;
  EXPECT_EQ(a.outcome.objects_lost, b.outcome.objects_lost) << what;
  EXPECT_EQ(a.outcome.physics_reset, b.outcome.physics_reset) << what;
  EXPECT_EQ(a.outcome.robot_time_s, b.outcome.robot_time_s) << what;
  ASSERT_EQ(a.objects.size(), b.objects.size()) << what;
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].x, b.objects[i].x) << what << ", object " << i;
    EXPECT_EQ(a.objects[i].y, b.objects[i].y) << what << ", object " << i;
    EXPECT_EQ(a.objects[i].z, b.objects[i].z) << what << ", object " << i;
    EXPECT_EQ(a.objects[i].yaw, b.objects[i].yaw) << what << ", object " << i;
    EXPECT_EQ(a.objects[i].bin, b.objects[i].bin) << what << ", object " << i;
  }
  EXPECT_TRUE(a.image == b.image) << what << ": the images differ";
  EXPECT_EQ(a.robot_time_s, b.robot_time_s) << what;
}

TEST(SimState, RestoreGivesBackTheSavedStateExactly) {
  SimRobot robot(noisy_pile_config(3));
  robot.take_image(0);
  const auto state = robot.save_state();
  ASSERT_NE(state, nullptr);
  const std::uint64_t hash = robot.state_hash();
  EXPECT_EQ(robot.state_hash(), hash) << "the hash must not change the state";
  const double time = robot.robot_time_s();
  const SimStatistics statistics = robot.statistics();
  const std::vector<ObjectState> objects = robot.objects();

  for (int k = 0; k < 3; ++k) {
    const auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_050);
    ASSERT_TRUE(grasp.has_value()) << "grasp " << k;
    robot.execute(*grasp);
  }
  const auto shift = shift_highest_object(robot);
  ASSERT_TRUE(shift.has_value());
  robot.execute(*shift);
  robot.take_image(0);
  ASSERT_NE(robot.state_hash(), hash) << "four actions and an image should change the state";
  ASSERT_NE(robot.robot_time_s(), time);

  robot.restore_state(*state);
  EXPECT_EQ(robot.state_hash(), hash);
  EXPECT_EQ(robot.robot_time_s(), time);
  EXPECT_EQ(robot.statistics().physics_steps, statistics.physics_steps);
  const std::vector<ObjectState> restored = robot.objects();
  ASSERT_EQ(restored.size(), objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    EXPECT_EQ(restored[i].x, objects[i].x) << i;
    EXPECT_EQ(restored[i].y, objects[i].y) << i;
    EXPECT_EQ(restored[i].z, objects[i].z) << i;
  }
  // A state may be restored again, and another state of the same scene in between.
  const auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_070);
  ASSERT_TRUE(grasp.has_value());
  robot.execute(*grasp);
  const auto later = robot.save_state();
  const std::uint64_t later_hash = robot.state_hash();
  robot.restore_state(*state);
  EXPECT_EQ(robot.state_hash(), hash);
  robot.restore_state(*later);
  EXPECT_EQ(robot.state_hash(), later_hash);
}

TEST(SimState, ActionsAfterARestoreRepeatExactly) {
  SimRobot robot(noisy_pile_config(11));
  const auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_050);
  ASSERT_TRUE(grasp.has_value());
  // Saved straight after the scene was built (not settled by an action: the image settles first) and
  // after an action (settled: the image does not).
  for (const bool after_an_action : {false, true}) {
    const std::string when = after_an_action ? "after an action" : "after the scene was built";
    if (after_an_action) robot.execute(*grasp);
    const auto state = robot.save_state();
    const auto first_grasp = grasp_highest_object(robot, 0, Primitive::grasp_070);
    ASSERT_TRUE(first_grasp.has_value());
    const Observation first = act_and_look(robot, *first_grasp);
    const auto second_grasp = grasp_highest_object(robot, 0, Primitive::grasp_050);
    ASSERT_TRUE(second_grasp.has_value());
    const Observation second = act_and_look(robot, *second_grasp);
    const std::uint64_t end_hash = robot.state_hash();

    // A different branch in between must leave no trace.
    robot.restore_state(*state);
    const auto shift = shift_highest_object(robot);
    ASSERT_TRUE(shift.has_value());
    act_and_look(robot, *shift);

    robot.restore_state(*state);
    expect_identical(act_and_look(robot, *first_grasp), first, when + ", first action");
    expect_identical(act_and_look(robot, *second_grasp), second, when + ", second action");
    EXPECT_EQ(robot.state_hash(), end_hash) << when;
    robot.restore_state(*state);
  }
}

TEST(SimState, StatesOfAnotherRobotOrSceneAreRefused) {
  SimRobot robot(pile_config("blocks", 5, 2));
  SimRobot twin(pile_config("blocks", 5, 2));
  const auto state = robot.save_state();
  ASSERT_EQ(robot.state_hash(), twin.state_hash()) << "the same config should give the same scene";
  EXPECT_THROW(twin.restore_state(*state), std::invalid_argument);

  struct OtherState final : RobotState {};
  EXPECT_THROW(robot.restore_state(OtherState{}), std::invalid_argument);

  const std::uint64_t hash = robot.state_hash();
  std::mt19937_64 rng(1);
  robot.place_objects(0, {{make_object("block", rng), robot.bin(0).center_x_m, robot.bin(0).center_y_m, 0.0}});
  try {
    robot.restore_state(*state);
    ADD_FAILURE() << "a state of the scene before place_objects was restored";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("replaced"), std::string::npos) << error.what();
  }
  EXPECT_NE(robot.state_hash(), hash);
  EXPECT_EQ(robot.objects().size(), 1u) << "a refused restore must leave the robot as it was";
}

}  // namespace
}  // namespace pickahead::sim
