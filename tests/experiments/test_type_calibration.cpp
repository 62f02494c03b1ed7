// The type head's calibration on a tiny hand-made set with a tiny network: the counts are exact, the
// bins hold every successful grasp once, and the predicted share is the network's own.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "pickahead/experiments/type_calibration.hpp"

namespace pickahead {
namespace {

constexpr std::size_t pixels = static_cast<std::size_t>(manipulation_window_px) * manipulation_window_px;

TEST(TypeCalibration, CountsBinsAndThePredictedShare) {
  const ManipulationModelHandle model = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3);
  TrainingSet set;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> depth(0.0f, 1.0f);
  // primitive, type label: 3 fails, 4 singles, 2 several, 1 shift.
  const std::vector<std::pair<Primitive, int>> actions = {
      {Primitive::grasp_025, 0}, {Primitive::grasp_025, 1}, {Primitive::grasp_050, 1}, {Primitive::grasp_070, 0},
      {Primitive::grasp_070, 1}, {Primitive::grasp_070, 2}, {Primitive::grasp_086, 2}, {Primitive::grasp_086, 1},
      {Primitive::grasp_086, 0}, {Primitive::shift_x, -1}};
  for (const auto& [primitive, label] : actions) {
    std::vector<float> window(pixels);
    for (float& v : window) v = depth(rng);
    set.append(window, primitive, label > 0 ? 1.0 : 0.0, label, 1);
  }
  const TypeCalibration c = type_calibration(set, model, 4, 2);  // batches of 2: the batching is exercised
  EXPECT_EQ(c.successful_grasps, 6);
  EXPECT_NEAR(c.actual_share, 2.0 / 6.0, 1e-12);
  int binned = 0;
  for (const auto& b : c.bins) binned += b.grasps;
  EXPECT_EQ(binned, 6);
  ASSERT_EQ(c.bins.size(), 4u);
  EXPECT_EQ(c.primitives[0].attempts, 2);
  EXPECT_EQ(c.primitives[0].successes, 1);
  EXPECT_EQ(c.primitives[2].attempts, 3);
  EXPECT_EQ(c.primitives[2].several, 1);
  EXPECT_EQ(c.primitives[3].attempts, 3);
  EXPECT_EQ(c.primitives[3].successes, 2);
  EXPECT_EQ(c.primitives[3].several, 1);
  // The mean predicted share is the network's, window by window.
  double q_sum = 0.0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    if (set.type[i] <= 0) continue;
    const std::vector<float> window(set.windows.begin() + static_cast<std::ptrdiff_t>(i * pixels),
                                    set.windows.begin() + static_cast<std::ptrdiff_t>((i + 1) * pixels));
    const WindowPrediction p = model.predict_windows(window);
    const double one = p.type_probability(0, GraspType::one_object), two = p.type_probability(0, GraspType::two_or_more);
    q_sum += two / (one + two);
  }
  EXPECT_NEAR(c.mean_predicted, q_sum / 6.0, 1e-5);
  EXPECT_GE(c.expected_calibration_error, 0.0);
  EXPECT_LE(c.expected_calibration_error, 1.0);
  EXPECT_EQ(c.to_json()["primitives"]["grasp_086"]["successes"], 2);
  EXPECT_THROW(type_calibration(set, model, 0), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
