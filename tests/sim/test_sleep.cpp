// Sleeping objects are state of each simulation, not of MuJoCo's model: the model stays as loaded, and
// robots in different threads do not disturb each other.

#include <gtest/gtest.h>

#include <cstdint>
#include <future>
#include <vector>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;

TEST(SimSleep, ActingLeavesTheModelAsItWas) {
  SimRobot robot(pile_config("blocks", 40, 5));
  const std::vector<unsigned char> before = robot.model_bytes();
  ASSERT_FALSE(before.empty());
  // Each grasp wakes the objects near it and lets the others sleep; settling puts the woken ones back
  // to sleep.
  for (int k = 0; k < 6; ++k) {
    const auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_050);
    ASSERT_TRUE(grasp.has_value()) << "grasp " << k;
    robot.execute(*grasp);
    EXPECT_TRUE(robot.model_bytes() == before) << "after grasp " << k;
  }
  robot.settle_all_awake();
  EXPECT_TRUE(robot.model_bytes() == before) << "after waking everything";
}

// All that a short episode of grasps shows, in order: images, outcomes and object poses.
std::vector<double> episode_record(std::uint64_t seed) {
  SimRobot robot(pile_config("mixed", 15, seed));
  std::vector<double> record;
  for (int k = 0; k < 5; ++k) {
    const OrthographicImage image = robot.take_image(0);
    record.insert(record.end(), image.data().begin(), image.data().end());
    const auto grasp = grasp_highest_object(robot, 0, Primitive::grasp_070);
    if (!grasp) break;
    const Outcome o = robot.execute(*grasp);
    record.insert(record.end(), {o.reward, o.final_opening_m, static_cast<double>(o.objects_moved_to_other_bin),
                                 static_cast<double>(o.objects_lost), o.physics_reset ? 1.0 : 0.0});
    for (const auto& s : robot.objects()) record.insert(record.end(), {s.x, s.y, s.z, s.yaw});
  }
  record.push_back(static_cast<double>(robot.statistics().physics_steps));
  return record;
}

TEST(SimSleep, RobotsInTwoThreadsActAsOneAfterTheOther) {
  const std::vector<double> first = episode_record(7), second = episode_record(8);
  ASSERT_FALSE(first == second) << "the two scenes should differ";
  auto first_threaded = std::async(std::launch::async, [] { return episode_record(7); });
  auto second_threaded = std::async(std::launch::async, [] { return episode_record(8); });
  EXPECT_TRUE(first_threaded.get() == first);
  EXPECT_TRUE(second_threaded.get() == second);
}

}  // namespace
}  // namespace pickahead::sim
