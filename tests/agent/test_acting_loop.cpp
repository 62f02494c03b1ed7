// The acting loop against a scripted robot and policy: what it measures, executes, counts and reports.
#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "pickahead/agent/acting_loop.hpp"
#include "scripted_robot.hpp"

namespace pickahead {
namespace {

// The robot's defaults: bin 0 holds 3 objects, every grasp takes one to the other bin, default time model.
using test::ScriptedRobot;

// Grasps at the bin centre; records every observation it was asked about.
class ScriptedPolicy final : public Policy {
 public:
  Primitive primitive = Primitive::grasp_050;
  bool act_on_predictions = true;
  std::optional<double> sigma;  // estimated_sigma of every choice
  std::vector<Observation> seen;
  int resets = 0;
  std::vector<Outcome> observed;

  std::string name() const override { return "scripted"; }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64&) override {
    seen.push_back(observation);
    if (observation.is_predicted() && !act_on_predictions) return std::nullopt;
    Choice choice;
    choice.action.bin = observation.bin;
    choice.action.primitive = primitive;
    choice.action.pose.x = observation.bin_geometry.center_x_m;
    choice.estimated_reward = 0.9;
    choice.estimated_sigma = sigma;
    return choice;
  }
  void observe(const Action&, const Outcome& outcome) override { observed.push_back(outcome); }
  void reset() override { ++resets; }
};

// Predicts that nothing changes, with a variance that grows by 1e-6 m^2 per step.
class UnchangedPredictor final : public ObservationPredictor {
 public:
  int max_steps = 100;
  std::optional<Observation> predict(const Observation& before, const Choice&, const Outcome&) override {
    if (before.steps_since_image >= max_steps) return std::nullopt;
    Observation after = before;
    after.source = ImageSource::predicted;
    ++after.steps_since_image;
    after.variance_m2.assign(after.image.data().size(), static_cast<float>(1e-6 * after.steps_since_image));
    return after;
  }
};

class Recorder final : public LoopObserver {
 public:
  std::vector<int> image_numbers;
  std::vector<Step> steps;
  std::vector<bool> had_after;
  std::vector<int> after_numbers;
  int refused = 0;
  void on_image(const Observation& measured) override { image_numbers.push_back(measured.image_number); }
  void on_step(const Step& step) override {
    ASSERT_NE(step.before, nullptr);
    steps.push_back(step);
    had_after.push_back(step.after != nullptr);
    after_numbers.push_back(step.after ? step.after->image_number : -1);
  }
  void on_refused(const Observation&, const Choice&) override { ++refused; }
};

TEST(ActingLoop, EmptiesABinThenSwitchesAndEndsWhenBothAreEmptyOrTimeIsUp) {
  ScriptedRobot robot;
  robot.objects = {3, 0};
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.duration_s = 1000.0;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng);
  // 3 grasps in bin 0 (one image before each), an empty image, then bin 1 (3 cubes now) back, and so
  // on until the time is up: it never exceeds the duration.
  EXPECT_LE(result.robot_time_s, settings.duration_s);
  EXPECT_GT(result.robot_time_s, settings.duration_s - robot.time_model().image_s - robot.time_model().grasp_s);
  EXPECT_EQ(result.grasp_attempts, result.grasp_successes);
  EXPECT_EQ(result.picks, result.grasp_successes);
  EXPECT_EQ(result.images, robot.ledger().images());
  EXPECT_GE(result.bin_switches, 2);
  EXPECT_EQ(policy.resets, 1);
  // Robot time is the sum of the time model's costs.
  EXPECT_DOUBLE_EQ(result.robot_time_s,
                   result.images * robot.time_model().image_s + result.grasp_attempts * robot.time_model().grasp_s);
  // The first images: bin 0 four times (3 grasps, then empty), then bin 1.
  ASSERT_GE(robot.ledger().image_bins.size(), 5u);
  EXPECT_EQ(robot.ledger().image_bins[3], 0);
  EXPECT_EQ(robot.ledger().image_bins[4], 1);
}

TEST(ActingLoop, StopsWhenEveryBinIsEmpty) {
  ScriptedRobot robot;
  robot.objects = {0, 0};
  ScriptedPolicy policy;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, {}, rng);
  EXPECT_EQ(result.images, 2);
  EXPECT_EQ(result.actions, 0);
  EXPECT_TRUE(policy.seen.empty()) << "an empty-looking measured bin is not the policy's question";
}

