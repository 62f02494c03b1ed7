#include "pickahead/experiments/type_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pickahead {

namespace {
constexpr std::size_t window_pixels = static_cast<std::size_t>(manipulation_window_px) * manipulation_window_px;
}  // namespace

TypeCalibration type_calibration(const TrainingSet& set, const ManipulationModelHandle& model, int bin_count, int batch) {
  if (bin_count < 1) throw std::invalid_argument("type_calibration: " + std::to_string(bin_count) + " bins");
  if (batch < 1) throw std::invalid_argument("type_calibration: batch " + std::to_string(batch));
  TypeCalibration result;
  std::vector<std::size_t> successes;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const auto p = static_cast<std::size_t>(set.primitive[i]);
    if (p >= static_cast<std::size_t>(grasp_primitive_count)) continue;  // shifts
    PrimitiveCounts& counts = result.primitives[p];
    ++counts.attempts;
    if (set.type[i] == static_cast<std::int64_t>(GraspType::fail)) continue;
    ++counts.successes;
    counts.several += set.type[i] == static_cast<std::int64_t>(GraspType::two_or_more) ? 1 : 0;
    successes.push_back(i);
  }
  std::vector<double> q_sum(static_cast<std::size_t>(bin_count), 0.0), several(static_cast<std::size_t>(bin_count), 0.0);
  std::vector<int> in_bin(static_cast<std::size_t>(bin_count), 0);
  std::vector<float> windows;
  for (std::size_t start = 0; start < successes.size(); start += static_cast<std::size_t>(batch)) {
    const std::size_t end = std::min(successes.size(), start + static_cast<std::size_t>(batch));
    windows.clear();
    for (std::size_t k = start; k < end; ++k) {
      const auto first = set.windows.begin() + static_cast<std::ptrdiff_t>(successes[k] * window_pixels);
      windows.insert(windows.end(), first, first + static_cast<std::ptrdiff_t>(window_pixels));
    }
    const WindowPrediction prediction = model.predict_windows(windows);
    for (std::size_t k = start; k < end; ++k) {
      const int w = static_cast<int>(k - start);
      const double one = prediction.type_probability(w, GraspType::one_object);
      const double two = prediction.type_probability(w, GraspType::two_or_more);
      const double q = one + two > 0.0 ? two / (one + two) : 0.0;
      const double actual = set.type[successes[k]] == static_cast<std::int64_t>(GraspType::two_or_more) ? 1.0 : 0.0;
      const auto b = static_cast<std::size_t>(std::clamp(static_cast<int>(q * bin_count), 0, bin_count - 1));
      q_sum[b] += q;
      several[b] += actual;
      ++in_bin[b];
      result.mean_predicted += q;
      result.actual_share += actual;
      result.brier_score += (q - actual) * (q - actual);
    }
  }
  result.successful_grasps = static_cast<int>(successes.size());
  const double n = std::max(1, result.successful_grasps);
  result.mean_predicted /= n;
  result.actual_share /= n;
  result.brier_score /= n;
  for (int b = 0; b < bin_count; ++b) {
    const auto i = static_cast<std::size_t>(b);
    TypeCalibrationBin bin;
    bin.q_from = static_cast<double>(b) / bin_count;
    bin.q_to = static_cast<double>(b + 1) / bin_count;
    bin.grasps = in_bin[i];
    if (in_bin[i] > 0) {
      bin.mean_predicted = q_sum[i] / in_bin[i];
      bin.actual_share = several[i] / in_bin[i];
      result.expected_calibration_error += std::abs(bin.mean_predicted - bin.actual_share) * in_bin[i] / n;
    }
    result.bins.push_back(bin);
  }
  return result;
}

nlohmann::json TypeCalibration::to_json() const {
  nlohmann::json j = {{"successful_grasps", successful_grasps},
                      {"mean_predicted_share", mean_predicted},
                      {"actual_share", actual_share},
                      {"brier_score", brier_score},
                      {"expected_calibration_error", expected_calibration_error}};
  for (const auto& b : bins) {
    j["bins"].push_back({{"q_from", b.q_from}, {"q_to", b.q_to}, {"grasps", b.grasps},
                         {"mean_predicted", b.mean_predicted}, {"actual_share", b.actual_share}});
  }
  for (int p = 0; p < grasp_primitive_count; ++p) {
    const PrimitiveCounts& c = primitives[static_cast<std::size_t>(p)];
    j["primitives"][to_string(static_cast<Primitive>(p))] = {
        {"attempts", c.attempts}, {"successes", c.successes}, {"several", c.several},
        {"success_rate", c.attempts > 0 ? static_cast<double>(c.successes) / c.attempts : 0.0}};
  }
  return j;
}

}  // namespace pickahead
