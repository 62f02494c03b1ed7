#pragma once
// Weighted least-squares polynomial fits. No dependencies beyond the standard library.

#include <vector>

namespace pickahead::stats {

// Weighted least squares polynomial c0 + c1 x + ... + c_d x^d (d = degree). Throws std::invalid_argument
// for sizes that differ, a negative weight, or fewer distinct x with positive weight than degree + 1.
std::vector<double> fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                                   const std::vector<double>& weights, int degree);
// c0 + c1 x + ... (Horner's scheme).
double evaluate_polynomial(const std::vector<double>& coefficients, double x);

}  // namespace pickahead::stats
