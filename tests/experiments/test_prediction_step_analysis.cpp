// The analysis of grasps over the prediction step (Fig. 7, eq. 9) on hand-made data with known answers,
// and the random-horizon predictor of the experiment.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "pickahead/experiments/prediction_step_analysis.hpp"
#include "pickahead/experiments/random_horizon.hpp"

namespace pickahead {
namespace {

// The paper's regression (IV-B): rate = -0.00354 t^2 - 0.0228 t + 0.987.
const std::vector<double> paper_fit = {0.987, -0.0228, -0.00354};

TEST(PredictionStepAnalysis, PaperCoefficientsGiveTStarOf2Point7ByEquation9AsWritten) {
  const double t = optimal_prediction_step(paper_fit, 6.5, 2.5, 10.0);
  // Independently: d/dt [rate / (t_G + t_I / t)] = 0 is the cubic
  // 2 c2 t_G t^3 + (c1 t_G + 3 c2 t_I) t^2 + 2 c1 t_I t + c0 t_I = 0.
  const double c0 = paper_fit[0], c1 = paper_fit[1], c2 = paper_fit[2];
  const double cubic = 2 * c2 * 6.5 * t * t * t + (c1 * 6.5 + 3 * c2 * 2.5) * t * t + 2 * c1 * 2.5 * t + c0 * 2.5;
  // Comparing PPH values at its flat maximum pins t to about sqrt(machine epsilon).
  EXPECT_NEAR(cubic, 0.0, 1e-5);
  EXPECT_NEAR(t, 2.690, 0.001);  // the paper states 3.2; its own coefficients give 2.69
  for (const double other : {1.0, 2.0, 2.5, 3.0, 3.2, 5.0}) {
    EXPECT_GT(picks_per_hour(paper_fit, t, 6.5, 2.5), picks_per_hour(paper_fit, other, 6.5, 2.5)) << other;
  }
  // A rate that does not fall: the largest step wins.
  EXPECT_DOUBLE_EQ(optimal_prediction_step({0.9, 0.0, 0.0}, 6.5, 2.5, 7.0), 7.0);
  EXPECT_THROW(optimal_prediction_step(paper_fit, 6.5, 2.5, 0.0), std::invalid_argument);
  EXPECT_THROW(optimal_prediction_step(paper_fit, 0.0, 2.5, 5.0), std::invalid_argument);
}

TEST(PredictionStepAnalysis, ReliabilityTableOnHandMadeData) {
  // 10 bins: bin 0 {0.05 -> 0, -0.2 -> 1 (clamped to 0)}, bin 1 {0.15 -> 0, 0.15 -> 1}, bin 9 {0.95 x 3 -> 1,
  // 1.0 -> 0}.
  const std::vector<double> estimates = {0.05, -0.2, 0.15, 0.15, 0.95, 0.95, 0.95, 1.0};
  const std::vector<double> outcomes = {0, 1, 0, 1, 1, 1, 1, 0};
  const Reliability r = reliability_table(estimates, outcomes, 10);
  ASSERT_EQ(r.bins.size(), 10u);
  EXPECT_EQ(r.count, 8);
  EXPECT_EQ(r.bins[0].count, 2);
  EXPECT_NEAR(r.bins[0].mean_estimate, 0.025, 1e-12);
  EXPECT_NEAR(r.bins[0].success_rate, 0.5, 1e-12);
  EXPECT_EQ(r.bins[1].count, 2);
  EXPECT_EQ(r.bins[9].count, 4);
  EXPECT_NEAR(r.bins[9].mean_estimate, 0.9625, 1e-12);
  EXPECT_NEAR(r.bins[9].success_rate, 0.75, 1e-12);
  EXPECT_NEAR(r.bins[9].lower, 0.9, 1e-12);
  const double ece = (2 * 0.475 + 2 * 0.35 + 4 * 0.2125) / 8;
  EXPECT_NEAR(r.expected_calibration_error, ece, 1e-12);
  // A calibrated table has no error.
  EXPECT_NEAR(reliability_table({0.25, 0.25, 0.25, 0.25}, {1, 0, 0, 0}, 4).expected_calibration_error, 0.0, 1e-12);
  EXPECT_THROW(reliability_table({0.5}, {}, 10), std::invalid_argument);
  EXPECT_THROW(reliability_table({0.5}, {1}, 0), std::invalid_argument);
}

// Steps 0..10 with 1000 grasps each, grasp rate exactly 0.95 - 0.01 t - 0.002 t^2 (multiples of 0.001),
// sigma_a^2 exactly 0.01 t.
std::vector<StepRecord> synthetic_records() {
  std::vector<StepRecord> records;
  for (int t = 0; t <= 10; ++t) {
    const int successes = static_cast<int>(std::lround(1000 * (0.95 - 0.01 * t - 0.002 * t * t)));
    for (int k = 0; k < 1000; ++k) {
      StepRecord r;
      r.step = t;
      r.success = k < successes;
      r.estimated_reward = 0.9;
      r.sigma_a = std::sqrt(0.01 * t);
      r.objects_left = 25 - t;
      if (t > 0) {
        r.sigma2_literal = 4 * 0.01 * t;
        r.sigma2_shortcut = 0.5 * 0.01 * t;
        r.sigma2_mc = 9 * 0.01 * t * (1 + 0.1 * (k % 2));
      }
      records.push_back(r);
    }
  }
  return records;
}

TEST(PredictionStepAnalysis, FitTStarAndSigmaImageOnSyntheticData) {
  StepAnalysisConfig config;
  config.alpha = 1.0;
  const PredictionStepAnalysis a = analyse_prediction_steps(synthetic_records(), config);
  ASSERT_EQ(a.steps.size(), 11u);
  EXPECT_EQ(a.attempts, 11000);
  EXPECT_NEAR(a.fit[0], 0.95, 1e-9);
  EXPECT_NEAR(a.fit[1], -0.01, 1e-9);
  EXPECT_NEAR(a.fit[2], -0.002, 1e-9);
  EXPECT_NEAR(a.t_star, optimal_prediction_step({0.95, -0.01, -0.002}, 6.5, 2.5, 10.0), 1e-6);
  EXPECT_GT(a.t_star, 1.0);
  EXPECT_LT(a.t_star, 10.0);
  EXPECT_FALSE(a.t_star_at_boundary);
  // sigma_a^2 = 0.01 t exactly: the power law a t^b has a = 0.01, b = 1.
  EXPECT_NEAR(a.sigma_a2_power_a, 0.01, 1e-9);
  EXPECT_NEAR(a.sigma_a2_power_b, 1.0, 1e-9);
  EXPECT_NEAR(a.sigma_image2, 0.01 * a.t_star, 1e-9);
  const StepStatistics& s3 = a.steps[3];
  EXPECT_EQ(s3.attempts, 1000);
  EXPECT_NEAR(s3.grasp_rate, 0.902, 1e-12);
  EXPECT_NEAR(s3.grasp_rate_stderr, std::sqrt(0.902 * 0.098 / 1000), 1e-12);
  EXPECT_NEAR(s3.sigma_a2_mean, 0.03, 1e-12);
  EXPECT_NEAR(s3.sigma_a2_stderr, 0.0, 1e-12);
  EXPECT_NEAR(s3.objects_left_mean, 22.0, 1e-12);
  EXPECT_NEAR(s3.lower_bound_mean, 0.9 - std::sqrt(0.03), 1e-12);
  // Calibration of psi = 0.9 at step 3: one bin, |0.902 - 0.9|.
  EXPECT_NEAR(s3.ece_psi, 0.002, 1e-9);
  EXPECT_NEAR(s3.ece_lower_bound, std::abs(0.902 - (0.9 - std::sqrt(0.03))), 1e-9);
  // Sigma forms: ratios to the Monte-Carlo mean (9.45 x exact on average).
  EXPECT_EQ(a.exact_vs_mc.count, 10000);
  EXPECT_NEAR(a.exact_vs_mc.ratio, 1.0 / 9.45, 1e-9);
  EXPECT_NEAR(a.literal_vs_mc.ratio, 4.0 / 9.45, 1e-9);
  EXPECT_NEAR(a.shortcut_vs_mc.ratio, 0.5 / 9.45, 1e-9);
  EXPECT_NEAR(a.sigma_scale_mc, std::sqrt(9.45), 1e-9);
  EXPECT_GT(a.exact_vs_mc.spearman, 0.9);
  EXPECT_EQ(a.steps[4].sigma_forms.count, 1000);
  EXPECT_NEAR(a.steps[4].sigma_forms.mc, 9.45 * 0.04, 1e-9);
  EXPECT_EQ(a.steps[0].sigma_forms.count, 0);
}

TEST(PredictionStepAnalysis, SigmaImageFromAPowerLawOfSigma2) {
  // sigma_a^2 = 2e-4 t^2.5 (0 at t = 0), unequal attempts per step: a and b come back, sigma_image^2 at t*.
  std::vector<StepRecord> records;
  for (int t = 0; t <= 8; ++t) {
    for (int k = 0; k < 10 + 7 * (t % 3); ++k) {
      StepRecord r;
      r.step = t;
      r.success = k % 4 != 0 || t < 2;
      r.estimated_reward = 0.9;
      r.sigma_a = std::sqrt(2e-4 * std::pow(t, 2.5));
      records.push_back(r);
    }
  }
  const PredictionStepAnalysis a = analyse_prediction_steps(records);
  EXPECT_NEAR(a.sigma_a2_power_a, 2e-4, 1e-12);
  EXPECT_NEAR(a.sigma_a2_power_b, 2.5, 1e-9);
  EXPECT_NEAR(a.sigma_image2, 2e-4 * std::pow(a.t_star, 2.5), 1e-12);
  // Without uncertainty on any step there is no fit: sigma_image^2 is 0.
  for (StepRecord& r : records) r.sigma_a = 0.0;
  EXPECT_EQ(analyse_prediction_steps(records).sigma_image2, 0.0);
}

TEST(PredictionStepAnalysis, AlphaOfTheBestCalibration) {
  // psi 0.9 and sigma_a 0.1 on every predicted grasp, half of which succeed: psi - alpha sigma_a is
  // calibrated at alpha = 4 (0.5), which the grid finds to its spacing.
  std::vector<StepRecord> records;
  for (int k = 0; k < 200; ++k) {
    StepRecord r;
    r.step = 1 + k % 3;
    r.estimated_reward = 0.9;
    r.sigma_a = 0.1;
    r.success = k % 2 == 0;
    records.push_back(r);
  }
  StepAnalysisConfig config;
  const PredictionStepAnalysis a = analyse_prediction_steps(records, config);
  EXPECT_NEAR(a.alpha_best_ece, 4.0, 0.4);
  EXPECT_LT(a.ece_at_alpha_best, 0.04);
  EXPECT_NEAR(a.psi_predicted.expected_calibration_error, 0.4, 1e-9);
  EXPECT_EQ(a.psi_predicted.count, 200);
  EXPECT_EQ(a.steps[0].attempts, 0);  // no grasp at t = 0: the step is listed empty
}

TEST(PredictionStepAnalysis, JsonHasTheIssuesFields) {
  const nlohmann::json j = analyse_prediction_steps(synthetic_records()).to_json();
  ASSERT_TRUE(j.at("steps").is_array());
  ASSERT_EQ(j["steps"].size(), 11u);
  for (const char* key : {"step", "attempts", "grasp_rate", "grasp_rate_stderr", "sigma_a2_mean", "sigma_a2_stderr",
                          "objects_left_mean"}) {
    EXPECT_TRUE(j["steps"][2].contains(key)) << key;
  }
  EXPECT_EQ(j["steps"][2]["step"], 2);
  EXPECT_EQ(j["steps"][2]["attempts"], 1000);
  ASSERT_EQ(j.at("fit").size(), 3u);
  EXPECT_NEAR(j["fit"][0].get<double>(), 0.95, 1e-9);
  for (const char* key : {"t_star", "sigma_image2", "sigma_a2_fit", "pph_at_t_star", "alpha", "grasp_s", "image_s"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  const auto& calibration = j.at("calibration");
  for (const char* key : {"by_step", "psi", "lower_bound", "psi_predicted", "lower_bound_predicted", "alpha_best_ece"}) {
    EXPECT_TRUE(calibration.contains(key)) << key;
  }
  EXPECT_EQ(calibration["psi"]["bins"].size(), 10u);
  EXPECT_TRUE(calibration["psi"].contains("ece"));
  const auto& forms = j.at("sigma_forms");
  EXPECT_EQ(forms.at("by_step").size(), 10u);  // steps 1..10
  EXPECT_NEAR(forms["by_step"][0]["exact_to_mc"].get<double>(), 1.0 / 9.45, 1e-9);
  for (const char* key : {"exact", "literal", "shortcut", "sigma_scale_mc"}) EXPECT_TRUE(forms.contains(key)) << key;
  EXPECT_THROW(analyse_prediction_steps({}), std::invalid_argument);
}

TEST(PredictionStepAnalysis, RecordsRoundTripThroughJson) {
  std::vector<StepRecord> records = synthetic_records();
  records[5].episode_seed = 1234;
  const std::vector<StepRecord> back = step_records_from_json(nlohmann::json::parse(step_records_to_json(records).dump()));
  ASSERT_EQ(back.size(), records.size());
  for (const std::size_t k : {std::size_t{5}, std::size_t{1000}, std::size_t{5555}}) {
    EXPECT_EQ(back[k].episode_seed, records[k].episode_seed);
    EXPECT_EQ(back[k].step, records[k].step);
    EXPECT_EQ(back[k].success, records[k].success);
    EXPECT_EQ(back[k].objects_left, records[k].objects_left);
    EXPECT_DOUBLE_EQ(back[k].sigma_a, records[k].sigma_a);
    EXPECT_EQ(back[k].sigma2_mc, records[k].sigma2_mc);
    EXPECT_EQ(back[k].sigma2_literal, records[k].sigma2_literal);
  }
  EXPECT_FALSE(back[5].sigma2_mc.has_value());  // step 0: not measured, null in the JSON
  EXPECT_TRUE(back[1000].sigma2_mc.has_value());
  // psi on the truth: kept when recorded, absent in the records of older runs.
  records[7].psi_truth = 0.25;
  nlohmann::json with_truth = step_records_to_json(records);
  EXPECT_EQ(step_records_from_json(with_truth)[7].psi_truth, 0.25);
  with_truth[7].erase("psi_truth");
  EXPECT_FALSE(step_records_from_json(with_truth)[7].psi_truth.has_value());
  EXPECT_THROW(step_records_from_json(nlohmann::json::parse(R"([{"step": 1}])")), nlohmann::json::exception);
}

TEST(PredictionStepAnalysis, PlotShowsRatesSigmaAndTStar) {
  const PredictionStepAnalysis a = analyse_prediction_steps(synthetic_records());
  const std::string svg = prediction_step_svg(a, "synthetic");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("t* = "), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  // 11 rate points and 11 sigma points.
  std::size_t circles = 0;
  for (std::size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++circles;
  EXPECT_EQ(circles, 22u);
}

// ---- the random horizon ----

// Predicts every next state as the same image one step further.
class CountingPredictor final : public ObservationPredictor {
 public:
  int calls = 0;
  std::optional<Observation> predict(const Observation& before, const Choice&, const Outcome&) override {
    ++calls;
    Observation after = before;
    after.source = ImageSource::predicted;
    ++after.steps_since_image;
    return after;
  }
};

// Predicted actions after each of `images` measured images.
std::vector<int> horizons(RandomHorizonPredictor& predictor, int images) {
  std::vector<int> out;
  for (int i = 0; i < images; ++i) {
    std::optional<Observation> state = Observation::measured(OrthographicImage(4, 4, 100.0, 0.2, 0.4), 0, {}, i + 1);
    int predicted = 0;
    while ((state = predictor.predict(*state, Choice{}, Outcome{}))) ++predicted;
    out.push_back(predicted);
  }
  return out;
}

// sigma_a against the error of psi on the truth, on records whose errors are known.
TEST(SigmaCalibration, SharesWithinOneAndTwoSigmaAndRmsByStepAndBin) {
  const auto record = [](int step, double sigma, double estimate, std::optional<double> truth) {
    StepRecord r;
    r.step = step;
    r.sigma_a = sigma;
    r.estimated_reward = estimate;
    r.psi_truth = truth;
    return r;
  };
  const std::vector<StepRecord> records = {
      record(0, 0.0, 0.90, 0.90),   // a measured image: the sensor model's share, t = 0 only
      record(1, 0.1, 0.80, 0.75),   // |e| 0.05: within 1 sigma
      record(1, 0.1, 0.80, 0.85),   // 0.05
      record(1, 0.1, 0.80, 0.65),   // 0.15: within 2 sigma only
      record(2, 0.2, 0.50, 0.95),   // 0.45: outside 2 sigma
      record(2, 0.2, 0.50, std::nullopt),  // no truth: left out
  };
  const SigmaCalibration c = sigma_calibration(records, 2);
  EXPECT_EQ(c.count, 4);
  EXPECT_NEAR(c.all.within_1sigma, 0.5, 1e-12);
  EXPECT_NEAR(c.all.within_2sigma, 0.75, 1e-12);
  EXPECT_NEAR(c.all.rms_error, std::sqrt((0.0025 + 0.0025 + 0.0225 + 0.2025) / 4), 1e-9);
  EXPECT_NEAR(c.all.rms_sigma_a, std::sqrt((3 * 0.01 + 0.04) / 4), 1e-12);
  EXPECT_NEAR(c.all.mean_abs_error, (0.05 + 0.05 + 0.15 + 0.45) / 4, 1e-12);
  ASSERT_EQ(c.by_step.size(), 3u);
  EXPECT_EQ(c.by_step[0].step, 0);
  EXPECT_EQ(c.by_step[0].count, 1);
  EXPECT_NEAR(c.by_step[0].rms_error, 0.0, 1e-12);
  EXPECT_EQ(c.by_step[1].step, 1);
  EXPECT_EQ(c.by_step[1].count, 3);
  EXPECT_NEAR(c.by_step[1].within_1sigma, 2.0 / 3, 1e-12);
  EXPECT_EQ(c.by_step[2].step, 2);
  EXPECT_EQ(c.by_step[2].count, 1);
  // Two bins of equal counts by sigma_a: the two smallest sigmas, then the rest.
  ASSERT_EQ(c.bins.size(), 2u);
  EXPECT_EQ(c.bins[0].count, 2);
  EXPECT_EQ(c.bins[1].count, 2);
  EXPECT_DOUBLE_EQ(c.bins[0].sigma_upper, 0.1);
  EXPECT_DOUBLE_EQ(c.bins[1].sigma_upper, 0.2);
  EXPECT_EQ(c.to_json().at("by_step").size(), 3u);
  EXPECT_EQ(sigma_calibration({record(1, 0.1, 0.5, std::nullopt)}).count, 0);
}

TEST(RandomHorizon, PredictsHActionsAfterEachImageWithHUniform) {
  CountingPredictor inner;
  RandomHorizonPredictor predictor(inner, 1, 11, 42);
  const std::vector<int> h = horizons(predictor, 1100);
  std::vector<int> histogram(12, 0);
  int total = 0;
  for (const int k : h) {
    ASSERT_GE(k, 1);
    ASSERT_LE(k, 11);
    ++histogram[static_cast<std::size_t>(k)];
    total += k;
  }
  EXPECT_EQ(inner.calls, total);  // every predicted state came from the inner predictor
  for (int k = 1; k <= 11; ++k) EXPECT_GT(histogram[static_cast<std::size_t>(k)], 60) << "H = " << k;  // ~100 each
  // Seeded: the same seed, the same horizons.
  CountingPredictor other;
  RandomHorizonPredictor again(other, 1, 11, 42);
  EXPECT_EQ(horizons(again, 1100), h);
  // H = 0: every action is followed by an image.
  RandomHorizonPredictor none(inner, 0, 0, 1);
  EXPECT_EQ(horizons(none, 3), std::vector<int>(3, 0));
  EXPECT_THROW(RandomHorizonPredictor(inner, 3, 2, 1), std::invalid_argument);
  EXPECT_THROW(RandomHorizonPredictor(inner, -1, 2, 1), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead
