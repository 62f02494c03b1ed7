#pragma once
// Summary statistics of repeated runs: mean, standard error of the mean, Student's t quantile and
// t intervals, and paired (same-seed) differences. No dependencies beyond the standard library.

#include <vector>

namespace pickahead::stats {

// The arithmetic mean, summed left to right from 0 (0 for no values).
double mean(const std::vector<double>& values);
// The standard error of the mean: the sample standard deviation (n - 1) divided by sqrt(n); 0 for
// fewer than two values.
double standard_error(const std::vector<double>& values);

struct MeanStderr {
  double mean = 0.0;
  double stderr_ = 0.0;
};
// mean() and standard_error() together.
MeanStderr mean_stderr(const std::vector<double>& values);

// The two-sided 95 % quantile of Student's t distribution (exact to 3 decimals; the normal 1.96 above
// 120 degrees of freedom; infinity below 1).
double student_t95(int degrees_of_freedom);

struct Interval {
  double low = 0.0;
  double high = 0.0;
};
// The two-sided 95 % t interval mean +- t95(n - 1) stderr of a mean over n values; infinitely wide for
// n < 2.
Interval t_interval95(const MeanStderr& estimate, int n);

// The paired, same-seed difference b - a of two runs over the same seeds: mean, standard error and the
// two-sided 95 % confidence interval (Student's t with n - 1 degrees of freedom).
struct PairedDifference {
  int pairs = 0;
  double mean = 0.0;
  double stderr_ = 0.0;
  double ci95_low = 0.0;
  double ci95_high = 0.0;
};
// Throws std::invalid_argument naming the sizes when a and b differ in length.
PairedDifference paired_difference(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace pickahead::stats
