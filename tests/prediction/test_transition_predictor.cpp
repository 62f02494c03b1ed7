// Prediction with uncertainty: N samples in one pass, eq. 5, patching (eq. 2) and the cumulative
// variance of several steps (eq. 7).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/models/model_input.hpp"

namespace pickahead {
namespace {

constexpr std::size_t window_values = transition_window_px * transition_window_px;

OrthographicImage floor_image() {
  OrthographicImage image(160, 200, 1000.0, 0.22, 0.41);
  std::fill(image.data().begin(), image.data().end(), 0.35f);
  return image;
}

TEST(TransitionPredictor, SamplesVarianceAndTheMostProbablePrediction) {
  for (const auto architecture : {TransitionArchitecture::bicycle, TransitionArchitecture::pix2pix, TransitionArchitecture::vae}) {
    const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(architecture), 5);
    TransitionPredictor predictor(model, 6, 1);
    std::vector<float> window(window_values, 0.35f);
    for (std::size_t p = 20 * 64; p < 40 * 64; ++p) window[p] = 0.32f;
    const TransitionPrediction out = predictor.predict(window, Primitive::grasp_050, 1.0);
    ASSERT_EQ(out.samples, 6);
    ASSERT_EQ(out.sample_depths.size(), 6 * window_values);
    ASSERT_EQ(out.variance_m2.size(), window_values);
    EXPECT_TRUE(std::equal(out.most_probable.begin(), out.most_probable.end(), out.sample_depths.begin()));
    // eq. 5 by hand on one pixel (variance on T's values: no measurement would be the far end).
    const std::size_t p = 30 * 64 + 30;
    double expected = 0.0;
    for (int i = 1; i < 6; ++i) {
      const double d = out.sample_depths[i * window_values + p] - out.sample_depths[p];
      expected += d * d / 5.0;
    }
    EXPECT_NEAR(out.variance_m2[p], expected, 1e-9 + 1e-3 * expected) << to_string(architecture);
    EXPECT_GT(*std::max_element(out.variance_m2.begin(), out.variance_m2.end()), 0.0f)
        << to_string(architecture) << ": samples do not differ";
    // The most probable prediction is deterministic.
    TransitionPredictor again(model, 6, 2);
    EXPECT_EQ(again.predict(window, Primitive::grasp_050, 1.0).most_probable, out.most_probable);
  }
  EXPECT_THROW(TransitionPredictor(TransitionModelHandle(), 4), std::invalid_argument);
  EXPECT_THROW(TransitionPredictor(TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::vae), 1), 1),
               std::invalid_argument);
}

TEST(TransitionPredictor, ApplyPatchesTheWindowAndAddsTheVarianceOverSteps) {
  const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 6);
  TransitionPatchConfig everything;  // eq. 2 and 7 as written: the whole window and its variance
  everything.change_threshold_m = 0.0;
  everything.zero_variance_where_unchanged = false;
  TransitionPredictor predictor(model, 5, 3, everything);
  const OrthographicImage measured = floor_image();
  Observation state = Observation::measured(measured, 0, BinGeometry{});
  EXPECT_EQ(state.max_variance_m2(), 0.0);
  EXPECT_TRUE(state.is_measured());
  Action action;
  double x = 0.0, y = 0.0;
  measured.image_to_world({0.0, 0.0}, x, y);
  action.pose = {x, y, 0.0, 0.4};
  const TransitionPrediction first = predictor.apply(state, action, 1.0);
  EXPECT_EQ(state.steps_since_image, 1);
  EXPECT_TRUE(state.is_predicted());
  ASSERT_EQ(state.variance_m2.size(), measured.data().size());
  // Inside the window the image is the patched prediction, far outside it is untouched.
  const std::vector<float> window = crop_window(state.image, action_window_pose(state.image, action.pose),
                                                transition_window_side_m, transition_window_px);
  // (Compared over the central 16 x 16 px: patching resamples bilinearly and the crop averages areas, so
  // single pixels of an untrained, noisy output differ by a few mm.)
  const auto centre_mean = [](const std::vector<float>& w) {
    double sum = 0.0;
    for (int v = 24; v < 40; ++v) {
      for (int u = 24; u < 40; ++u) sum += w[static_cast<std::size_t>(v * 64 + u)];
    }
    return sum / 256.0;
  };
  EXPECT_NEAR(centre_mean(window), centre_mean(first.patched), 5e-4);
  EXPECT_EQ(state.image.at(2, 2), measured.at(2, 2));
  EXPECT_EQ(state.variance_m2[2], 0.0f);
  const double centre_variance = state.variance_m2[100 * 160 + 80];
  EXPECT_GT(centre_variance, 0.0);
  // A second step at the same place adds its variance (eq. 7).
  const TransitionPrediction second = predictor.apply(state, action, 1.0);
  EXPECT_EQ(state.steps_since_image, 2);
  EXPECT_GT(state.variance_m2[100 * 160 + 80], centre_variance);
  const double total = std::accumulate(state.variance_m2.begin(), state.variance_m2.end(), 0.0);
  EXPECT_GT(total, 0.0);
  // A new measurement resets Sigma^2.
  EXPECT_FALSE(Observation::measured(state.image, 0, BinGeometry{}).has_variance());
  (void)second;
}

