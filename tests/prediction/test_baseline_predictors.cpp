// The non-learned predictors of the acting loop and the prediction config that chooses between them and T.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pickahead/prediction/baseline_predictors.hpp"
#include "pickahead/prediction/prediction_config.hpp"
#include "config_schema_checks.hpp"

namespace pickahead {
namespace {

constexpr float floor_depth_m = 0.35f;
constexpr float cube_top_m = 0.325f;  // a 25 mm cube on the floor

// 160 x 200 px at 1000 px/m, a floor with one cube (21 x 21 px) at the image centre and one far from it.
OrthographicImage cube_image() {
  OrthographicImage image(160, 200, 1000.0, 0.22, 0.41);
  std::fill(image.data().begin(), image.data().end(), floor_depth_m);
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const bool centre_cube = std::abs(u - 80) <= 10 && std::abs(v - 100) <= 10;
      const bool far_cube = std::abs(u - 20) <= 10 && std::abs(v - 20) <= 10;
      if (centre_cube || far_cube) image.data()[static_cast<std::size_t>(v) * 160 + u] = cube_top_m;
    }
  }
  return image;
}

Choice grasp_at_centre(const OrthographicImage& image) {
  Choice choice;
  image.image_to_world({0.0, 0.0}, choice.action.pose.x, choice.action.pose.y);  // the image centre
  choice.action.primitive = Primitive::grasp_050;
  choice.estimated_reward = 0.9;
  return choice;
}

Outcome with_reward(double reward) {
  Outcome outcome;
  outcome.reward = reward;
  return outcome;
}

TEST(BaselineStatePredictor, NothingChangesOnlyCountsTheStep) {
  const Observation measured = Observation::measured(cube_image(), 0, BinGeometry{}, 1);
  BaselineStatePredictor nothing(BaselinePrediction::nothing_changes, PredictionRule{});
  const auto after = nothing.predict(measured, grasp_at_centre(measured.image), with_reward(1.0));
  ASSERT_TRUE(after);
  EXPECT_EQ(after->image.data(), measured.image.data());
  EXPECT_TRUE(after->is_predicted());
  EXPECT_EQ(after->steps_since_image, 1);
  EXPECT_EQ(after->image_number, 1);
  EXPECT_FALSE(after->has_variance());
}

TEST(BaselineStatePredictor, ObjectRemovedTakesTheGraspedCubeAndNothingElse) {
  const Observation measured = Observation::measured(cube_image(), 0, BinGeometry{});
  BaselineStatePredictor removed(BaselinePrediction::object_removed, PredictionRule{});
  const Choice grasp = grasp_at_centre(measured.image);
  const auto after = removed.predict(measured, grasp, with_reward(1.0));
  ASSERT_TRUE(after);
  const auto at = [](const Observation& o, int u, int v) { return o.image.data()[static_cast<std::size_t>(v) * 160 + u]; };
  EXPECT_NEAR(at(*after, 80, 100), floor_depth_m, 1e-4) << "the grasped cube is gone";
  EXPECT_NEAR(at(*after, 75, 95), floor_depth_m, 1e-4);
  EXPECT_EQ(at(*after, 20, 20), cube_top_m) << "the other cube stays";
  // Pixels the heuristic did not change are bit-identical (no resampling blur), inside the window too.
  EXPECT_EQ(at(*after, 80, 130), at(measured, 80, 130));
  EXPECT_EQ(at(*after, 110, 100), at(measured, 110, 100));
  EXPECT_FALSE(after->has_variance());

  // A failed grasp (the measured outcome, as the rule conditions on it by default) and a shift change nothing.
  EXPECT_EQ(removed.predict(measured, grasp, with_reward(0.0))->image.data(), measured.image.data());
  Choice shift = grasp;
  shift.action.primitive = Primitive::shift_x;
  EXPECT_EQ(removed.predict(measured, shift, with_reward(0.0))->image.data(), measured.image.data());
}

