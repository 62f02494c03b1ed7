#include "pickahead/experiments/transition_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>


namespace pickahead {

namespace {

constexpr double mm_per_m = 1000.0;

// Side n of a square window of `values` values, or 0 when the count is not a square.
int square_side(std::size_t values) {
  const auto side = static_cast<std::size_t>(std::llround(std::sqrt(static_cast<double>(values))));
  return side * side == values ? static_cast<int>(side) : 0;
}

std::string size_text(const char* name, std::size_t values) {
  std::string text = std::string(name) + " has " + std::to_string(values) + " values";
  if (const int side = square_side(values); side > 0) {
    text += " (" + std::to_string(side) + " x " + std::to_string(side) + ")";
  }
  return text;
}

void check_same_size(const char* name, const std::vector<float>& window, const std::vector<float>& before) {
  if (window.size() != before.size()) {
    throw std::invalid_argument("TransitionMetricsAccumulator::add: " + size_text(name, window.size()) + ", but " +
                                size_text("before", before.size()));
  }
}

// Average ranks (1-based) of `values`; ties share the mean of the ranks they span.
std::vector<double> average_ranks(const std::vector<float>& values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&values](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (std::size_t start = 0; start < order.size();) {
    std::size_t end = start + 1;
    while (end < order.size() && values[order[end]] == values[order[start]]) ++end;
    const double rank = 0.5 * static_cast<double>(start + 1 + end);  // mean of ranks start+1 .. end
    for (std::size_t k = start; k < end; ++k) ranks[order[k]] = rank;
    start = end;
  }
  return ranks;
}

// Pearson correlation of the average ranks; nullopt when either side has no spread.
std::optional<double> spearman(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() < 2) return std::nullopt;
  const std::vector<double> rank_a = average_ranks(a);
  const std::vector<double> rank_b = average_ranks(b);
  const double mean = 0.5 * static_cast<double>(a.size() + 1);  // mean rank, ties included
  double covariance = 0.0, variance_a = 0.0, variance_b = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double da = rank_a[k] - mean;
    const double db = rank_b[k] - mean;
    covariance += da * db;
    variance_a += da * da;
    variance_b += db * db;
  }
  if (variance_a <= 0.0 || variance_b <= 0.0) return std::nullopt;
  return covariance / std::sqrt(variance_a * variance_b);
}

nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

double ratio(double sum, std::int64_t count) {
  return count > 0 ? sum / static_cast<double>(count) : TransitionMetrics::undefined;
}

}  // namespace

TransitionMetricsAccumulator::TransitionMetricsAccumulator(const TransitionMetricsConfig& config) : config_(config) {
  if (!(config.changed_threshold_m >= 0.0)) {
    throw std::invalid_argument("TransitionMetricsConfig: changed_threshold_m must be >= 0, got " +
                                std::to_string(config.changed_threshold_m));
  }
  if (!(config.variance_floor_m2 >= 0.0)) {
    throw std::invalid_argument("TransitionMetricsConfig: variance_floor_m2 must be >= 0, got " +
                                std::to_string(config.variance_floor_m2));
  }
  if (config.max_pixels_for_spearman < 2) {
    throw std::invalid_argument("TransitionMetricsConfig: max_pixels_for_spearman must be >= 2, got " +
                                std::to_string(config.max_pixels_for_spearman));
  }
}

