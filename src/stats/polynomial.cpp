#include "pickahead/stats/polynomial.hpp"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace pickahead::stats {

std::vector<double> fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                                   const std::vector<double>& weights, int degree) {
  if (x.size() != y.size() || x.size() != weights.size()) {
    throw std::invalid_argument("fit_polynomial: " + std::to_string(x.size()) + " x, " + std::to_string(y.size()) +
                                " y and " + std::to_string(weights.size()) + " weights");
  }
  if (degree < 0) throw std::invalid_argument("fit_polynomial: degree " + std::to_string(degree) + " < 0");
  std::set<double> distinct;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(weights[i] >= 0.0)) {
      throw std::invalid_argument("fit_polynomial: weight " + std::to_string(i) + " is " + std::to_string(weights[i]));
    }
    if (weights[i] > 0.0) distinct.insert(x[i]);
  }
  const auto n = static_cast<std::size_t>(degree) + 1;
  if (distinct.size() < n) {
    throw std::invalid_argument("fit_polynomial: " + std::to_string(distinct.size()) +
                                " distinct x with a positive weight, a degree-" + std::to_string(degree) +
                                " fit needs " + std::to_string(n));
  }
  // Normal equations A c = b with A = X^T W X, b = X^T W y, solved by Gaussian elimination with
  // partial pivoting (n is 3 here: well conditioned for t up to tens).
  std::vector<std::vector<double>> a(n, std::vector<double>(n + 1, 0.0));
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::vector<double> powers(2 * n - 1, 1.0);
    for (std::size_t k = 1; k < powers.size(); ++k) powers[k] = powers[k - 1] * x[i];
    for (std::size_t r = 0; r < n; ++r) {
      for (std::size_t c = 0; c < n; ++c) a[r][c] += weights[i] * powers[r + c];
      a[r][n] += weights[i] * powers[r] * y[i];
    }
  }
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t pivot = col;
    for (std::size_t r = col + 1; r < n; ++r) {
      if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
    }
    std::swap(a[col], a[pivot]);
    for (std::size_t r = 0; r < n; ++r) {
      if (r == col) continue;
      const double factor = a[r][col] / a[col][col];
      for (std::size_t c = col; c <= n; ++c) a[r][c] -= factor * a[col][c];
    }
  }
  std::vector<double> coefficients(n);
  for (std::size_t r = 0; r < n; ++r) coefficients[r] = a[r][n] / a[r][r];
  return coefficients;
}

double evaluate_polynomial(const std::vector<double>& coefficients, double x) {
  double value = 0.0;
  for (auto it = coefficients.rbegin(); it != coefficients.rend(); ++it) value = value * x + *it;
  return value;
}

}  // namespace pickahead::stats
