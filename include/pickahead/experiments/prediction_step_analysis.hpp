#pragma once
// The analysis of grasps over the prediction step t (paper IV-B, Fig. 7 and eq. 9): per step the grasp
// rate and sigma_a^2, the quadratic fit of the grasp rate, the step t* that maximises the picks per hour
// of eq. 9, the threshold sigma_image^2 = sigma_a^2 at t*, the calibration of the estimated reward, and
// the forms of sigma_a against a Monte-Carlo reference. Works on records of executed grasps, so that it
// is tested on hand-made data; the experiment that records them is grasp_rate_vs_step.hpp.
// LibTorch-free.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/robot/robot.hpp"

namespace pickahead {

// ---- eq. 9 (the polynomial fits: stats/polynomial.hpp) ----

// Eq. 9 as the paper writes it: PPH(t) = rate(t) / (t_G + t_I / t) * 3600 (rate the polynomial), t > 0.
double picks_per_hour(const std::vector<double>& rate, double t, double grasp_s, double image_s);
// The continuous t in (0, t_max] that maximises picks_per_hour (a fine grid, then golden-section
// refinement around its best point). Throws std::invalid_argument for t_max <= 0 or non-positive times.
double optimal_prediction_step(const std::vector<double>& rate, double grasp_s, double image_s, double t_max);

// ---- calibration ----

struct ReliabilityBin {
  double lower = 0.0, upper = 0.0;  // estimate range [lower, upper) (the last bin includes 1)
  int count = 0;
  double mean_estimate = 0.0;  // of the estimates in the bin (clamped to [0, 1])
  double success_rate = 0.0;   // of their outcomes
};

struct Reliability {
  std::vector<ReliabilityBin> bins;
  int count = 0;
  // Expected calibration error: sum over bins of count / total * |success rate - mean estimate|.
  double expected_calibration_error = 0.0;
  nlohmann::json to_json() const;
};

// Reliability table of estimated success probabilities against outcomes (1 success, 0 failure) in
// `bins` equal bins of [0, 1]; estimates outside [0, 1] (a lower bound below 0) count as clamped.
// Throws std::invalid_argument for sizes that differ or bins < 1.
Reliability reliability_table(const std::vector<double>& estimates, const std::vector<double>& outcomes, int bins);

// ---- records and the analysis ----

// One executed grasp: the state it was chosen on, what the policy expected, what the robot measured.
struct StepRecord {
  std::uint64_t episode_seed = 0;
  int step = 0;                    // t of the state the grasp was chosen on (0: a measured image)
  double estimated_reward = 0.0;   // psi of the chosen action
  double sigma_a = 0.0;            // eq. 6 exact, what the policy used (0 on a measured image)
  bool success = false;            // the gripper's measurement
  int objects_left = 0;            // in the bin before the grasp
  // The other forms of sigma_a^2 at the chosen action, on predicted states when measured (reward^2):
  std::optional<double> sigma2_literal;   // eq. 8 as written, (sum |g| Sigma)^2
  std::optional<double> sigma2_shortcut;  // the original implementation's shortcut
  std::optional<double> sigma2_mc;        // Monte-Carlo reference (grasp_rate_vs_step.hpp)
  // psi of the same grasp (same map cell) on the true state, which a simulation can show: on predicted
  // states the error of estimated_reward that sigma_a stands for (when recorded).
  std::optional<double> psi_truth;
};

// Records as a JSON array of objects (the optional forms null when not measured), and back; the
// reading throws nlohmann::json exceptions naming a missing or mistyped field.
nlohmann::json step_records_to_json(const std::vector<StepRecord>& records);
std::vector<StepRecord> step_records_from_json(const nlohmann::json& json);

struct StepAnalysisConfig {
  double alpha = 1.0;  // of the policy's lower bound psi - alpha sigma_a, for its calibration
  double grasp_s = RobotTimeModel{}.grasp_s;  // t_G of eq. 9 (the paper's 6.5 s)
  double image_s = RobotTimeModel{}.image_s;  // t_I of eq. 9 (the paper's 2.5 s)
  int calibration_bins = 10;
  // alpha_best_ece: the alpha of this grid (0, then geometric from alpha_grid_min to alpha_grid_max)
  // whose lower bound has the smallest calibration error on the predicted states.
  double alpha_grid_min = 0.01;
  double alpha_grid_max = 1000.0;
  int alpha_grid_points = 121;
};

struct SigmaFormMeans {
  int count = 0;  // grasps with every form measured
  double exact = 0.0, literal = 0.0, shortcut = 0.0, mc = 0.0;  // mean sigma_a^2 (reward^2)
};

struct StepStatistics {
  int step = 0;
  int attempts = 0;
  int successes = 0;
  double grasp_rate = 0.0;
  double grasp_rate_stderr = 0.0;  // binomial: sqrt(p (1 - p) / n)
  double sigma_a2_mean = 0.0;      // eq. 6 sigma_a^2 of the chosen grasps
  double sigma_a2_stderr = 0.0;    // standard deviation / sqrt(n)
  double objects_left_mean = 0.0;
  double estimated_reward_mean = 0.0;
  double lower_bound_mean = 0.0;   // psi - alpha sigma_a
  double ece_psi = 0.0;            // calibration error of psi at this step
  double ece_lower_bound = 0.0;    // of psi - alpha sigma_a
  SigmaFormMeans sigma_forms;
};

struct SigmaFormCorrelation {
  int count = 0;
  double pearson = 0.0;   // of sigma_a (not squared) with the Monte-Carlo sigma
  double spearman = 0.0;  // rank correlation (the same for sigma and sigma^2)
  double ratio = 0.0;     // mean sigma^2 of the form / mean Monte-Carlo sigma^2
};

struct PredictionStepAnalysis {
  std::vector<StepStatistics> steps;  // steps 0 .. the largest with a grasp (steps without one: attempts 0)
  std::vector<double> fit;            // grasp rate c0 + c1 t + c2 t^2, weighted by attempts
  // Mean sigma_a^2 over t as a power law a t^b, for sigma_image^2: a least-squares line through
  // (log t, log mean sigma_a^2) of the steps t >= 1 with a positive mean, weighted by attempts.
  // sigma_a^2 = 0 at t = 0 (eq. 7) and grows faster than t (Sigma^2 adds up, the chosen grasps get
  // riskier), which a quadratic in t fits badly at small t (it went negative there on real runs).
  double sigma_a2_power_a = 0.0;
  double sigma_a2_power_b = 0.0;
  double t_star = 0.0;                // argmax of eq. 9 over (0, largest step]
  bool t_star_at_boundary = false;    // t* is the largest step: eq. 9 still rises there
  double pph_at_t_star = 0.0;         // eq. 9 at t* (picks per hour of the fit)
  double sigma_image2 = 0.0;          // a t*^b (0 without two steps t >= 1 with sigma_a^2 > 0)
  int attempts = 0;
  double grasp_rate = 0.0;
  // Calibration of psi and of the lower bound, over all grasps and over those on predicted states.
  Reliability psi_all, lower_bound_all, psi_predicted, lower_bound_predicted;
  double alpha_best_ece = 0.0;        // see StepAnalysisConfig
  double ece_at_alpha_best = 0.0;
  // Forms of sigma_a against the Monte-Carlo reference, on predicted states (count 0: not measured).
  SigmaFormCorrelation exact_vs_mc, literal_vs_mc, shortcut_vs_mc;
  // sqrt(mean MC sigma^2 / mean exact sigma^2): the factor that would put eq. 6 at the reference's level.
  double sigma_scale_mc = 0.0;
  StepAnalysisConfig config;

