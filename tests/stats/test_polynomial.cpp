// Weighted least-squares polynomial fits.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "pickahead/stats/polynomial.hpp"

namespace pickahead::stats {
namespace {

// The paper's regression of the grasp rate over the prediction step (IV-B).
const std::vector<double> paper_fit = {0.987, -0.0228, -0.00354};

TEST(Polynomial, EvaluatesByHorner) {
  EXPECT_DOUBLE_EQ(evaluate_polynomial({1.0, 2.0, 3.0}, 2.0), 1.0 + 4.0 + 12.0);
  EXPECT_DOUBLE_EQ(evaluate_polynomial({}, 5.0), 0.0);
}

TEST(Polynomial, WeightedFit) {
  // Exact data: the fit recovers the coefficients.
  std::vector<double> x, y, w;
  for (int t = 0; t <= 6; ++t) {
    x.push_back(t);
    y.push_back(evaluate_polynomial(paper_fit, t));
    w.push_back(1 + t % 3);
  }
  const auto c = fit_polynomial(x, y, w, 2);
  ASSERT_EQ(c.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[static_cast<std::size_t>(k)], paper_fit[static_cast<std::size_t>(k)], 1e-12);
  // A weight of 3 is the point counted three times.
  const std::vector<double> xs = {0, 1, 2, 3}, ys = {1.0, 0.2, 0.9, 0.4};
  const auto weighted = fit_polynomial(xs, ys, {1, 3, 1, 2}, 1);
  const auto repeated = fit_polynomial({0, 1, 1, 1, 2, 3, 3}, {1.0, 0.2, 0.2, 0.2, 0.9, 0.4, 0.4}, std::vector<double>(7, 1.0), 1);
  EXPECT_NEAR(weighted[0], repeated[0], 1e-12);
  EXPECT_NEAR(weighted[1], repeated[1], 1e-12);
  // Unweighted, the slope differs: the weights matter.
  EXPECT_GT(std::abs(fit_polynomial(xs, ys, {1, 1, 1, 1}, 1)[1] - weighted[1]), 1e-3);
  EXPECT_THROW(fit_polynomial({0, 1}, {1, 1}, {1, 1}, 2), std::invalid_argument);
  EXPECT_THROW(fit_polynomial({0, 1, 2}, {1, 1, 1}, {1, 0, 1}, 2), std::invalid_argument);  // two weighted x
  EXPECT_THROW(fit_polynomial({0, 1, 2}, {1, 1}, {1, 1, 1}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace pickahead::stats