// A floor with a 3 cm high box left of the image centre, so that T's output differs from the window
// more in some places than in others.
OrthographicImage floor_with_box_image() {
  OrthographicImage image = floor_image();
  for (int v = 80; v < 120; ++v) {
    for (int u = 40; u < 75; ++u) image.at(u, v) = 0.32f;
  }
  return image;
}

// Only the changed window pixels are patched: every image pixel whose nearest window pixel is unchanged
// keeps its depth bit for bit (the window is axis-aligned here, 2 x 2 image pixels per window pixel).
TEST(TransitionPredictor, ApplyLeavesWhatDidNotChangeBitIdentical) {
  const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 6);
  const OrthographicImage measured = floor_with_box_image();
  Action action;
  double x = 0.0, y = 0.0;
  measured.image_to_world({0.0, 0.0}, x, y);
  action.pose = {x, y, 0.0, 0.0};
  action.primitive = Primitive::grasp_050;
  const WindowPose pose = action_window_pose(measured, action.pose);
  const std::vector<float> window = crop_window(measured, pose, transition_window_side_m, transition_window_px);
  // The threshold at the median difference: about half the window changes, half does not.
  const TransitionPrediction probe = TransitionPredictor(model, 3, 1).predict(window, action.primitive, 1.0);
  std::vector<float> differences;
  for (std::size_t p = 0; p < window_values; ++p) differences.push_back(std::abs(probe.most_probable[p] - window[p]));
  std::nth_element(differences.begin(), differences.begin() + window_values / 2, differences.end());
  TransitionPatchConfig patch;
  patch.change_threshold_m = differences[window_values / 2];

  TransitionPredictor predictor(model, 3, 1, patch);
  Observation state = Observation::measured(measured, 0, BinGeometry{});
  const TransitionPrediction prediction = predictor.apply(state, action, 1.0);
  const auto changed_count = std::count(prediction.changed.begin(), prediction.changed.end(), 1);
  ASSERT_GT(changed_count, static_cast<std::ptrdiff_t>(window_values / 4));
  ASSERT_LT(changed_count, static_cast<std::ptrdiff_t>(3 * window_values / 4));
  for (std::size_t p = 0; p < window_values; ++p) {
    EXPECT_EQ(prediction.patched[p], prediction.changed[p] ? prediction.most_probable[p] : window[p]) << p;
  }
  double u0 = 0.0, v0 = 0.0;
  measured.pixel_of_point(pose.center, u0, v0);
  const double image_px_per_window_px = transition_window_side_m / transition_window_px * measured.pixel_density();
  int left_alone = 0, patched = 0;
  for (int v = 0; v < measured.height(); ++v) {
    for (int u = 0; u < measured.width(); ++u) {
      // patch_window's inverse map for a = 0: window coordinates with 0 at the footprint's edge.
      const double i = (u - u0) / image_px_per_window_px + 0.5 * transition_window_px;
      const double j = (v - v0) / image_px_per_window_px + 0.5 * transition_window_px;
      const bool inside = i >= 0.0 && i < transition_window_px && j >= 0.0 && j < transition_window_px;
      const bool changed =
          inside && prediction.changed[static_cast<std::size_t>(j) * transition_window_px + static_cast<std::size_t>(i)];
      if (changed) {
        ++patched;
        continue;
      }
      left_alone += inside ? 1 : 0;
      ASSERT_EQ(state.image.at(u, v), measured.at(u, v)) << "pixel " << u << ", " << v;
    }
  }
  EXPECT_GT(left_alone, 0);
  EXPECT_GT(patched, 0);
  EXPECT_NE(state.image.data(), measured.data());
}

