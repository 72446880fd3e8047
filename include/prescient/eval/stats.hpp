// eval/stats.hpp: the statistics of the comparisons — the Mann-Whitney U test (normal approximation, ties).
#pragma once

#include <vector>

namespace prescient::eval {

// the result of a two-sided Mann-Whitney U test between samples a and b
struct MannWhitney {
  double u_a = 0.0;       // U of sample a: the number of pairs (x in a, y in b) with x > y, ties counted 1/2
  double u_b = 0.0;       // n_a n_b - u_a
  double z = 0.0;         // (u_a - n_a n_b / 2 -+ 1/2) / sigma, continuity-corrected toward 0, tie-corrected sigma
  double p_value = 1.0;   // two-sided, 2 (1 - Phi(|z|)); 1 when sigma is 0 (every value tied)
  int n_a = 0, n_b = 0;
};

// the two-sided Mann-Whitney U test with the normal approximation, the tie correction of the variance
// (sigma^2 = n_a n_b / 12 ((n + 1) - sum(t^3 - t) / (n (n - 1))), t the sizes of the tied groups) and a continuity
// correction of 1/2 (as scipy.stats.mannwhitneyu(..., method="asymptotic")). Hand-written: Debian's C++ libraries
// carry no rank test, and it is twenty lines. Throws std::invalid_argument on an empty sample or a NaN.
MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace prescient::eval