void TransitionMetricsAccumulator::add(const std::vector<float>& before, const std::vector<float>& true_after,
                                       const std::vector<float>& predicted, const std::vector<float>& variance,
                                       Primitive primitive, double reward) {
  if (before.empty() || square_side(before.size()) == 0) {
    throw std::invalid_argument("TransitionMetricsAccumulator::add: " + size_text("before", before.size()) +
                                ", expected n x n with n >= 1");
  }
  check_same_size("true_after", true_after, before);
  check_same_size("predicted", predicted, before);
  if (!variance.empty()) check_same_size("variance", variance, before);
  const int primitive_index = index_of(primitive);
  if (primitive_index < 0 || primitive_index >= primitive_count) {
    throw std::invalid_argument("TransitionMetricsAccumulator::add: primitive index " +
                                std::to_string(primitive_index) + " is not in 0.." +
                                std::to_string(primitive_count - 1));
  }
  if (!(reward >= 0.0 && reward <= 1.0)) {
    throw std::invalid_argument("TransitionMetricsAccumulator::add: reward must be in [0, 1], got " +
                                std::to_string(reward));
  }
  // Validate everything before touching the sums, so a throw leaves the accumulator unchanged.
  for (std::size_t k = 0; k < before.size(); ++k) {
    if (!std::isfinite(predicted[k])) {
      throw std::invalid_argument("TransitionMetricsAccumulator::add: predicted[" + std::to_string(k) +
                                  "] is not finite (" + std::to_string(predicted[k]) + ")");
    }
    if (!variance.empty() && !(variance[k] >= 0.0f && std::isfinite(variance[k]))) {
      throw std::invalid_argument("TransitionMetricsAccumulator::add: variance[" + std::to_string(k) +
                                  "] must be finite and >= 0, got " + std::to_string(variance[k]));
    }
  }

  const bool success = reward >= success_reward_threshold;
  const Kind kind = is_shift(primitive) ? Kind::shift : success ? Kind::successful_grasp : Kind::failed_grasp;
  Sums pair;
  pair.pairs = 1;
  for (std::size_t k = 0; k < before.size(); ++k) {
    if (before[k] == 0.0f || true_after[k] == 0.0f) continue;  // no measurement: nothing to compare
    const double error_m = static_cast<double>(predicted[k]) - true_after[k];
    const double abs_error_m = std::abs(error_m);
    const double variance_m2 = (variance.empty() ? 0.0 : static_cast<double>(variance[k])) + config_.variance_floor_m2;
    const double sigma_m = std::sqrt(variance_m2);
    const double error_mm = error_m * mm_per_m;
    const double variance_mm2 = variance_m2 * mm_per_m * mm_per_m;

    ++pair.pixels;
    pair.abs_error_mm += std::abs(error_mm);
    pair.squared_error_mm2 += error_mm * error_mm;
    if (std::abs(static_cast<double>(true_after[k]) - before[k]) > config_.changed_threshold_m) {
      ++pair.changed_pixels;
      pair.abs_error_changed_mm += std::abs(error_mm);
      pair.squared_error_changed_mm2 += error_mm * error_mm;
    }
    if (abs_error_m <= sigma_m) ++pair.within_1sigma;
    if (abs_error_m <= 2.0 * sigma_m) ++pair.within_2sigma;
    // With a zero floor and zero variance this is +inf (or NaN for a zero error): a certain prediction
    // that is wrong is infinitely unlikely, which is why the floor exists.
    pair.nll_mm += 0.5 * std::log(2.0 * std::numbers::pi * variance_mm2) + 0.5 * error_mm * error_mm / variance_mm2;
    records_.push_back({static_cast<float>(sigma_m), static_cast<float>(abs_error_m),
                        static_cast<std::uint8_t>(primitive_index), success, kind});
  }

  for (Sums* sums : {&all_, &by_primitive_[static_cast<std::size_t>(primitive_index)], success ? &success_ : &failure_,
                     &by_kind_[static_cast<std::size_t>(kind)]}) {
    sums->pairs += pair.pairs;
    sums->pixels += pair.pixels;
    sums->changed_pixels += pair.changed_pixels;
    sums->abs_error_changed_mm += pair.abs_error_changed_mm;
    sums->squared_error_changed_mm2 += pair.squared_error_changed_mm2;
    sums->abs_error_mm += pair.abs_error_mm;
    sums->squared_error_mm2 += pair.squared_error_mm2;
    sums->within_1sigma += pair.within_1sigma;
    sums->within_2sigma += pair.within_2sigma;
    sums->nll_mm += pair.nll_mm;
  }
}

