// eval/stats_test.cpp: the Mann-Whitney U test against values worked by hand and scipy's asymptotic test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "prescient/eval/stats.hpp"

namespace prescient::eval {
namespace {

TEST(MannWhitney, SeparatedSamplesWithoutTies) {
  // U_a = 0; mean 9/2, sigma^2 = 9 * 7 / 12 = 5.25; z = (0 - 4.5 + 0.5) / sqrt(5.25) = -1.74574;
  // p = erfc(1.74574 / sqrt 2) = 0.0808556 (scipy.stats.mannwhitneyu(..., method="asymptotic") gives 0.08085559837)
  const MannWhitney r = mann_whitney_u({1, 2, 3}, {4, 5, 6});
  EXPECT_DOUBLE_EQ(r.u_a, 0.0);
  EXPECT_DOUBLE_EQ(r.u_b, 9.0);
  EXPECT_NEAR(r.z, -4.0 / std::sqrt(5.25), 1e-12);
  EXPECT_NEAR(r.p_value, 0.08085559837005224, 1e-12);
  // symmetric in the order of the samples
  const MannWhitney s = mann_whitney_u({4, 5, 6}, {1, 2, 3});
  EXPECT_DOUBLE_EQ(s.u_a, 9.0);
  EXPECT_NEAR(s.p_value, r.p_value, 1e-15);
}

TEST(MannWhitney, TiesUseMidRanksAndTheTieCorrectedVariance) {
  // by hand: pooled ranks 1.1->1, 2.0 (a a b)->3, 3.5 (a b)->5.5, 4.0 (a a a)->8, 5->10, 6 (b b)->11.5, 7->13,
  // 8->14, 9->15; R_a = 1 + 3 + 3 + 5.5 + 24 + 13 = 49.5, U_a = 49.5 - 8 * 9 / 2 = 13.5. Tied groups 3, 2, 3, 2:
  // sum(t^3 - t) = 60; sigma^2 = 56 / 12 * (16 - 60 / (15 * 14)) = 73.3333; z = (13.5 - 28 + 0.5) / sigma = -1.63485;
  // p = 0.102081 (scipy: 0.1020809611324846)
  const std::vector<double> a = {1.1, 2.0, 2.0, 3.5, 4.0, 4.0, 4.0, 7.0};
  const std::vector<double> b = {2.0, 3.5, 5.0, 6.0, 6.0, 8.0, 9.0};
  const MannWhitney r = mann_whitney_u(a, b);
  EXPECT_DOUBLE_EQ(r.u_a, 13.5);
  EXPECT_DOUBLE_EQ(r.u_b, 42.5);
  EXPECT_NEAR(r.z, -14.0 / std::sqrt(56.0 / 12.0 * (16.0 - 60.0 / 210.0)), 1e-12);
  EXPECT_NEAR(r.p_value, 0.1020809611324846, 1e-12);
  EXPECT_EQ(r.n_a, 8);
  EXPECT_EQ(r.n_b, 7);
}

TEST(MannWhitney, LargerSamplesMatchScipyInTheTail) {
  // numpy default_rng(1) normal samples rounded to 0.1 (many ties); scipy asymptotic: U = 53.5, p = 5.6259455e-08
  const std::vector<double> x = {0.3,  0.8, 0.3,  -1.3, 0.9,  0.4,  -0.5, 0.6, 0.4, 0.3,  0.0,  0.5,  -0.7, -0.2, -0.5,
                                 0.6,  0.0, -0.3, -0.8, -0.3, 0.0,  -0.3, 1.3, 1.0, -2.7, -1.9, -0.2, -0.4, 0.2,  0.2};
  const std::vector<double> y = {3.6, 0.4, 1.1, 3.5, 2.1, 2.2, 1.0, -0.1, 1.7, 1.6, 0.3, 0.8, 1.4,
                                 0.6, 1.4, 1.6, 1.5, 1.0, 2.1, 2.4, 1.8, 0.7,  2.2, 1.0, 2.4};
  const MannWhitney r = mann_whitney_u(x, y);
  EXPECT_DOUBLE_EQ(r.u_a, 53.5);
  EXPECT_NEAR(r.p_value, 5.625945492328833e-08, 1e-15);
}

TEST(MannWhitney, AllTiedGivesPOneAndBadInputThrows) {
  const MannWhitney r = mann_whitney_u({5, 5, 5}, {5, 5});
  EXPECT_DOUBLE_EQ(r.u_a, 3.0);
  EXPECT_DOUBLE_EQ(r.p_value, 1.0);
  EXPECT_THROW(mann_whitney_u({}, {1.0}), std::invalid_argument);
  EXPECT_THROW(mann_whitney_u({1.0, std::numeric_limits<double>::quiet_NaN()}, {2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace prescient::eval
