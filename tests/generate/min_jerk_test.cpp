// generate/min_jerk_test.cpp: the minimum-jerk profile, submovement tracks and the time warp.
#include "prescient/generate/min_jerk.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace prescient::generate {
namespace {

TEST(MinJerk, StartsAndEndsAtRestWithZeroSpeed) {
  EXPECT_EQ(min_jerk(0.0), 0.0);
  EXPECT_EQ(min_jerk(1.0), 1.0);
  EXPECT_EQ(min_jerk(-0.5), 0.0);
  EXPECT_EQ(min_jerk(1.5), 1.0);
  EXPECT_EQ(min_jerk_rate(0.0), 0.0);
  EXPECT_EQ(min_jerk_rate(1.0), 0.0);
  EXPECT_NEAR(min_jerk(0.5), 0.5, 1e-15);
  // the rate is the derivative of the profile
  for (double t = 0.05; t < 1.0; t += 0.05) {
    EXPECT_NEAR((min_jerk(t + 1e-6) - min_jerk(t - 1e-6)) / 2e-6, min_jerk_rate(t), 1e-6);
  }
}

TEST(MinJerk, SpeedIsBellShapedWithItsPeakInTheMiddle40Percent) {
  int peak = 0;
  double best = 0.0;
  const int n = 1000;
  for (int i = 0; i <= n; ++i) {
    const double v = min_jerk_rate(static_cast<double>(i) / n);
    if (v > best) best = v, peak = i;
  }
  EXPECT_GE(peak, 300);
  EXPECT_LE(peak, 700);
  EXPECT_NEAR(best, 1.875, 1e-9);  // 30/16 at tau = 1/2
  // unimodal: rising before the peak, falling after
  for (int i = 1; i <= n; ++i) {
    const double a = min_jerk_rate((i - 1.0) / n), b = min_jerk_rate(static_cast<double>(i) / n);
    if (i <= peak) EXPECT_GE(b, a - 1e-12);
    else EXPECT_LE(b, a + 1e-12);
  }
}

TEST(Track, OverlappingSubmovementsReachTheGoalThroughTheViaPoint) {
  Track t;
  t.initial = Eigen::Vector3d(0.0, 0.0, 0.0);
  const Eigen::Vector3d via(0.1, 0.0, 0.2), goal(0.3, 0.0, 0.0);
  t.move_to(via, 0.0, 1.0);
  t.move_to(goal, 0.6, 1.0);  // starts before the first ends
  EXPECT_LT((t.final_value() - goal).norm(), 1e-15);
  EXPECT_LT((t.at(5.0) - goal).norm(), 1e-15);
  EXPECT_LT((t.at(-1.0) - t.initial).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(t.end_s(), 1.6);
  // the path passes near the via-point (within 6 cm) without stopping there
  double closest = 1e9, slowest = 1e9;
  for (double s = 0.3; s <= 1.3; s += 0.01) {
    closest = std::min(closest, (t.at(s) - via).norm());
    slowest = std::min(slowest, (t.at(s + 1e-4) - t.at(s - 1e-4)).norm() / 2e-4);
  }
  EXPECT_LT(closest, 0.06);
  EXPECT_GT(slowest, 0.05);
}

TEST(TimeWarp, IsMonotoneAndKeepsTheEnds) {
  for (const double a1 : {-0.4, 0.0, 0.3})
    for (const double a2 : {-0.5, 0.2, 0.5}) {
      const TimeWarp w{a1, a2};
      EXPECT_NEAR(w(0.0), 0.0, 1e-15);
      EXPECT_NEAR(w(1.0), 1.0, 1e-15);
      double last = -1.0;
      for (double s = 0.0; s <= 1.0; s += 0.001) {
        EXPECT_GT(w(s), last);
        last = w(s);
      }
    }
  EXPECT_NE(TimeWarp({0.1, 0.0})(0.5), 0.5);  // non-uniform
}

}  // namespace
}  // namespace prescient::generate