TEST(TransitionPredictor, NothingAboveTheThresholdPatchesNothing) {
  const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::vae), 2);
  const OrthographicImage measured = floor_with_box_image();
  Action action;
  double x = 0.0, y = 0.0;
  measured.image_to_world({0.01, -0.005}, x, y);
  action.pose = {x, y, 0.0, 0.0};  // the window inside the image: a pixel measured only after counts as changed
  for (const bool zero_variance : {false, true}) {
    TransitionPatchConfig patch;
    patch.change_threshold_m = 1.0;  // farther than the camera's range: nothing changes
    patch.zero_variance_where_unchanged = zero_variance;
    TransitionPredictor predictor(model, 4, 1, patch);
    Observation state = Observation::measured(measured, 0, BinGeometry{});
    const TransitionPrediction prediction = predictor.apply(state, action, 0.0);
    EXPECT_EQ(std::count(prediction.changed.begin(), prediction.changed.end(), 1), 0);
    EXPECT_EQ(state.image.data(), measured.data());
    EXPECT_TRUE(state.is_predicted());
    EXPECT_EQ(state.max_variance_m2() == 0.0, zero_variance) << "zero_variance_where_unchanged " << zero_variance;
  }
  TransitionPatchConfig negative;
  negative.change_threshold_m = -0.001;
  EXPECT_THROW(TransitionPredictor(model, 4, 1, negative), std::invalid_argument);
}

// The loop's predictor: T until max_predicted_steps, conditioned on M's estimate or the measured outcome.
TEST(TransitionStatePredictor, PredictsUpToItsLimitWithTheChosenCondition) {
  const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 6);
  const OrthographicImage measured = floor_image();
  Choice choice;
  double x = 0.0, y = 0.0;
  measured.image_to_world({0.0, 0.0}, x, y);
  choice.action.pose = {x, y, 0.0, 0.4};
  choice.action.primitive = Primitive::grasp_050;
  choice.estimated_reward = 0.9;
  Outcome failed;  // the gripper measured nothing held: reward 0

  const auto predict_once = [&](bool condition_on_outcome) {
    TransitionPredictor predictor(model, 4, 3);
    TransitionStatePredictor state_predictor(predictor, {2, condition_on_outcome});
    const auto after = state_predictor.predict(Observation::measured(measured, 0, BinGeometry{}), choice, failed);
    EXPECT_TRUE(after.has_value());
    // Conditioned on what it says: compare with a direct prediction of the same window and reward.
    TransitionPredictor direct(model, 4, 3);
    const auto window = crop_window(measured, action_window_pose(measured, choice.action.pose), transition_window_side_m,
                                    transition_window_px);
    const TransitionPrediction expected = direct.predict(window, choice.action.primitive, condition_on_outcome ? 0.0 : 0.9);
    EXPECT_EQ(state_predictor.last_prediction().most_probable, expected.most_probable);
    return *after;
  };
  const Observation on_estimate = predict_once(false);
  const Observation on_outcome = predict_once(true);
  EXPECT_NE(on_estimate.image.data(), on_outcome.image.data());

  TransitionPredictor predictor(model, 4, 3);
  TransitionStatePredictor limited(predictor, {2, false});
  auto state = limited.predict(Observation::measured(measured, 0, BinGeometry{}), choice, failed);
  ASSERT_TRUE(state.has_value());
  state = limited.predict(*state, choice, failed);
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->steps_since_image, 2);
  EXPECT_FALSE(limited.predict(*state, choice, failed).has_value()) << "t = 3 is past the limit: take an image";
}

}  // namespace
}  // namespace pickahead