TEST(ActingLoop, ARefusedActionIsDecidedAgainOnTheSameImageThenANewOneIsTaken) {
  ScriptedRobot robot;
  robot.refuse = [](const Action&) { return true; };
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.max_refusals_per_image = 3;
  settings.bins = {0};
  // Four images with their refusals fit; the fifth image fits, but no grasp after it.
  settings.duration_s = 4 * robot.time_model().image_s + robot.time_model().grasp_s;
  Recorder recorder;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng, &recorder);
  EXPECT_EQ(result.actions, 0);
  EXPECT_EQ(result.images, 5);
  EXPECT_EQ(result.refused, 4 * (settings.max_refusals_per_image + 1));
  EXPECT_EQ(recorder.refused, result.refused);
  EXPECT_DOUBLE_EQ(result.robot_time_s, 5 * robot.time_model().image_s) << "refusals cost no robot time";
  // Each image: the first decision and one after each of its max_refusals + 1 refusals, then the next.
  const int decisions_per_image = settings.max_refusals_per_image + 2;
  ASSERT_EQ(policy.seen.size(), static_cast<std::size_t>(4 * decisions_per_image + 1));
  for (std::size_t k = 0; k < policy.seen.size(); ++k) {
    EXPECT_EQ(policy.seen[k].image_number, static_cast<int>(k) / decisions_per_image + 1) << k;
  }
  EXPECT_EQ(policy.observed.size(), static_cast<std::size_t>(result.refused)) << "the policy is told of every refusal";
}

TEST(ActingLoop, StopsAfterMaxActionsOrGraspSuccessesAndReportsEachStep) {
  ScriptedRobot robot;
  robot.objects = {10, 0};
  robot.fail = [n = 0](const Action&) mutable { return ++n % 2 == 0; };  // every second grasp fails
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.stop_after_grasp_successes = 3;
  Recorder recorder;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng, &recorder);
  EXPECT_EQ(result.grasp_successes, 3);
  EXPECT_EQ(result.grasp_attempts, 5);
  ASSERT_EQ(recorder.steps.size(), 5u);
  for (std::size_t k = 0; k < recorder.steps.size(); ++k) EXPECT_EQ(recorder.steps[k].index, static_cast<int>(k));
  // After every step but the last, the next image is the step's after state.
  EXPECT_EQ(recorder.had_after, (std::vector<bool>{true, true, true, true, false}));
  EXPECT_EQ(result.images, 5);

  ScriptedRobot again;
  again.objects = {10, 0};
  ScriptedPolicy second;
  settings = {};
  settings.max_actions = 2;
  settings.observe_after_last_action = true;
  Recorder with_after;
  const LoopResult two = run_acting_loop(again, second, settings, rng, &with_after);
  EXPECT_EQ(two.actions, 2);
  EXPECT_EQ(with_after.had_after, (std::vector<bool>{true, true}));
  EXPECT_EQ(two.images, 3) << "the image after the last action is taken too";
  EXPECT_EQ(with_after.after_numbers, (std::vector<int>{2, 3}));
}

// Failed grasps in a row end the run (collection: a fresh scene). A success resets the count; shifts
// neither count nor reset it.
TEST(ActingLoop, StopsAfterFailedGraspsInARow) {
  ScriptedRobot robot;
  robot.objects = {20, 0};
  // Grasps 1, 2 fail, 3 succeeds, 4-7 fail.
  robot.fail = [n = 0](const Action&) mutable { ++n; return n != 3 && n < 8; };
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.max_actions = 20;
  settings.stop_after_failed_grasps_in_a_row = 3;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng);
  EXPECT_EQ(result.grasp_attempts, 6) << "two failures, a success, then three failures in a row";
  EXPECT_EQ(result.grasp_successes, 1);

  ScriptedRobot shifting;
  shifting.objects = {20, 0};
  ScriptedPolicy shifts;
  shifts.primitive = Primitive::shift_x;  // no grasp: nothing counts
  const LoopResult only_shifts = run_acting_loop(shifting, shifts, settings, rng);
  EXPECT_EQ(only_shifts.actions, 20);
}

