#include "pickahead/stats/summary.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pickahead::stats {

double mean(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  for (const double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

double standard_error(const std::vector<double>& values) { return mean_stderr(values).stderr_; }

MeanStderr mean_stderr(const std::vector<double>& values) {
  MeanStderr m;
  m.mean = mean(values);
  if (values.size() < 2) return m;
  double var = 0.0;
  for (const double v : values) var += (v - m.mean) * (v - m.mean);
  var /= static_cast<double>(values.size() - 1);
  m.stderr_ = std::sqrt(var / static_cast<double>(values.size()));
  return m;
}

double student_t95(int degrees_of_freedom) {
  // Two-sided 95 % quantiles for 1..30 degrees of freedom, then a few more.
  static constexpr double table[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                     2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                     2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (degrees_of_freedom < 1) return std::numeric_limits<double>::infinity();
  if (degrees_of_freedom <= 30) return table[degrees_of_freedom - 1];
  if (degrees_of_freedom <= 40) return 2.021;
  if (degrees_of_freedom <= 60) return 2.000;
  if (degrees_of_freedom <= 120) return 1.980;
  return 1.960;
}

Interval t_interval95(const MeanStderr& estimate, int n) {
  const double half = n > 1 ? student_t95(n - 1) * estimate.stderr_ : std::numeric_limits<double>::infinity();
  return {estimate.mean - half, estimate.mean + half};
}

PairedDifference paired_difference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    throw std::invalid_argument("paired_difference: " + std::to_string(a.size()) + " values against " +
                                std::to_string(b.size()));
  }
  std::vector<double> differences;
  for (std::size_t k = 0; k < a.size(); ++k) differences.push_back(b[k] - a[k]);
  const MeanStderr m = mean_stderr(differences);
  PairedDifference d;
  d.pairs = static_cast<int>(a.size());
  d.mean = m.mean;
  d.stderr_ = m.stderr_;
  const Interval ci = t_interval95(m, d.pairs);
  d.ci95_low = ci.low;
  d.ci95_high = ci.high;
  return d;
}

}  // namespace pickahead::stats