TransitionMetrics TransitionMetricsAccumulator::metrics_of(const Sums& sums, Group group, int primitive_index,
                                                           bool success, Kind kind) const {
  TransitionMetrics metrics;
  metrics.pairs = sums.pairs;
  metrics.pixels = sums.pixels;
  metrics.changed_pixels = sums.changed_pixels;
  metrics.l1_mm_changed = ratio(sums.abs_error_changed_mm, sums.changed_pixels);
  metrics.rmse_mm_changed = std::sqrt(ratio(sums.squared_error_changed_mm2, sums.changed_pixels));
  metrics.l1_mm_window = ratio(sums.abs_error_mm, sums.pixels);
  metrics.rmse_mm_window = std::sqrt(ratio(sums.squared_error_mm2, sums.pixels));
  metrics.within_1sigma = ratio(static_cast<double>(sums.within_1sigma), sums.pixels);
  metrics.within_2sigma = ratio(static_cast<double>(sums.within_2sigma), sums.pixels);
  metrics.nll_mm = ratio(sums.nll_mm, sums.pixels);

  const auto in_group = [&](const PixelRecord& record) {
    switch (group) {
      case Group::all: return true;
      case Group::primitive: return record.primitive == primitive_index;
      case Group::reward: return record.success == success;
      case Group::kind: return record.kind == kind;
    }
    return false;
  };
  // Every stride-th pixel of the group, so at most max_pixels_for_spearman are ranked.
  const auto count = static_cast<std::size_t>(sums.pixels);
  const std::size_t stride = std::max<std::size_t>(1, (count + config_.max_pixels_for_spearman - 1) /
                                                          config_.max_pixels_for_spearman);
  std::vector<float> sigma, abs_error;
  sigma.reserve(count / stride + 1);
  abs_error.reserve(count / stride + 1);
  std::size_t seen = 0;
  for (const PixelRecord& record : records_) {
    if (!in_group(record)) continue;
    if (seen++ % stride != 0) continue;
    sigma.push_back(record.sigma_m);
    abs_error.push_back(record.abs_error_m);
  }
  metrics.spearman_sigma_error = spearman(sigma, abs_error);
  return metrics;
}

TransitionMetricsReport TransitionMetricsAccumulator::result() const {
  TransitionMetricsReport report;
  constexpr Kind any = Kind::shift;  // ignored outside Group::kind
  report.all = metrics_of(all_, Group::all, 0, false, any);
  for (int p = 0; p < primitive_count; ++p) {
    report.by_primitive[static_cast<std::size_t>(p)] = metrics_of(by_primitive_[static_cast<std::size_t>(p)],
                                                                  Group::primitive, p, false, any);
  }
  report.success = metrics_of(success_, Group::reward, 0, true, any);
  report.failure = metrics_of(failure_, Group::reward, 0, false, any);
  const auto of_kind = [&](Kind kind) {
    return metrics_of(by_kind_[static_cast<std::size_t>(kind)], Group::kind, 0, false, kind);
  };
  report.successful_grasps = of_kind(Kind::successful_grasp);
  report.failed_grasps = of_kind(Kind::failed_grasp);
  report.shifts = of_kind(Kind::shift);
  return report;
}

nlohmann::json to_json(const TransitionMetrics& metrics) {
  return {
      {"l1_mm_changed", number_or_null(metrics.l1_mm_changed)},
      {"l1_mm_window", number_or_null(metrics.l1_mm_window)},
      {"rmse_mm_changed", number_or_null(metrics.rmse_mm_changed)},
      {"rmse_mm_window", number_or_null(metrics.rmse_mm_window)},
      {"within_1sigma", number_or_null(metrics.within_1sigma)},
      {"within_2sigma", number_or_null(metrics.within_2sigma)},
      {"spearman_sigma_error",
       metrics.spearman_sigma_error ? number_or_null(*metrics.spearman_sigma_error) : nlohmann::json()},
      {"nll", number_or_null(metrics.nll_mm)},
      {"pairs", metrics.pairs},
      {"pixels", metrics.pixels},
      {"changed_pixels", metrics.changed_pixels},
  };
}

nlohmann::json to_json(const TransitionMetricsReport& report) {
  nlohmann::json json = to_json(report.all);
  nlohmann::json by_primitive = nlohmann::json::object();
  for (int p = 0; p < primitive_count; ++p) {
    by_primitive[std::string(to_string(static_cast<Primitive>(p)))] =
        to_json(report.by_primitive[static_cast<std::size_t>(p)]);
  }
  json["by_primitive"] = std::move(by_primitive);
  json["by_reward"] = {{"success", to_json(report.success)}, {"failure", to_json(report.failure)}};
  json["by_kind"] = {{"successful_grasps", to_json(report.successful_grasps)},
                     {"failed_grasps", to_json(report.failed_grasps)},
                     {"shifts", to_json(report.shifts)}};
  return json;
}

}  // namespace pickahead
