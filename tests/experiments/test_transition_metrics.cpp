#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/image/transition_grid.hpp"
#include "pickahead/experiments/transition_metrics.hpp"

namespace pickahead {
namespace {

constexpr int size_px = 64;
constexpr double side_m = 0.128;
constexpr std::size_t pixels = static_cast<std::size_t>(size_px) * size_px;
constexpr float floor_depth_m = 0.35f;

std::vector<float> flat(float depth_m = floor_depth_m) { return std::vector<float>(pixels, depth_m); }

std::vector<float> plus(std::vector<float> window, float offset_m) {
  for (float& depth : window) depth += offset_m;
  return window;
}

// A bumpy scene so that windows are not trivially constant.
std::vector<float> bumpy_window(std::mt19937& random) {
  std::uniform_real_distribution<float> depth(0.30f, 0.35f);
  std::vector<float> window(pixels);
  for (float& d : window) d = depth(random);
  return window;
}

// Window pixel (column, row) offset from the centre in meters, as crop_window places it.
double offset_m(int index) { return (index + 0.5 - 0.5 * size_px) * side_m / size_px; }

TEST(TransitionMetrics, PerfectPredictionHasZeroError) {
  std::mt19937 random(1);
  TransitionMetricsAccumulator metrics;
  for (int pair = 0; pair < 3; ++pair) {
    const std::vector<float> before = bumpy_window(random);
    const std::vector<float> after = bumpy_window(random);
    metrics.add(before, after, after, {}, Primitive::grasp_050, 1.0);
  }
  const TransitionMetrics all = metrics.result().all;
  EXPECT_EQ(all.pairs, 3);
  EXPECT_EQ(all.pixels, static_cast<std::int64_t>(3 * pixels));
  EXPECT_GT(all.changed_pixels, 0);
  EXPECT_DOUBLE_EQ(all.l1_mm_window, 0.0);
  EXPECT_DOUBLE_EQ(all.rmse_mm_window, 0.0);
  EXPECT_DOUBLE_EQ(all.l1_mm_changed, 0.0);
  EXPECT_DOUBLE_EQ(all.within_1sigma, 1.0);
  // Only the floor is added: NLL of a zero error with sigma = 1 mm.
  EXPECT_NEAR(all.nll_mm, 0.5 * std::log(2.0 * std::numbers::pi), 1e-9);
  EXPECT_FALSE(all.spearman_sigma_error.has_value());
}

TEST(TransitionMetrics, ConstantOffsetGivesThatError) {
  // Half the window changes by 10 mm; the prediction is 2 mm too deep everywhere.
  std::vector<float> before = flat(), after = flat();
  for (std::size_t k = 0; k < pixels / 2; ++k) after[k] -= 0.01f;
  TransitionMetricsAccumulator metrics;
  metrics.add(before, after, plus(after, 0.002f), {}, Primitive::shift_x, 0.3);
  const TransitionMetrics all = metrics.result().all;
  EXPECT_EQ(all.changed_pixels, static_cast<std::int64_t>(pixels / 2));
  EXPECT_NEAR(all.l1_mm_window, 2.0, 1e-4);
  EXPECT_NEAR(all.rmse_mm_window, 2.0, 1e-4);
  EXPECT_NEAR(all.l1_mm_changed, 2.0, 1e-4);
  EXPECT_NEAR(all.rmse_mm_changed, 2.0, 1e-4);
  // 2 mm errors against the 1 mm floor: outside 1 sigma, just inside 2 sigma.
  EXPECT_DOUBLE_EQ(all.within_1sigma, 0.0);
}

TEST(TransitionMetrics, GaussianErrorsOfTheStatedSigmaAreCalibrated) {
  constexpr double sigma_m = 0.003;
  constexpr int pairs = 50;
  const TransitionMetricsConfig config;
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, sigma_m);
  TransitionMetricsAccumulator metrics(config);
  // The stated variance plus the floor is sigma^2, so the analytic values hold exactly.
  const std::vector<float> variance(pixels, static_cast<float>(sigma_m * sigma_m - config.variance_floor_m2));
  for (int pair = 0; pair < pairs; ++pair) {
    const std::vector<float> before = bumpy_window(random);
    std::vector<float> predicted = before;
    for (float& depth : predicted) depth = static_cast<float>(depth + noise(random));
    metrics.add(before, before, predicted, variance, Primitive::grasp_070, 0.0);
  }
  const TransitionMetrics all = metrics.result().all;
  const double n = static_cast<double>(all.pixels);
  // Five standard errors of a proportion; the NLL per pixel has standard deviation 0.5 * sqrt(2).
  const auto tolerance = [n](double p) { return 5.0 * std::sqrt(p * (1.0 - p) / n); };
  EXPECT_NEAR(all.within_1sigma, 0.6827, tolerance(0.6827));
  EXPECT_NEAR(all.within_2sigma, 0.9545, tolerance(0.9545));
  const double sigma_mm = sigma_m * 1000.0;
  const double analytic_nll = 0.5 * std::log(2.0 * std::numbers::pi * sigma_mm * sigma_mm) + 0.5;
  EXPECT_NEAR(all.nll_mm, analytic_nll, 5.0 * 0.5 * std::sqrt(2.0) / std::sqrt(n));
  EXPECT_NEAR(all.rmse_mm_window, sigma_mm, 0.02);
  EXPECT_NEAR(all.l1_mm_window, sigma_mm * std::sqrt(2.0 / std::numbers::pi), 0.02);
}

TEST(TransitionMetrics, SpearmanIsOneForSigmaMonotoneInTheError) {
  const std::vector<float> truth = flat();
  std::vector<float> predicted(pixels), variance(pixels);
  for (std::size_t k = 0; k < pixels; ++k) {
    // Distinct errors 0.01 mm apart, alternating in sign; sigma grows with |error|.
    const double error_m = (k % 2 == 0 ? 1.0 : -1.0) * 1e-5 * static_cast<double>(k + 1);
    predicted[k] = static_cast<float>(truth[k] + error_m);
    variance[k] = static_cast<float>(4.0 * error_m * error_m);
  }
  TransitionMetricsAccumulator metrics;
  metrics.add(truth, truth, predicted, variance, Primitive::grasp_025, 1.0);
  const TransitionMetrics all = metrics.result().all;
  ASSERT_TRUE(all.spearman_sigma_error.has_value());
  EXPECT_NEAR(*all.spearman_sigma_error, 1.0, 1e-6);
}

TEST(TransitionMetrics, SpearmanIsNearZeroForSigmaIndependentOfTheError) {
  std::mt19937 random(3);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::uniform_real_distribution<float> any_variance(1e-6f, 1e-4f);
  TransitionMetricsAccumulator metrics;
  constexpr int pairs = 10;
  for (int pair = 0; pair < pairs; ++pair) {
    const std::vector<float> truth = bumpy_window(random);
    std::vector<float> predicted = truth, variance(pixels);
    for (std::size_t k = 0; k < pixels; ++k) {
      predicted[k] = static_cast<float>(predicted[k] + noise(random));
      variance[k] = any_variance(random);
    }
    metrics.add(truth, truth, predicted, variance, Primitive::grasp_086, 1.0);
  }
  const TransitionMetrics all = metrics.result().all;
  ASSERT_TRUE(all.spearman_sigma_error.has_value());
  EXPECT_NEAR(*all.spearman_sigma_error, 0.0, 5.0 / std::sqrt(static_cast<double>(pairs * pixels)));
}

TEST(TransitionMetrics, SpearmanSubsamplingStaysCloseToTheFullValue) {
  std::mt19937 random(5);
  std::normal_distribution<double> noise(0.0, 0.003);
  TransitionMetricsConfig capped;
  capped.max_pixels_for_spearman = 1000;
  TransitionMetricsAccumulator full, subsampled(capped);
  for (int pair = 0; pair < 4; ++pair) {
    const std::vector<float> truth = bumpy_window(random);
    std::vector<float> predicted = truth, variance(pixels);
    for (std::size_t k = 0; k < pixels; ++k) {
      const double error_m = noise(random);
      predicted[k] = static_cast<float>(predicted[k] + error_m);
      variance[k] = static_cast<float>(error_m * error_m + 1e-6 * (k % 7));  // correlated, not perfectly
    }
    full.add(truth, truth, predicted, variance, Primitive::shift_y, 0.0);
    subsampled.add(truth, truth, predicted, variance, Primitive::shift_y, 0.0);
  }
  const auto a = full.result().all.spearman_sigma_error, b = subsampled.result().all.spearman_sigma_error;
  ASSERT_TRUE(a && b);
  EXPECT_GT(*a, 0.3);
  EXPECT_NEAR(*a, *b, 0.1);
}

TEST(TransitionMetrics, ChangedRegionIsWhereTheTruthMovedBeyondTheThreshold) {
  std::vector<float> before = flat(), after = flat(), predicted = flat();
  // 100 pixels change by 20 mm (predicted 5 mm off), 200 by 3 mm (below the 4 mm threshold, predicted
  // exactly), the rest stays (predicted 1 mm off).
  for (std::size_t k = 0; k < pixels; ++k) {
    if (k < 100) {
      after[k] = floor_depth_m - 0.02f;
      predicted[k] = after[k] + 0.005f;
    } else if (k < 300) {
      after[k] = floor_depth_m - 0.003f;
      predicted[k] = after[k];
    } else {
      predicted[k] = after[k] - 0.001f;
    }
  }
  TransitionMetricsAccumulator metrics;
  metrics.add(before, after, predicted, {}, Primitive::grasp_025, 1.0);
  const TransitionMetrics all = metrics.result().all;
  EXPECT_EQ(all.changed_pixels, 100);
  EXPECT_NEAR(all.l1_mm_changed, 5.0, 1e-3);
  EXPECT_NEAR(all.l1_mm_window, (100 * 5.0 + (pixels - 300) * 1.0) / pixels, 1e-3);
}

TEST(TransitionMetrics, PixelsWithoutMeasurementAreExcluded) {
  std::vector<float> before = flat(), after = flat(), predicted = flat();
  before[0] = 0.0f;  // no measurement before
  after[1] = 0.0f;   // no measurement after
  predicted[0] = predicted[1] = 0.1f;  // wildly wrong where it must not count
  predicted[2] = 0.0f;  // a prediction of "no measurement" at a valid pixel is an error of 350 mm
  TransitionMetricsAccumulator metrics;
  metrics.add(before, after, predicted, {}, Primitive::grasp_025, 1.0);
  const TransitionMetrics all = metrics.result().all;
  EXPECT_EQ(all.pixels, static_cast<std::int64_t>(pixels - 2));
  EXPECT_EQ(all.changed_pixels, 0);
  EXPECT_NEAR(all.l1_mm_window, 350.0 / (pixels - 2), 1e-3);
  EXPECT_TRUE(std::isnan(all.l1_mm_changed));  // no changed pixels: undefined, null in JSON
  EXPECT_TRUE(to_json(all)["l1_mm_changed"].is_null());
}

TEST(TransitionMetrics, BadInputThrowsNamingIt) {
  TransitionMetricsAccumulator metrics;
  const std::vector<float> window = flat();
  const std::vector<float> short_window(pixels - 1, floor_depth_m);
  const auto message_of = [&](auto call) {
    try {
      call();
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no exception");
  };
  const std::string mismatch = message_of([&] { metrics.add(window, short_window, window, {}, Primitive::grasp_025, 1.0); });
  EXPECT_NE(mismatch.find("true_after has 4095 values"), std::string::npos) << mismatch;
  EXPECT_NE(mismatch.find("64 x 64"), std::string::npos) << mismatch;
  EXPECT_THROW(metrics.add(window, window, short_window, {}, Primitive::grasp_025, 1.0), std::invalid_argument);
  EXPECT_THROW(metrics.add(window, window, window, short_window, Primitive::grasp_025, 1.0), std::invalid_argument);
  EXPECT_THROW(metrics.add(short_window, short_window, short_window, {}, Primitive::grasp_025, 1.0),
               std::invalid_argument);  // 4095 is not n x n
  EXPECT_THROW(metrics.add({}, {}, {}, {}, Primitive::grasp_025, 1.0), std::invalid_argument);
  EXPECT_THROW(metrics.add(window, window, window, {}, Primitive::grasp_025, 1.5), std::invalid_argument);
  std::vector<float> negative(pixels, 1e-6f);
  negative[5] = -1e-6f;
  const std::string variance_message =
      message_of([&] { metrics.add(window, window, window, negative, Primitive::grasp_025, 1.0); });
  EXPECT_NE(variance_message.find("variance[5]"), std::string::npos) << variance_message;
  EXPECT_EQ(metrics.result().all.pairs, 0);  // nothing was added by the failed calls

  TransitionMetricsConfig bad;
  bad.variance_floor_m2 = -1.0;
  EXPECT_THROW(TransitionMetricsAccumulator{bad}, std::invalid_argument);

  // Any n x n works, not only 64 x 64.
  const std::vector<float> small(9, floor_depth_m);
  EXPECT_NO_THROW(metrics.add(small, small, small, {}, Primitive::grasp_025, 1.0));
}

TEST(TransitionMetrics, SplitsByPrimitiveAndReward) {
  TransitionMetricsAccumulator metrics;
  const std::vector<float> truth = flat();
  metrics.add(truth, truth, plus(truth, 0.001f), {}, Primitive::grasp_050, 1.0);  // success, 1 mm
  metrics.add(truth, truth, plus(truth, 0.003f), {}, Primitive::shift_x, 0.2);   // failure, 3 mm
  const TransitionMetricsReport report = metrics.result();
  EXPECT_EQ(report.all.pairs, 2);
  EXPECT_NEAR(report.all.l1_mm_window, 2.0, 1e-3);
  EXPECT_EQ(report.by_primitive[1].pairs, 1);
  EXPECT_NEAR(report.by_primitive[1].l1_mm_window, 1.0, 1e-3);
  EXPECT_NEAR(report.by_primitive[4].l1_mm_window, 3.0, 1e-3);
  EXPECT_EQ(report.by_primitive[0].pairs, 0);
  EXPECT_TRUE(std::isnan(report.by_primitive[0].l1_mm_window));
  EXPECT_NEAR(report.success.l1_mm_window, 1.0, 1e-3);
  EXPECT_NEAR(report.failure.l1_mm_window, 3.0, 1e-3);
  EXPECT_EQ(report.success.pairs + report.failure.pairs, 2);

  const nlohmann::json json = to_json(report);
  std::set<std::string> keys;
  for (const auto& [key, value] : json.items()) keys.insert(key);
  const std::set<std::string> expected = {"l1_mm_changed", "l1_mm_window",  "rmse_mm_changed", "rmse_mm_window",
                                          "within_1sigma", "within_2sigma", "spearman_sigma_error", "nll",
                                          "pairs",         "pixels",        "changed_pixels", "by_primitive",
                                          "by_reward",     "by_kind"};
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(json["by_primitive"].size(), 6u);
  EXPECT_TRUE(json["by_primitive"]["grasp_025"]["l1_mm_window"].is_null());
  EXPECT_NEAR(json["by_primitive"]["grasp_050"]["l1_mm_window"].get<double>(), 1.0, 1e-3);
  EXPECT_NEAR(json["by_reward"]["failure"]["l1_mm_window"].get<double>(), 3.0, 1e-3);
  EXPECT_TRUE(json["spearman_sigma_error"].is_null());  // no variance given: sigma is constant
  EXPECT_EQ(json["pairs"].get<int>(), 2);
}

// Grasps by outcome and shifts whatever their reward: the groups of the targets.
TEST(TransitionMetrics, SplitsByKindOfTransition) {
  TransitionMetricsAccumulator metrics;
  const std::vector<float> truth = flat();
  metrics.add(truth, truth, plus(truth, 0.001f), {}, Primitive::grasp_070, 1.0);  // successful grasp, 1 mm
  metrics.add(truth, truth, plus(truth, 0.002f), {}, Primitive::grasp_025, 0.0);  // failed grasp, 2 mm
  metrics.add(truth, truth, plus(truth, 0.004f), {}, Primitive::shift_y, 0.8);    // shift, 4 mm
  metrics.add(truth, truth, plus(truth, 0.006f), {}, Primitive::shift_x, 0.0);    // shift, 6 mm
  const TransitionMetricsReport report = metrics.result();
  EXPECT_EQ(report.successful_grasps.pairs, 1);
  EXPECT_NEAR(report.successful_grasps.l1_mm_window, 1.0, 1e-3);
  EXPECT_EQ(report.failed_grasps.pairs, 1);
  EXPECT_NEAR(report.failed_grasps.l1_mm_window, 2.0, 1e-3);
  EXPECT_EQ(report.shifts.pairs, 2);
  EXPECT_NEAR(report.shifts.l1_mm_window, 5.0, 1e-3);
  EXPECT_EQ(report.success.pairs, 2) << "by reward, the successful shift counts as a success";
  const nlohmann::json json = to_json(report);
  EXPECT_NEAR(json["by_kind"]["shifts"]["l1_mm_window"].get<double>(), 5.0, 1e-3);
  EXPECT_EQ(json["by_kind"]["failed_grasps"]["pairs"].get<int>(), 1);
  EXPECT_EQ(json["by_kind"]["successful_grasps"]["pixels"].get<int>(), static_cast<int>(truth.size()));
}

// A floor with a 3 cm cube (top 3 cm above it) at the centre and a 2 cm cube outside the jaws at
// x = +5.5 cm, separated from it by floor.
std::vector<float> cube_scene(std::vector<bool>& centre_cube, std::vector<bool>& neighbour) {
  std::vector<float> window = flat();
  centre_cube.assign(pixels, false);
  neighbour.assign(pixels, false);
  for (int row = 0; row < size_px; ++row) {
    for (int column = 0; column < size_px; ++column) {
      const std::size_t k = static_cast<std::size_t>(row) * size_px + column;
      const double x = offset_m(column), y = offset_m(row);
      if (std::abs(x) < 0.015 && std::abs(y) < 0.015) {
        window[k] = floor_depth_m - 0.03f;
        centre_cube[k] = true;
      } else if (std::abs(x - 0.055) < 0.01 && std::abs(y) < 0.01) {
        window[k] = floor_depth_m - 0.02f;
        neighbour[k] = true;
      }
    }
  }
  return window;
}

TEST(ObjectRemovedPrediction, RemovesExactlyTheGraspedCube) {
  std::vector<bool> centre_cube, neighbour;
  const std::vector<float> before = cube_scene(centre_cube, neighbour);
  const std::vector<float> after = object_removed_prediction(before, size_px, side_m, Primitive::grasp_050, 1.0);
  ASSERT_EQ(after.size(), pixels);
  int removed = 0;
  for (std::size_t k = 0; k < pixels; ++k) {
    if (centre_cube[k]) {
      EXPECT_FLOAT_EQ(after[k], floor_depth_m) << "cube pixel " << k;
      ++removed;
    } else {
      EXPECT_FLOAT_EQ(after[k], before[k]) << "pixel " << k << " outside the cube changed";
    }
  }
  EXPECT_EQ(removed, 14 * 14);  // pixel centres at odd mm: |x| < 15 mm holds 14 of them per axis
}

TEST(ObjectRemovedPrediction, FailuresAndShiftsChangeNothing) {
  std::vector<bool> centre_cube, neighbour;
  const std::vector<float> before = cube_scene(centre_cube, neighbour);
  EXPECT_EQ(object_removed_prediction(before, size_px, side_m, Primitive::grasp_050, 0.0), before);
  EXPECT_EQ(object_removed_prediction(before, size_px, side_m, Primitive::shift_x, 1.0), before);
  EXPECT_EQ(object_removed_prediction(before, size_px, side_m, Primitive::shift_y, 0.0), before);
}

TEST(ObjectRemovedPrediction, StopsAtTheJawsAndTheHalfLength) {
  // Two 2 cm high bars on the floor crossing the window, one along x and one along y: of each only the
  // part between the jaws (|x| <= opening/2 + finger thickness) and within object_half_length_m along y
  // goes, filled with the floor seen beside the bars.
  const double half_opening_m = 0.5 * 0.025 + 0.01;
  constexpr float bar_depth_m = floor_depth_m - 0.02f;
  for (const bool along_x : {true, false}) {
    std::vector<float> before = flat();
    for (int row = 0; row < size_px; ++row) {
      for (int column = 0; column < size_px; ++column) {
        if (std::abs(offset_m(along_x ? row : column)) < 0.01) before[static_cast<std::size_t>(row) * size_px + column] = bar_depth_m;
      }
    }
    const std::vector<float> after = object_removed_prediction(before, size_px, side_m, Primitive::grasp_025, 1.0);
    int removed = 0;
    for (int row = 0; row < size_px; ++row) {
      for (int column = 0; column < size_px; ++column) {
        const std::size_t k = static_cast<std::size_t>(row) * size_px + column;
        const bool inside = std::abs(offset_m(column)) <= half_opening_m + 1e-9 &&
                            std::abs(offset_m(row)) <= object_half_length_m + 1e-9;
        const bool bar = before[k] == bar_depth_m;
        EXPECT_FLOAT_EQ(after[k], bar && inside ? floor_depth_m : before[k])
            << (along_x ? "bar along x" : "bar along y") << ", column " << column << " row " << row;
        removed += bar && inside ? 1 : 0;
      }
    }
    // Pixel centres at odd mm: the bar is 10 pixels wide; 22 lie within 22.5 mm of the centre along x
    // and 36 within 35 mm (the outermost exactly on the limit) along y.
    EXPECT_EQ(removed, along_x ? 10 * 22 : 10 * 36);
  }
}

TEST(ObjectRemovedPrediction, RejectsBadSizes) {
  EXPECT_THROW(object_removed_prediction(flat(), 63, side_m, Primitive::grasp_050, 1.0), std::invalid_argument);
  EXPECT_THROW(object_removed_prediction(flat(), size_px, 0.0, Primitive::grasp_050, 1.0), std::invalid_argument);
  EXPECT_THROW(object_removed_prediction(flat(), 0, side_m, Primitive::grasp_050, 1.0), std::invalid_argument);
}

TEST(TransitionGrid, HasOneRowPerExampleAndLabelledColumns) {
  std::vector<bool> centre_cube, neighbour;
  const std::vector<float> before = cube_scene(centre_cube, neighbour);
  const std::vector<float> after = object_removed_prediction(before, size_px, side_m, Primitive::grasp_050, 1.0);
  std::vector<float> variance(pixels, 0.0f);
  variance[0] = 4e-6f;  // the largest sigma (2 mm): red with the automatic scale
  std::vector<TransitionGridExample> examples;
  for (int e = 0; e < 3; ++e) {
    examples.push_back({before, after, {{after, variance}, {after, {}}}});
  }
  examples[0].before_m[0] = 0.0f;  // no measurement: black

  const TransitionGrid grid = transition_grid(examples, {"model", "object removed"});
  const std::vector<std::string> labels = {"before", "true after", "model prediction", "model sigma",
                                           "object removed prediction"};
  EXPECT_EQ(grid.column_labels, labels);
  constexpr int scaled = 2 * size_px, gap = 2;
  EXPECT_EQ(grid.image.width, 5 * scaled + 4 * gap);
  EXPECT_EQ(grid.image.height, 3 * scaled + 2 * gap);
  ASSERT_EQ(grid.image.rgb.size(), static_cast<std::size_t>(grid.image.width) * grid.image.height * 3);

  const auto pixel = [&grid](int x, int y) {
    const std::size_t k = (static_cast<std::size_t>(y) * grid.image.width + x) * 3;
    return std::array<int, 3>{grid.image.rgb[k], grid.image.rgb[k + 1], grid.image.rgb[k + 2]};
  };
  EXPECT_EQ(pixel(1, 1), (std::array<int, 3>{0, 0, 0}));  // no measurement, upscaled to 2 x 2
  // Nearer is brighter: the cube top (centre) is lighter than the floor, and the floor is not black.
  const int cube = pixel(scaled / 2, scaled / 2)[0], floor = pixel(4, scaled / 2)[0];
  EXPECT_GT(cube, floor);
  EXPECT_GT(floor, 0);
  const int sigma_column = 3 * (scaled + gap);
  EXPECT_EQ(pixel(sigma_column, 0), (std::array<int, 3>{128, 0, 0}));         // sigma max: dark red
  EXPECT_EQ(pixel(sigma_column + 10, 10), (std::array<int, 3>{0, 0, 128}));   // sigma 0: dark blue

  TransitionGridOptions big;
  big.upscale = 3;
  big.sigma_max_m = 0.004;
  const TransitionGrid bigger = transition_grid(examples, {"model", "object removed"}, big);
  EXPECT_EQ(bigger.image.width, 5 * 3 * size_px + 4 * gap);

  std::vector<TransitionGridExample> wrong = examples;
  wrong[1].outputs.pop_back();
  EXPECT_THROW(transition_grid(wrong, {"model", "object removed"}), std::invalid_argument);
  EXPECT_THROW(transition_grid({}, {"model"}), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
