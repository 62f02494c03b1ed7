// Mean, standard error, Student's t and paired differences on known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "pickahead/stats/summary.hpp"

namespace pickahead::stats {
namespace {

TEST(MeanStderr, KnownAnswers) {
  const auto m = mean_stderr({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // sample standard deviation sqrt(5/3), divided by sqrt(4)
  EXPECT_NEAR(m.stderr_, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(mean_stderr({7.0}).stderr_, 0.0);
  EXPECT_DOUBLE_EQ(mean_stderr({7.0}).mean, 7.0);
  EXPECT_DOUBLE_EQ(mean_stderr({}).mean, 0.0);
  EXPECT_DOUBLE_EQ(mean_stderr({}).stderr_, 0.0);
}

TEST(MeanStderr, MeanAndStandardErrorAreTheSameNumbers) {
  const std::vector<double> v = {0.1, 0.7, 0.2, 1e-9, 3.3, 0.25, 0.125};
  const MeanStderr m = mean_stderr(v);
  EXPECT_EQ(mean(v), m.mean);
  EXPECT_EQ(standard_error(v), m.stderr_);
  // Summed left to right from 0, as std::accumulate does (the results stay bit-identical).
  EXPECT_EQ(mean(v), std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()));
  EXPECT_EQ(standard_error({5.0}), 0.0);
}

TEST(StudentT, TableValuesAndTheNormalLimit) {
  EXPECT_DOUBLE_EQ(student_t95(1), 12.706);
  EXPECT_DOUBLE_EQ(student_t95(9), 2.262);
  EXPECT_DOUBLE_EQ(student_t95(30), 2.042);
  EXPECT_DOUBLE_EQ(student_t95(35), 2.021);
  EXPECT_DOUBLE_EQ(student_t95(60), 2.000);
  EXPECT_DOUBLE_EQ(student_t95(120), 1.980);
  EXPECT_DOUBLE_EQ(student_t95(1000), 1.960);
  EXPECT_TRUE(std::isinf(student_t95(0)));
  for (int df = 1; df < 200; ++df) EXPECT_GE(student_t95(df), student_t95(df + 1)) << df;
}

TEST(StudentT, IntervalIsMeanPlusMinusTTimesTheStandardError) {
  const Interval ci = t_interval95({10.0, 2.0}, 10);
  EXPECT_DOUBLE_EQ(ci.low, 10.0 - 2.262 * 2.0);
  EXPECT_DOUBLE_EQ(ci.high, 10.0 + 2.262 * 2.0);
  const Interval one = t_interval95({3.0, 0.0}, 1);
  EXPECT_TRUE(std::isinf(one.low) && one.low < 0);
  EXPECT_TRUE(std::isinf(one.high) && one.high > 0);
}

TEST(PairedDifference, OfSameSeedRuns) {
  // Differences b - a: 1, 2, 3, 4.
  const PairedDifference d = paired_difference({10, 20, 30, 40}, {11, 22, 33, 44});
  EXPECT_EQ(d.pairs, 4);
  EXPECT_DOUBLE_EQ(d.mean, 2.5);
  EXPECT_NEAR(d.stderr_, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(d.ci95_low, d.mean - 3.182 * d.stderr_);
  EXPECT_DOUBLE_EQ(d.ci95_high, d.mean + 3.182 * d.stderr_);
  // One pair: no interval.
  const PairedDifference one = paired_difference({1}, {2});
  EXPECT_DOUBLE_EQ(one.mean, 1.0);
  EXPECT_TRUE(std::isinf(one.ci95_low) && std::isinf(one.ci95_high));
  EXPECT_THROW(paired_difference({1, 2}, {1}), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead::stats