  // {"steps": [{"step", "attempts", "grasp_rate", "grasp_rate_stderr", "sigma_a2_mean", "sigma_a2_stderr",
  // ...}], "fit", "t_star", "sigma_image2", "calibration", "sigma_forms", ...}
  nlohmann::json to_json() const;
};

// ---- calibration of sigma_a against the truth ----

// Grasps on predicted states with psi on the true state: how well sigma_a describes the error
// e = psi (predicted) - psi (true). Calibrated, |e| <= sigma_a for 68 % and <= 2 sigma_a for 95 % of them
// (were e Gaussian), and RMS(e) equals the RMS of sigma_a.
struct SigmaCalibrationGroup {
  int step = 0;  // t (by_step; 0 elsewhere)
  double sigma_lower = 0.0, sigma_upper = 0.0;  // the group's sigma_a range
  int count = 0;
  double rms_sigma_a = 0.0;
  double rms_error = 0.0;
  double mean_abs_error = 0.0;
  double within_1sigma = 0.0, within_2sigma = 0.0;  // shares
};

struct SigmaCalibration {
  int count = 0;                                // grasps on predicted states with a truth
  SigmaCalibrationGroup all;                    // of those
  // t = 0, 1, 2, ... (steps with a grasp); t = 0 (sigma_a = 0, a measured image against the truth without
  // the sensor model) is the error that comes from the sensor model, not from the prediction.
  std::vector<SigmaCalibrationGroup> by_step;
  std::vector<SigmaCalibrationGroup> bins;      // by sigma_a, equal counts (the reliability diagram of sigma)
  // {"count", "all", "by_step", "bins"}, each group {"step", "sigma_lower", "sigma_upper", "count", "rms_sigma_a",
  // "rms_error", "mean_abs_error", "within_1sigma", "within_2sigma"}
  nlohmann::json to_json() const;
};

// Over the records with psi_truth (none: count 0); `bins` bins of about equal counts by sigma_a (t >= 1).
SigmaCalibration sigma_calibration(const std::vector<StepRecord>& records, int bins = 8);

// Throws std::invalid_argument without records or with a negative step.
PredictionStepAnalysis analyse_prediction_steps(const std::vector<StepRecord>& records,
                                                const StepAnalysisConfig& config = {});

// The Fig. 7-like plot (SVG): grasp rate with standard-error bars and its fit on the left axis, mean
// sigma_a^2 with standard-error bars and its fit on the right axis, t* marked.
std::string prediction_step_svg(const PredictionStepAnalysis& analysis, const std::string& title);

}  // namespace pickahead
