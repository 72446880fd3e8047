// eval/stats.cpp: the Mann-Whitney U test from mid-ranks, normal approximation with tie and continuity corrections.
#include "prescient/eval/stats.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace prescient::eval {

MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) throw std::invalid_argument("mann_whitney_u: both samples need at least one value");
  // pooled values, each tagged with its sample (true: a)
  std::vector<std::pair<double, bool>> pooled;
  pooled.reserve(a.size() + b.size());
  for (double x : a) pooled.emplace_back(x, true);
  for (double x : b) pooled.emplace_back(x, false);
  for (const auto& [x, in_a] : pooled)
    if (std::isnan(x)) throw std::invalid_argument("mann_whitney_u: a sample holds NaN");
  std::sort(pooled.begin(), pooled.end(), [](const auto& l, const auto& r) { return l.first < r.first; });

  // mid-ranks (1-based) of tied groups; sum of a's ranks and the tie term sum(t^3 - t)
  const double n_a = static_cast<double>(a.size()), n_b = static_cast<double>(b.size());
  const double n = n_a + n_b;
  double rank_sum_a = 0.0, tie_term = 0.0;
  for (std::size_t i = 0; i < pooled.size();) {
    std::size_t j = i;
    while (j < pooled.size() && pooled[j].first == pooled[i].first) ++j;
    const double t = static_cast<double>(j - i);
    const double mid_rank = 0.5 * (static_cast<double>(i + 1) + static_cast<double>(j));
    for (std::size_t k = i; k < j; ++k)
      if (pooled[k].second) rank_sum_a += mid_rank;
    tie_term += t * t * t - t;
    i = j;
  }

  MannWhitney r;
  r.n_a = static_cast<int>(a.size());
  r.n_b = static_cast<int>(b.size());
  r.u_a = rank_sum_a - n_a * (n_a + 1.0) / 2.0;
  r.u_b = n_a * n_b - r.u_a;
  const double mean_u = n_a * n_b / 2.0;
  const double var_u = n > 1.0 ? n_a * n_b / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0))) : 0.0;
  if (var_u <= 0.0) {
    r.z = 0.0;
    r.p_value = 1.0;
    return r;
  }
  const double d = r.u_a - mean_u;
  const double corrected = d > 0.0 ? std::max(d - 0.5, 0.0) : std::min(d + 0.5, 0.0);
  r.z = corrected / std::sqrt(var_u);
  // 2 (1 - Phi(|z|)) = erfc(|z| / sqrt 2), accurate far into the tail
  r.p_value = std::min(1.0, std::erfc(std::abs(r.z) / std::sqrt(2.0)));
  return r;
}

}  // namespace prescient::eval