namespace pickahead {
namespace {

// The planner's batched pass: every request's most probable prediction (z = 0, no dropout) equals the
// one predict() makes alone, and a batch of one draws the same samples as predict().
TEST(TransitionPredictor, BatchedPredictionsEqualSingleOnes) {
  for (const auto architecture : {TransitionArchitecture::bicycle, TransitionArchitecture::pix2pix}) {
    const auto model = TransitionModelHandle::create(TransitionModelConfig::tiny(architecture), 5);
    std::vector<std::vector<float>> windows(3, std::vector<float>(window_values, 0.35f));
    for (std::size_t p = 20 * 64; p < 40 * 64; ++p) windows[1][p] = 0.32f;
    for (std::size_t p = 0; p < 10 * 64; ++p) windows[2][p] = 0.30f;
    const Primitive primitives[] = {Primitive::grasp_025, Primitive::shift_x, Primitive::grasp_086};
    const double rewards[] = {1.0, 0.4, 0.0};
    TransitionPredictor batched(model, 4, 9);
    std::vector<TransitionPredictor::WindowRequest> requests;
    for (std::size_t k = 0; k < 3; ++k) requests.push_back({&windows[k], primitives[k], rewards[k]});
    const std::vector<TransitionPrediction> all = batched.predict_batch(requests);
    ASSERT_EQ(all.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      TransitionPredictor single(model, 4, 9);
      const TransitionPrediction one = single.predict(windows[k], primitives[k], rewards[k]);
      ASSERT_EQ(all[k].most_probable.size(), one.most_probable.size());
      for (std::size_t p = 0; p < window_values; ++p) {
        ASSERT_NEAR(all[k].most_probable[p], one.most_probable[p], 1e-5) << to_string(architecture) << " request " << k;
      }
      EXPECT_EQ(all[k].changed, one.changed);
    }
    if (architecture == TransitionArchitecture::bicycle) {
      TransitionPredictor a(model, 4, 9), b(model, 4, 9);
      EXPECT_EQ(a.predict_batch({requests[1]}).front().sample_depths,
                b.predict(windows[1], primitives[1], rewards[1]).sample_depths);
    }
  }
}

}  // namespace
}  // namespace pickahead

namespace pickahead {
namespace {

TEST(OpenedWindowMask, DropsThinLinesAndSpecksAndKeepsWideRegions) {
  std::vector<std::uint8_t> mask(window_values, 0);
  const auto set = [&](int u, int v) { mask[static_cast<std::size_t>(v * 64 + u)] = 1; };
  for (int v = 10; v < 18; ++v) {
    for (int u = 20; u < 26; ++u) set(u, v);  // an 6 x 8 object
  }
  for (int u = 0; u < 64; ++u) set(u, 40);       // a 1 px line
  for (int u = 0; u < 64; ++u) set(u, 50), set(u, 51);  // a 2 px line
  set(5, 5);                                      // a speck
  const std::vector<std::uint8_t> opened = opened_window_mask(mask, 3);
  for (std::size_t p = 0; p < window_values; ++p) {
    const int u = static_cast<int>(p % 64), v = static_cast<int>(p / 64);
    const bool object = u >= 20 && u < 26 && v >= 10 && v < 18;
    EXPECT_EQ(opened[p] != 0, object) << "pixel " << u << ", " << v;
  }
  EXPECT_EQ(opened_window_mask(mask, 1), mask);
  EXPECT_THROW(opened_window_mask(std::vector<std::uint8_t>(10, 1), 3), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
