#pragma once
// Evaluation of transition-model predictions (the paper's Table I / Fig. 5): how far a predicted depth
// window after an action is from the true one, and whether its per-pixel uncertainty is calibrated.
// LibTorch-free: it sees only depth windows, so any predictor (the learned model or a baseline) can be
// scored with the same code.
//
// Windows are n x n row-major depths in meters from the camera (0 = no measurement), aligned with the
// gripper as crop_window cuts them: columns along gripper x (the jaws' closing direction), rows along
// gripper y, side side_m centred at the action pose.
//
// Baselines listed in the evaluation:
//   - "nothing changes": the prediction is the before window itself (no function needed);
//   - "object removed": object_removed_prediction (prediction/object_removed.hpp).

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/prediction/object_removed.hpp"
#include "pickahead/core/types.hpp"

namespace pickahead {

struct TransitionMetricsConfig {
  // A valid pixel is "changed" when |true_after - before| exceeds this; well above the sensor noise
  // (0.8 mm standard deviation) so that noise alone does not count as change.
  double changed_threshold_m = 0.004;
  // Added to every predicted variance before the calibration metrics (within_ksigma, Spearman, NLL), so
  // that a deterministic predictor (no or zero variance) gets a finite NLL instead of infinity.
  double variance_floor_m2 = 1e-6;  // (1 mm)^2
  // The Spearman correlation sorts all pixels of a group; above this many it uses every k-th pixel
  // (deterministic, in the order the pixels were added) to bound time and memory of the sort.
  std::size_t max_pixels_for_spearman = 1'000'000;
};

// Metrics of one group of pairs. Every mean is over pixels pooled across the pairs of the group (not a
// mean of per-pair means), so a pair with many valid pixels weighs more. Means of an empty group are NaN.
struct TransitionMetrics {
  static constexpr double undefined = std::numeric_limits<double>::quiet_NaN();

  std::int64_t pairs = 0;
  std::int64_t pixels = 0;          // valid pixels: before and true_after both measured
  std::int64_t changed_pixels = 0;  // valid pixels with |true_after - before| > changed_threshold_m
  double l1_mm_changed = undefined;    // mean |prediction - true_after| over changed pixels, mm
  double rmse_mm_changed = undefined;  // root mean squared error over changed pixels, mm
  double l1_mm_window = undefined;     // the same over all valid pixels
  double rmse_mm_window = undefined;
  // Fraction of valid pixels with |error| <= k * sigma, sigma = sqrt(variance + variance_floor_m2); a
  // calibrated Gaussian gives 0.683 and 0.954.
  double within_1sigma = undefined;
  double within_2sigma = undefined;
  // Spearman rank correlation of sigma with |error| over the valid pixels (ties: average ranks): does the
  // model know where it is wrong? nullopt when sigma or |error| is constant (e.g. no variance given).
  std::optional<double> spearman_sigma_error;
  // Mean Gaussian negative log-likelihood of the true depth per valid pixel, in nats, with error and
  // sigma in MILLIMETERS (0.5 log(2 pi sigma^2) + 0.5 error^2 / sigma^2), so the numbers are readable;
  // in meters every value would be lower by log(1000) = 6.91.
  double nll_mm = undefined;
};

struct TransitionMetricsReport {
  TransitionMetrics all;
  std::array<TransitionMetrics, primitive_count> by_primitive;  // indexed by index_of(Primitive)
  TransitionMetrics success;  // reward >= success_reward_threshold (a grasp that held its object)
  TransitionMetrics failure;  // reward below it
  // By kind of transition (the targets are per kind): grasps by their outcome, and all shifts.
  TransitionMetrics successful_grasps;  // grasps with reward >= success_reward_threshold
  TransitionMetrics failed_grasps;      // grasps below it
  TransitionMetrics shifts;
};

// Collects prediction errors over (before, true after, prediction) triples and gives the metrics overall,
// by primitive and by reward. Pixels where before or true_after is 0 (no measurement) are excluded from
// every metric; a prediction of 0 at a valid pixel counts as a (large) error.
class TransitionMetricsAccumulator {
 public:
  // Throws std::invalid_argument naming the field when a threshold or floor is negative or the
  // Spearman cap is below 2.
  explicit TransitionMetricsAccumulator(const TransitionMetricsConfig& config = {});

  // before, true_after, predicted: n x n depth windows in meters (any n >= 1, all the same size);
  // variance: the predicted per-pixel variance in m^2, same size, or empty when the predictor gives no
  // uncertainty. reward in [0, 1]. Throws std::invalid_argument naming the sizes when the windows are
  // not square or differ in size, and naming the value for a negative or non-finite variance, a
  // non-finite prediction or a reward outside [0, 1].
  void add(const std::vector<float>& before, const std::vector<float>& true_after, const std::vector<float>& predicted,
           const std::vector<float>& variance, Primitive primitive, double reward);

  TransitionMetricsReport result() const;

 private:
  struct Sums {
    std::int64_t pairs = 0, pixels = 0, changed_pixels = 0;
    double abs_error_changed_mm = 0.0, squared_error_changed_mm2 = 0.0;
    double abs_error_mm = 0.0, squared_error_mm2 = 0.0;
    std::int64_t within_1sigma = 0, within_2sigma = 0;
    double nll_mm = 0.0;
  };
  // What the Spearman correlation of a group needs, kept per valid pixel; groups filter by the tags.
  enum class Kind : std::uint8_t { successful_grasp, failed_grasp, shift };
  struct PixelRecord {
    float sigma_m;
    float abs_error_m;
    std::uint8_t primitive;
    bool success;
    Kind kind;
  };
  enum class Group { all, primitive, reward, kind };

  // The group's pixels are those of `group` with the given primitive, success or kind.
  TransitionMetrics metrics_of(const Sums& sums, Group group, int primitive_index, bool success, Kind kind) const;

  TransitionMetricsConfig config_;
  Sums all_;
  std::array<Sums, primitive_count> by_primitive_;
  Sums success_, failure_;
  std::array<Sums, 3> by_kind_;  // indexed by Kind
  std::vector<PixelRecord> records_;
};

// JSON with exactly the keys l1_mm_changed, l1_mm_window, rmse_mm_changed, rmse_mm_window, within_1sigma,
// within_2sigma, spearman_sigma_error, nll (= nll_mm: nats, error and sigma in mm), pairs, pixels,
// changed_pixels; undefined values (empty groups, constant sigma) are null.
nlohmann::json to_json(const TransitionMetrics& metrics);
// The overall keys above, plus "by_primitive" (one object per primitive name, e.g. "grasp_050"),
// "by_reward" ({"success": ..., "failure": ...}) and "by_kind" ({"successful_grasps": ...,
// "failed_grasps": ..., "shifts": ...}).
nlohmann::json to_json(const TransitionMetricsReport& report);

}  // namespace pickahead
