// The grasp-rate-over-step experiment end to end on the scripted robot with tiny untrained M and T:
// the horizons, the records, the sigma forms and the Monte-Carlo reference, the JSON.
#include <gtest/gtest.h>

#include <memory>

#include "pickahead/experiments/grasp_rate_vs_step.hpp"
#include "scripted_robot.hpp"

namespace pickahead {
namespace {

RobotFactory scripted_robots(bool show_truth = false) {
  RobotFactory robots;
  robots.make = [show_truth](std::uint64_t seed) -> std::unique_ptr<Robot> {
    auto robot = std::make_unique<test::ScriptedRobot>();
    robot->show_truth = show_truth;
    robot->objects = {12, 0};
    // Every third grasp fails, so that both outcomes occur.
    robot->fail = [count = static_cast<int>(seed % 3)](const Action&) mutable { return ++count % 3 == 0; };
    return robot;
  };
  return robots;
}

GraspRateVsStepConfig tiny_config() {
  GraspRateVsStepConfig config;
  config.grasps = 4;
  config.max_actions = 10;
  config.episodes = 2;
  config.seed = 5;
  config.object_count = 12;
  config.min_horizon = 2;
  config.max_horizon = 4;
  config.samples = 4;
  config.policy.shifts = false;
  config.policy.empty_below_reward = 0.0;  // the untrained M's rewards are arbitrary
  config.policy.maps.rotations = 2;
  config.policy.maps.region_side_m = 0.06;  // 10 x 10 cells: the lower bound's search over flat rewards stays small
  return config;
}

TEST(GraspRateVsStep, TinyModelsOnTheScriptedRobot) {
  const RobotFactory robots = scripted_robots();
  const GraspRateVsStepConfig config = tiny_config();
  const auto manipulation = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1);
  const auto transition = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 2);
  int progress_calls = 0;
  const GraspRateVsStepResult result = run_grasp_rate_vs_step(
      robots, manipulation, transition, config, [&](const GraspRateVsStepProgress& p) {
        ++progress_calls;
        EXPECT_EQ(p.episode, progress_calls);
        EXPECT_EQ(p.episodes, 2);
      });
  EXPECT_EQ(progress_calls, 2);
  EXPECT_EQ(result.episodes, 2);
  ASSERT_FALSE(result.records.empty());
  EXPECT_EQ(static_cast<int>(result.records.size()), result.analysis.attempts);
  EXPECT_EQ(result.actions, result.analysis.attempts);  // no shifts
  EXPECT_LT(result.images, result.actions);              // acting on predicted states
  int predicted = 0;
  for (const StepRecord& r : result.records) {
    EXPECT_GE(r.step, 0);
    EXPECT_LE(r.step, config.max_horizon);
    EXPECT_LE(r.objects_left, 12);
    if (r.step == 0) {
      EXPECT_EQ(r.sigma_a, 0.0);
      EXPECT_FALSE(r.sigma2_mc.has_value());
      continue;
    }
    ++predicted;
    ASSERT_TRUE(r.sigma2_literal && r.sigma2_shortcut && r.sigma2_mc);
    EXPECT_GE(*r.sigma2_mc, 0.0);
    EXPECT_GE(*r.sigma2_shortcut, 0.0);
    // Eq. 8 as written bounds eq. 6 from above (Cauchy-Schwarz).
    EXPECT_GE(*r.sigma2_literal, r.sigma_a * r.sigma_a * (1 - 1e-4));
  }
  EXPECT_GT(predicted, 0);
  // With horizons of at least 2, every image is followed by at least 3 actions unless an episode ends.
  EXPECT_GE(result.actions, 2 * result.images - 2);
  const nlohmann::json j = result.to_json();
  EXPECT_EQ(j.at("fit").size(), 3u);
  EXPECT_TRUE(j.contains("t_star"));
  EXPECT_TRUE(j.contains("sigma_image2"));
  EXPECT_EQ(j.at("images"), result.images);
  EXPECT_GT(j.at("sigma_forms").at("exact").at("count").get<int>(), 0);
  // Seeded: the same run again gives the same records.
  const GraspRateVsStepResult again = run_grasp_rate_vs_step(robots, manipulation, transition, config);
  ASSERT_EQ(again.records.size(), result.records.size());
  for (std::size_t k = 0; k < result.records.size(); ++k) {
    EXPECT_EQ(again.records[k].step, result.records[k].step);
    EXPECT_EQ(again.records[k].sigma_a, result.records[k].sigma_a);
    EXPECT_EQ(again.records[k].sigma2_mc, result.records[k].sigma2_mc);
  }
}

// psi on the truth for every grasp, without changing the run: on a measured image (the scripted robot's
// truth is that image) it is the estimate itself. (The tiny untrained M rates every window nearly alike,
// so this cannot tell the truth before a grasp from the one after; the simulation run in the README did.)
TEST(GraspRateVsStep, RecordsPsiOnTheTrueStateWithoutChangingTheRun) {
  const auto manipulation = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1);
  const auto transition = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 2);
  // H = 0: an image after every grasp (the loop reports it before the step); H in 2..4: predicted states.
  for (const auto& [min_horizon, max_horizon] : {std::pair{0, 0}, std::pair{2, 4}}) {
    GraspRateVsStepConfig config = tiny_config();
    config.sigma_forms = false;
    config.min_horizon = min_horizon;
    config.max_horizon = max_horizon;
    const GraspRateVsStepResult plain = run_grasp_rate_vs_step(scripted_robots(true), manipulation, transition, config);
    config.record_truth = true;
    const GraspRateVsStepResult with_truth = run_grasp_rate_vs_step(scripted_robots(true), manipulation, transition, config);
    ASSERT_EQ(with_truth.records.size(), plain.records.size());
    int predicted = 0;
    for (std::size_t k = 0; k < plain.records.size(); ++k) {
      const StepRecord& r = with_truth.records[k];
      EXPECT_EQ(r.step, plain.records[k].step);
      EXPECT_EQ(r.estimated_reward, plain.records[k].estimated_reward);
      EXPECT_FALSE(plain.records[k].psi_truth.has_value());
      ASSERT_TRUE(r.psi_truth.has_value()) << "grasp " << k;
      if (r.step == 0) {
        EXPECT_NEAR(*r.psi_truth, r.estimated_reward, 1e-6) << "H " << max_horizon << ", grasp " << k;
      } else {
        ++predicted;
        EXPECT_GE(*r.psi_truth, 0.0);
        EXPECT_LE(*r.psi_truth, 1.0);
      }
    }
    EXPECT_EQ(predicted > 0, max_horizon > 0);
    // A robot that cannot show the truth (a real one) leaves psi_truth out.
    const GraspRateVsStepResult blind = run_grasp_rate_vs_step(scripted_robots(false), manipulation, transition, config);
    for (const StepRecord& r : blind.records) EXPECT_FALSE(r.psi_truth.has_value());
  }
}

}  // namespace
}  // namespace pickahead