TEST(ActingLoop, APredictorReplacesImagesUntilItDeclines) {
  ScriptedRobot robot;
  robot.objects = {20, 0};
  ScriptedPolicy policy;
  UnchangedPredictor predictor;
  predictor.max_steps = 3;  // t = 0 measured, 1-3 predicted, then an image
  LoopSettings settings;
  settings.max_actions = 8;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng, nullptr, &predictor);
  EXPECT_EQ(result.actions, 8);
  EXPECT_EQ(result.images, 2);
  EXPECT_EQ(result.predicted_actions, 6);
  ASSERT_EQ(policy.seen.size(), 8u);
  const std::vector<int> expected_t = {0, 1, 2, 3, 0, 1, 2, 3};
  for (std::size_t k = 0; k < 8; ++k) {
    EXPECT_EQ(policy.seen[k].steps_since_image, expected_t[k]) << k;
    EXPECT_EQ(policy.seen[k].is_predicted(), expected_t[k] > 0) << k;
    EXPECT_EQ(policy.seen[k].has_variance(), expected_t[k] > 0) << k;
  }
  // Robot time: images only when taken.
  EXPECT_DOUBLE_EQ(result.robot_time_s, 2 * robot.time_model().image_s + 8 * robot.time_model().grasp_s);
  // Grasps by prediction step.
  EXPECT_EQ(result.grasp_attempts_by_step, (std::vector<int>{2, 2, 2, 2}));
  EXPECT_EQ(result.grasp_successes_by_step, (std::vector<int>{2, 2, 2, 2}));
  EXPECT_EQ(result.blind_grasps(), 6);
}

// Failed grasps are counted at the step they were chosen on; the predictor decides whether to look again.
TEST(ActingLoop, CountsGraspsByPredictionStepWithFailures) {
  ScriptedRobot robot;
  robot.objects = {20, 0};
  int grasp = 0;
  robot.fail = [&grasp](const Action&) { return ++grasp % 3 == 2; };  // the 2nd, 5th, 8th grasp fail
  ScriptedPolicy policy;
  UnchangedPredictor predictor;
  predictor.max_steps = 2;
  LoopSettings settings;
  settings.max_actions = 9;
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng, nullptr, &predictor);
  EXPECT_EQ(result.images, 3);
  EXPECT_EQ(result.grasp_attempts_by_step, (std::vector<int>{3, 3, 3}));
  EXPECT_EQ(result.grasp_successes_by_step, (std::vector<int>{3, 0, 3})) << "every failure was at t = 1";
  EXPECT_EQ(result.grasp_successes, 6);
}

TEST(ActingLoop, OnAPredictedStateNoActionOrTooMuchUncertaintyMeansLookAgainNotEmpty) {
  ScriptedRobot robot;
  robot.objects = {20, 0};
  ScriptedPolicy policy;
  policy.act_on_predictions = false;
  UnchangedPredictor predictor;
  LoopSettings settings;
  settings.max_actions = 3;
  std::mt19937_64 rng(1);
  LoopResult result = run_acting_loop(robot, policy, settings, rng, nullptr, &predictor);
  EXPECT_EQ(result.actions, 3);
  EXPECT_EQ(result.bin_switches, 0);
  EXPECT_EQ(result.images, 3) << "each empty prediction was followed by a new image of the same bin";
  EXPECT_EQ(result.predicted_actions, 0);

  ScriptedRobot uncertain;
  uncertain.objects = {20, 0};
  ScriptedPolicy sure;
  sure.sigma = 0.2;  // sigma_a^2 = 0.04
  settings.image_above_sigma2 = 0.01;
  result = run_acting_loop(uncertain, sure, settings, rng, nullptr, &predictor);
  EXPECT_EQ(result.actions, 3);
  EXPECT_EQ(result.images, 3);
  EXPECT_EQ(result.predicted_actions, 0);
  settings.image_above_sigma2 = 0.05;
  ScriptedRobot certain;
  certain.objects = {20, 0};
  result = run_acting_loop(certain, sure, settings, rng, nullptr, &predictor);
  EXPECT_EQ(result.images, 1);
  EXPECT_EQ(result.predicted_actions, 2);
}

TEST(ActingLoop, NeverExceedsTheDurationWithAnExpensiveAction) {
  ScriptedRobot robot;
  robot.objects = {20, 0};
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.duration_s = robot.time_model().image_s + robot.time_model().grasp_s - 0.1;  // no grasp fits
  std::mt19937_64 rng(1);
  const LoopResult result = run_acting_loop(robot, policy, settings, rng);
  EXPECT_EQ(result.actions, 0);
  EXPECT_EQ(result.images, 1);
  EXPECT_LE(result.robot_time_s, settings.duration_s);
}

TEST(ActingLoop, RejectsABinTheRobotDoesNotHave) {
  ScriptedRobot robot;
  ScriptedPolicy policy;
  LoopSettings settings;
  settings.bins = {0, 2};
  std::mt19937_64 rng(1);
  EXPECT_THROW(run_acting_loop(robot, policy, settings, rng), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