TEST(PredictionRule, HorizonAndFailedBlindGrasps) {
  Observation state = Observation::measured(cube_image(), 0, BinGeometry{});
  Choice grasp = grasp_at_centre(state.image);
  PredictionRule rule;
  rule.max_predicted_steps = 2;
  EXPECT_TRUE(rule.predicts_after(state, grasp, with_reward(0.0))) << "a failed grasp on an image is no surprise";
  state.source = ImageSource::predicted;
  state.steps_since_image = 1;
  EXPECT_TRUE(rule.predicts_after(state, grasp, with_reward(0.0)));
  state.steps_since_image = 2;
  EXPECT_FALSE(rule.predicts_after(state, grasp, with_reward(1.0))) << "t = 3 is beyond the horizon";
  state.steps_since_image = 1;
  rule.image_after_failed_blind_grasp = true;
  EXPECT_FALSE(rule.predicts_after(state, grasp, with_reward(0.0)));
  EXPECT_TRUE(rule.predicts_after(state, grasp, with_reward(1.0)));
  // The reward condition: the measured outcome of a grasp, M's estimate of a shift.
  EXPECT_EQ(rule.reward_condition(grasp, with_reward(0.0)), 0.0);
  Choice shift = grasp;
  shift.action.primitive = Primitive::shift_y;
  EXPECT_EQ(rule.reward_condition(shift, with_reward(0.0)), 0.9);
  rule.condition_on_outcome = false;
  EXPECT_EQ(rule.reward_condition(grasp, with_reward(0.0)), 0.9);
}

std::filesystem::path write_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("pickahead_prediction_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

TEST(PredictionConfig, ReadsFieldsResolvesTheModelNextToTheFileAndNamesBadFields) {
  const auto path = write_file("prediction.json",
                               R"({"transition": "t.pt", "sigma_image2": 0.004, "horizon": 3,
                                   "samples": 8, "image_after_failed_blind_grasp": false})");
  const PredictionConfig config = read_prediction_config(path.string());
  EXPECT_EQ(config.transition, (path.parent_path() / "t.pt").string());
  EXPECT_EQ(config.sigma_image2, 0.004);
  EXPECT_EQ(config.samples, 8);
  EXPECT_EQ(config.rule().max_predicted_steps, 3);
  EXPECT_FALSE(config.rule().image_after_failed_blind_grasp);
  EXPECT_TRUE(PredictionConfig{}.rule().image_after_failed_blind_grasp) << "the default";
  EXPECT_TRUE(config.rule().condition_on_outcome);
  // Round trip; an infinite threshold is left out.
  EXPECT_EQ(read_config<PredictionConfig>(config.to_json(), "p").to_json(), config.to_json());
  EXPECT_FALSE(PredictionConfig{}.to_json().contains("sigma_image2"));

  const auto bad = write_file("bad.json", R"({"sigma_image2": -1})");
  try {
    read_prediction_config(bad.string());
    FAIL() << "a negative threshold was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_image2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_prediction_config(write_file("typo.json", R"({"horizn": 2})").string()), ConfigError);
}

TEST(PredictionConfig, MakesTheBaselinesOnlyWithAHorizonAndNeedsAModelFile) {
  PredictionConfig config;
  config.transition = "removed";
  EXPECT_THROW(make_state_predictor(config, 1), ConfigError);
  config.horizon = 2;
  EXPECT_NE(make_state_predictor(config, 1), nullptr);
  config.transition = "/nonexistent/transition.pt";
  EXPECT_THROW(make_state_predictor(config, 1), ConfigError);
  EXPECT_THROW(baseline_prediction_from_string("everything"), std::invalid_argument);
}

}  // namespace
TEST(PredictionConfig, SchemaReadsBackChecksEveryBoundAndAlphaIsThePolicys) {
  PredictionConfig config;
  config.sigma_image2 = 0.001;
  pickahead::test::expect_consistent_schema(PredictionConfig::schema(), config, "prediction");
  // The lower confidence bound's alpha is the learned policy's: a prediction config does not hold it.
  EXPECT_THROW(read_config<PredictionConfig>(nlohmann::json::parse(R"({"lcb_alpha": 1})"), "prediction"), ConfigError);
}

}  // namespace pickahead
