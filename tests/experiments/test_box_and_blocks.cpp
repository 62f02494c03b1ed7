#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/sim/sim_robot.hpp"
#include "scripted_robot.hpp"

namespace pickahead {
namespace {

using test::ScriptedRobot;

// Actions at this yaw are refused by the robot for a wall collision.
constexpr double refused_yaw_rad = 1.0;

// A scripted robot whose ledger is compared with the loop's bookkeeping. Every grasp in a bin that
// holds something reports success; every third successful grasp carries two objects and every fifth
// drops its object on the way (measured success, nothing arrives), so that the objects that arrive
// (picks) differ from the measured successes. Actions at refused_yaw_rad are refused (no time). Robot
// time uses a non-default time model, so that a loop that used the defaults instead of
// robot.time_model() would be caught. Its images are those of the real bins: 196 x 305 px at 1000 px/m,
// one 2.5 cm cube in the middle while the bin holds anything.
ScriptedRobot box_and_blocks_robot(int objects_in_bin0) {
  ScriptedRobot robot;
  robot.objects = {objects_in_bin0, 0};
  robot.time_costs.image_s = 2.0;
  robot.time_costs.grasp_s = 5.5;
  robot.time_costs.shift_s = 3.0;
  robot.camera.width_px = 196;
  robot.camera.height_px = 305;
  robot.camera.pixels_per_m = 1000.0;
  robot.camera.block_half_side_px = 12;
  robot.refuse = [](const Action& action) { return action.pose.a == refused_yaw_rad; };
  robot.carried = [](int success_number, int available) {
    if (success_number % 5 == 0) return 0;  // dropped on the way: nothing arrives
    return success_number % 3 == 0 && available >= 2 ? 2 : 1;
  };
  return robot;
}

// Per image: the first choice of every third image is refused by the robot (then a grasp is chosen
// again), every fourth image gets a shift, all others a grasp at the bin centre. The loop asks again for
// the same image only after a refusal, so that is how the policy tells a new image from the same one.
class ScriptedPolicy final : public Policy {
 public:
  std::string name() const override { return "scripted"; }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& /*rng*/) override {
    const bool new_image = !last_was_refused_;
    if (new_image) ++images_seen_;
    const BinGeometry& bin = observation.bin_geometry;
    Choice choice;
    Action& action = choice.action;
    action.bin = observation.bin;
    action.pose = {bin.center_x_m, bin.center_y_m, 0.01, 0.0};
    action.primitive = images_seen_ % 4 == 0 ? Primitive::shift_x : Primitive::grasp_050;
    if (new_image && images_seen_ % 3 == 0) action.pose.a = refused_yaw_rad;
    last_was_refused_ = false;
    return choice;
  }
  void observe(const Action& /*action*/, const Outcome& outcome) override {
    last_was_refused_ = outcome.refused_collision;
  }

 private:
  bool last_was_refused_ = false;
  int images_seen_ = 0;
};

TEST(RunEpisode, BookkeepingAgreesWithTheRobotsOwnLedger) {
  // Several durations, so that the episodes end in different states of the script.
  int refused = 0, shifts = 0, bin_switches = 0, picks_differed = 0;
  for (const double duration_s : {120.0, 97.3, 61.0, 44.5, 23.9}) {
    SCOPED_TRACE("duration " + std::to_string(duration_s) + " s");
    ScriptedRobot robot = box_and_blocks_robot(5);
    ScriptedPolicy policy;
    std::mt19937_64 rng(1);
    EpisodeLimits limits;
    limits.duration_s = duration_s;
    const EpisodeResult r = run_episode(robot, policy, limits, rng);
    const RobotTimeModel& t = robot.time_model();

    EXPECT_EQ(r.images, robot.ledger().images());
    EXPECT_EQ(r.grasp_attempts, robot.ledger().grasps);
    EXPECT_EQ(r.shifts, robot.ledger().shifts);
    EXPECT_EQ(r.refused, robot.ledger().refused);
    EXPECT_EQ(r.bin_switches, robot.ledger().bin_changes());
    EXPECT_EQ(r.grasp_successes, robot.ledger().measured_successes);
    // Picks are the objects that arrived in the other bin, not the measured successes.
    EXPECT_EQ(r.picks, robot.ledger().arrived);
    EXPECT_DOUBLE_EQ(r.pph(), robot.ledger().arrived * 3600.0 / duration_s);
    // Robot time: images x t_I + grasps x t_G + shifts x t_S (refusals are free), as the robot counted it.
    EXPECT_DOUBLE_EQ(r.robot_time_s, robot.robot_time_s());
    EXPECT_NEAR(r.robot_time_s, r.images * t.image_s + r.grasp_attempts * t.grasp_s + r.shifts * t.shift_s, 1e-9);
    // Within the duration, and stopped only when the next image or the chosen action no longer fitted.
    EXPECT_LE(r.robot_time_s, duration_s);
    EXPECT_GT(r.robot_time_s, duration_s - std::max(t.image_s, t.grasp_s));
    refused += r.refused;
    shifts += r.shifts;
    bin_switches += r.bin_switches;
    picks_differed += r.picks != r.grasp_successes ? 1 : 0;
  }
  // Every kind of event happened, so each check above was exercised.
  EXPECT_GT(refused, 0);
  EXPECT_GT(shifts, 0);
  EXPECT_GT(bin_switches, 0);
  EXPECT_GT(picks_differed, 0) << "picks never differed from the measured successes: the picks check would be weak";
}

// The real simulation: picks are the objects the simulation finds in the other bin afterwards, and the
// robot time is that of the actions counted.
TEST(RunEpisode, PicksAreTheObjectsInTheOtherBinOfTheSimulation) {
  sim::SimConfig config;
  config.scene.object_set = "blocks";
  config.scene.object_count = 8;
  config.seed = 3;
  sim::SimRobot robot(config);
  HeuristicPolicy policy;
  std::mt19937_64 rng(1);
  EpisodeLimits limits;
  limits.duration_s = 45.0;  // about four picks: bin 0 does not empty, so no objects come back
  const EpisodeResult r = run_episode(robot, policy, limits, rng);
  ASSERT_EQ(r.bin_switches, 0);
  ASSERT_EQ(r.objects_lost, 0);
  EXPECT_EQ(r.picks, robot.objects_in_bin(1));
  EXPECT_EQ(robot.objects_in_bin(0) + robot.objects_in_bin(1), config.scene.object_count);
  EXPECT_GT(r.picks, 0) << "nothing was picked: the check above would be weak";
  const RobotTimeModel& t = robot.time_model();
  EXPECT_NEAR(r.robot_time_s, robot.robot_time_s(), 1e-9);
  EXPECT_NEAR(r.robot_time_s, r.images * t.image_s + r.grasp_attempts * t.grasp_s + r.shifts * t.shift_s, 1e-9);
  EXPECT_LE(r.robot_time_s, limits.duration_s);
}

TEST(SummaryJson, HasTheFieldsScriptsReadAndAggregates) {
  EpisodeResult a, b;
  a.policy = b.policy = "heuristic";
  a.duration_s = b.duration_s = 120;
  a.picks = 10;
  b.picks = 12;
  a.grasp_attempts = b.grasp_attempts = 12;
  a.grasp_successes = 10;
  b.grasp_successes = 12;
  const auto one = summary_json({a});
  for (const char* key : {"policy", "objects", "count", "seed", "picks", "grasp_attempts", "grasp_rate", "shifts",
                          "images", "robot_time_s", "pph", "wall_time_s"}) {
    EXPECT_TRUE(one.contains(key)) << key;
  }
  const auto both = summary_json({a, b});
  EXPECT_DOUBLE_EQ(both["picks"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(both["pph"].get<double>(), 330.0);
  EXPECT_DOUBLE_EQ(both["pph_stderr"].get<double>(), 30.0);
  EXPECT_EQ(both["runs"].size(), 2u);
  EXPECT_NE(summary_table({a, b}).find("mean +- standard error over 2 episodes"), std::string::npos);
}

}  // namespace
}  // namespace pickahead
