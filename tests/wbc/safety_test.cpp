// wbc/safety_test.cpp: the supervisor ramps at every hand-over, holds, returns, resumes, refuses garbage.
#include "prescient/wbc/safety.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace prescient::wbc {
namespace {

constexpr double kDt = 0.01;

SafetyConfig config2() {
  SafetyConfig c;
  c.lower = Eigen::Vector2d(-1.0, -1.0);
  c.upper = Eigen::Vector2d(1.0, 1.0);
  c.safe = Eigen::Vector2d(0.0, 0.0);
  c.engage_s = 1.0;
  c.hold_after_s = 0.25;
  c.return_after_s = 2.0;
  c.return_s = 2.0;
  return c;
}

TEST(Safety, EngagesWithoutAJumpThenTracks) {
  SafetySupervisor s(config2());
  Eigen::VectorXd out(2);
  const Eigen::VectorXd desired = Eigen::Vector2d(0.8, -0.6);
  EXPECT_EQ(s.step(0.0, false, 1e9, desired, out), SafetyState::kWaiting);
  EXPECT_EQ(out, Eigen::Vector2d(0, 0));
  double max_step = 0.0;
  Eigen::VectorXd prev = out;
  double t = kDt;
  for (; t < 1.2; t += kDt) {
    s.step(t, true, 0.0, desired, out);
    max_step = std::max(max_step, (out - prev).cwiseAbs().maxCoeff());
    prev = out;
  }
  EXPECT_EQ(s.state(), SafetyState::kTracking);
  EXPECT_NEAR(out(0), 0.8, 1e-12);
  // a smoothstep over 1 s from 0 to 0.8: the largest step is 1.5 x 0.8 x dt = 0.012
  EXPECT_LT(max_step, 0.0121);
  EXPECT_GT(max_step, 0.0100);
  EXPECT_EQ(s.counters().engagements, 1u);
}

TEST(Safety, HoldsReturnsSlowlyAndResumesFromWhereItIs) {
  SafetySupervisor s(config2());
  Eigen::VectorXd out(2);
  const Eigen::VectorXd desired = Eigen::Vector2d(0.5, 0.5);
  double t = 0.0;
  for (; t < 1.5; t += kDt) s.step(t, true, 0.0, desired, out);
  ASSERT_EQ(s.state(), SafetyState::kTracking);
  // the link goes down: hold the last reference
  const double down = t;
  for (; t < down + 1.0; t += kDt) s.step(t, false, t - down, desired, out);
  EXPECT_EQ(s.state(), SafetyState::kHolding);
  EXPECT_NEAR(out(0), 0.5, 1e-12);
  // after return_after_s: back towards safe, slowly (at most 1.5 x 0.5 / 2 s per s)
  Eigen::VectorXd prev = out;
  double max_step = 0.0;
  for (; t < down + 3.0; t += kDt) {
    s.step(t, false, t - down, desired, out);
    max_step = std::max(max_step, (out - prev).cwiseAbs().maxCoeff());
    prev = out;
  }
  EXPECT_EQ(s.state(), SafetyState::kReturning);
  EXPECT_GT(out(0), 0.0);
  EXPECT_LT(out(0), 0.5);
  EXPECT_LE(max_step, 1.5 * 0.5 / 2.0 * kDt + 1e-12);
  // the link returns mid-way: engage again from where the reference is, no jump
  const Eigen::VectorXd at_return = out;
  s.step(t, true, 0.0, desired, out);
  EXPECT_EQ(s.state(), SafetyState::kEngaging);
  EXPECT_LT((out - at_return).cwiseAbs().maxCoeff(), 0.01);
  for (t += kDt; t < down + 4.5; t += kDt) s.step(t, true, 0.0, desired, out);
  EXPECT_EQ(s.state(), SafetyState::kTracking);
  EXPECT_EQ(s.counters().holds, 1u);
  EXPECT_EQ(s.counters().returns, 1u);
  EXPECT_EQ(s.counters().engagements, 2u);
}

TEST(Safety, ReachesTheSafePostureAfterALongOutage) {
  SafetySupervisor s(config2());
  Eigen::VectorXd out(2);
  double t = 0.0;
  for (; t < 1.5; t += kDt) s.step(t, true, 0.0, Eigen::Vector2d(-0.7, 0.9), out);
  const double down = t;
  for (; t < down + 6.0; t += kDt) s.step(t, false, t - down, Eigen::Vector2d(-0.7, 0.9), out);
  EXPECT_EQ(s.state(), SafetyState::kSafe);
  EXPECT_EQ(out, Eigen::Vector2d(0, 0));
}

TEST(Safety, NonFiniteIsRefusedAndOutOfBoundsClamped) {
  SafetySupervisor s(config2());
  Eigen::VectorXd out(2);
  double t = 0.0;
  for (; t < 1.5; t += kDt) s.step(t, true, 0.0, Eigen::Vector2d(3.0, -0.2), out);
  EXPECT_EQ(out, Eigen::Vector2d(1.0, -0.2));
  EXPECT_GT(s.counters().clamped, 100u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.step(t, true, 0.0, Eigen::Vector2d(nan, 0.1), out);
  EXPECT_TRUE(out.allFinite());
  EXPECT_EQ(out, Eigen::Vector2d(1.0, -0.2));
  EXPECT_EQ(s.counters().non_finite, 1u);
  EXPECT_EQ(s.state(), SafetyState::kHolding);
}

TEST(Safety, TheOutputNeverChangesFasterThanItsMaxRate) {
  SafetyConfig c = config2();
  c.max_rate = Eigen::Vector2d(0.5, 2.0);  // [unit/s]
  SafetySupervisor s(c);
  Eigen::VectorXd out(2), prev(2);
  double t = 0.0;
  for (; t < 1.5; t += kDt) s.step(t, true, 0.0, Eigen::Vector2d(0.0, 0.0), out);
  prev = out;
  // a jump of the desired reference by 0.8 in both signals: signal 0 follows at 0.5/s, signal 1 at 2/s
  double max0 = 0.0, max1 = 0.0;
  for (int k = 0; k < 200; ++k, t += kDt) {
    s.step(t, true, 0.0, Eigen::Vector2d(0.8, 0.8), out);
    max0 = std::max(max0, std::abs(out(0) - prev(0)));
    max1 = std::max(max1, std::abs(out(1) - prev(1)));
    prev = out;
  }
  EXPECT_LE(max0, 0.5 * kDt + 1e-12);
  EXPECT_LE(max1, 2.0 * kDt + 1e-12);
  EXPECT_NEAR(out(0), 0.8, 1e-9);  // 0.8 at 0.5/s takes 1.6 s < 2 s
  EXPECT_NEAR(out(1), 0.8, 1e-9);
  EXPECT_GT(s.counters().rate_limited, 100u);
  c.max_rate = Eigen::Vector2d(0.5, 0.0);
  EXPECT_THROW(SafetySupervisor{c}, std::invalid_argument);
}

TEST(Safety, RefusesInconsistentConfiguration) {
  SafetyConfig c = config2();
  c.safe = Eigen::Vector2d(2.0, 0.0);
  EXPECT_THROW(SafetySupervisor{c}, std::invalid_argument);
  c = config2();
  c.lower(0) = std::nan("");
  EXPECT_THROW(SafetySupervisor{c}, std::invalid_argument);
  c = config2();
  c.upper = Eigen::Vector3d::Ones();
  EXPECT_THROW(SafetySupervisor{c}, std::invalid_argument);
}

}  // namespace
}  // namespace prescient::wbc
