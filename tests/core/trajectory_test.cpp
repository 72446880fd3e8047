// core/trajectory_test.cpp: tests of Trajectory lookup, validation, selection, slicing and resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core_test_util.hpp"
#include "prescient/core/error.hpp"
#include "prescient/core/trajectory.hpp"

namespace prescient::core {
namespace {

using testing::throws_input_error;

// four samples at uneven times of two signals: a = 0, 1, 2, 4 and b = 10, 10, 20, 0
Trajectory make_trajectory() {
  Trajectory t;
  t.source = "made.csv";
  t.time_s = Eigen::Vector4d(0.0, 0.5, 1.0, 2.0);
  t.values.resize(4, 2);
  t.values << 0.0, 10.0, 1.0, 10.0, 2.0, 20.0, 4.0, 0.0;
  t.names = {"a", "b"};
  t.units = {"m", "rad"};
  return t;
}

TEST(Trajectory, SizesAndDuration) {
  const Trajectory t = make_trajectory();
  EXPECT_EQ(t.n_samples(), 4);
  EXPECT_EQ(t.n_signals(), 2);
  EXPECT_DOUBLE_EQ(t.duration_s(), 2.0);
  EXPECT_EQ(Trajectory{}.duration_s(), 0.0);
}

TEST(Trajectory, FindReturnsColumnOrMinusOne) {
  const Trajectory t = make_trajectory();
  EXPECT_EQ(t.find("a"), 0);
  EXPECT_EQ(t.find("b"), 1);
  EXPECT_EQ(t.find("c"), -1);
  EXPECT_EQ(t.index("b"), 1);
}

TEST(Trajectory, IndexOfAbsentSignalThrowsNamingSource) {
  const Trajectory t = make_trajectory();
  EXPECT_TRUE(throws_input_error([&] { (void)t.index("missing"); }, "made.csv", 0, 0));
}

TEST(Trajectory, ValidateAcceptsConsistentTrajectory) { EXPECT_NO_THROW(make_trajectory().validate()); }

TEST(Trajectory, ValidateRejectsSizeMismatches) {
  Trajectory t = make_trajectory();
  t.units.pop_back();
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
  t = make_trajectory();
  t.names.push_back("c");
  t.units.push_back("m");
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
  t = make_trajectory();
  t.time_s = Eigen::Vector3d(0.0, 1.0, 2.0);
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
}

TEST(Trajectory, ValidateRejectsTimeNotStrictlyIncreasing) {
  Trajectory t = make_trajectory();
  t.time_s(2) = t.time_s(1);
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
  t.time_s(2) = 0.25;
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
  t.time_s(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
}

TEST(Trajectory, ValidateRejectsNonFiniteValues) {
  Trajectory t = make_trajectory();
  t.values(3, 1) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
  t.values(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_input_error([&] { t.validate(); }, "made.csv", 0, 0));
}

TEST(Trajectory, SelectKeepsRequestedOrderAndUnits) {
  const Trajectory t = make_trajectory();
  const Trajectory s = select(t, {"b", "a"});
  EXPECT_EQ(s.names, (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(s.units, (std::vector<std::string>{"rad", "m"}));
  EXPECT_EQ(s.values.col(0), t.values.col(1));
  EXPECT_EQ(s.values.col(1), t.values.col(0));
  EXPECT_EQ(s.time_s, t.time_s);
  EXPECT_EQ(s.source, t.source);
  EXPECT_NO_THROW(s.validate());
}

TEST(Trajectory, SelectOfAbsentSignalThrows) {
  EXPECT_TRUE(throws_input_error([&] { (void)select(make_trajectory(), {"a", "zz"}); }, "made.csv", 0, 0));
}

TEST(Trajectory, SliceTakesRows) {
  const Trajectory t = make_trajectory();
  const Trajectory s = slice(t, 1, 2);
  ASSERT_EQ(s.n_samples(), 2);
  EXPECT_EQ(s.time_s(0), 0.5);
  EXPECT_EQ(s.time_s(1), 1.0);
  EXPECT_EQ(s.values(1, 1), 20.0);
  EXPECT_EQ(s.names, t.names);
  EXPECT_EQ(slice(t, 4, 0).n_samples(), 0);
  EXPECT_EQ(slice(t, 0, 4).values, t.values);
}

TEST(Trajectory, SliceOutsideTheSamplesThrows) {
  const Trajectory t = make_trajectory();
  EXPECT_TRUE(throws_input_error([&] { (void)slice(t, 3, 2); }, "made.csv", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)slice(t, -1, 1); }, "made.csv", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)slice(t, 0, -1); }, "made.csv", 0, 0));
}

TEST(Trajectory, InterpolateIsExactAtSamplesAndLinearBetween) {
  const Trajectory t = make_trajectory();
  for (int i = 0; i < t.n_samples(); ++i) {
    EXPECT_EQ(interpolate(t, 0, t.time_s(i)), t.values(i, 0));
    EXPECT_EQ(interpolate(t, 1, t.time_s(i)), t.values(i, 1));
  }
  EXPECT_DOUBLE_EQ(interpolate(t, 0, 0.25), 0.5);
  EXPECT_DOUBLE_EQ(interpolate(t, 0, 1.5), 3.0);
  EXPECT_DOUBLE_EQ(interpolate(t, 1, 0.75), 15.0);
  EXPECT_DOUBLE_EQ(interpolate(t, 1, 1.75), 5.0);
}

TEST(Trajectory, InterpolateClampsToTheEnds) {
  const Trajectory t = make_trajectory();
  EXPECT_EQ(interpolate(t, 0, -5.0), 0.0);
  EXPECT_EQ(interpolate(t, 0, 99.0), 4.0);
  EXPECT_EQ(interpolate(t, 1, std::numeric_limits<double>::infinity()), 0.0);
}

TEST(Trajectory, InterpolateOfSingleSampleIsConstant) {
  const Trajectory t = slice(make_trajectory(), 2, 1);
  EXPECT_EQ(interpolate(t, 1, -1.0), 20.0);
  EXPECT_EQ(interpolate(t, 1, 1.0), 20.0);
  EXPECT_EQ(interpolate(t, 1, 3.0), 20.0);
}

TEST(Trajectory, InterpolateRejectsBadColumnAndEmptyTrajectory) {
  const Trajectory t = make_trajectory();
  EXPECT_TRUE(throws_input_error([&] { (void)interpolate(t, 2, 0.0); }, "made.csv", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)interpolate(t, -1, 0.0); }, "made.csv", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)interpolate(slice(t, 0, 0), 0, 0.0); }, "made.csv", 0, 0));
}

TEST(Trajectory, ResampleMatchesInterpolateEverywhere) {
  const Trajectory t = make_trajectory();
  Eigen::VectorXd query(7);
  query << -1.0, 0.0, 0.1, 0.5, 0.9, 1.99, 3.0;
  const Trajectory r = resample(t, query);
  ASSERT_EQ(r.n_samples(), 7);
  EXPECT_EQ(r.time_s, query);
  EXPECT_EQ(r.names, t.names);
  EXPECT_EQ(r.units, t.units);
  for (int i = 0; i < r.n_samples(); ++i) {
    for (int c = 0; c < r.n_signals(); ++c) {
      EXPECT_DOUBLE_EQ(r.values(i, c), interpolate(t, c, query(i))) << "sample " << i << " column " << c;
    }
  }
}

TEST(Trajectory, ResampleRejectsNonFiniteQueryAndEmptyTrajectory) {
  const Trajectory t = make_trajectory();
  Eigen::VectorXd query(2);
  query << 0.0, std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_input_error([&] { (void)resample(t, query); }, "made.csv", 0, 0));
  EXPECT_TRUE(throws_input_error([&] { (void)resample(slice(t, 0, 0), Eigen::VectorXd::Zero(1)); }, "made.csv", 0, 0));
}

TEST(Trajectory, ResampleUniformCoversFirstToLastStamp) {
  Trajectory t = make_trajectory();
  t.time_s.array() += 1.3;
  const Trajectory r = resample_uniform(t, 10.0);
  ASSERT_EQ(r.n_samples(), 21);
  EXPECT_DOUBLE_EQ(r.time_s(0), 1.3);
  EXPECT_NEAR(r.time_s(20), 3.3, 1e-12);
  EXPECT_DOUBLE_EQ(r.values(5, 0), 1.0);   // t = 1.8 is the second sample
  EXPECT_DOUBLE_EQ(r.values(15, 0), 3.0);  // halfway between 2.3 and 3.3
  EXPECT_DOUBLE_EQ(r.values(20, 1), 0.0);
  EXPECT_NO_THROW(r.validate());
}

TEST(Trajectory, ResampleUniformKeepsLastStampDespiteRounding) {
  // 2.3 s * 100 Hz = 229.99999999999997 in floating point: the grid must still reach 2.3 s
  Trajectory t = make_trajectory();
  t.time_s(3) = 2.3;
  EXPECT_EQ(resample_uniform(t, 100.0).n_samples(), 231);
  // 0.3 - 0.1 = 0.19999999999999998 s at 10 Hz: three samples, 0.1, 0.2 and 0.3
  t.time_s = Eigen::Vector4d(0.1, 0.2, 0.25, 0.3);
  const Trajectory r = resample_uniform(t, 10.0);
  ASSERT_EQ(r.n_samples(), 3);
  EXPECT_EQ(r.values(2, 0), 4.0);
}

TEST(Trajectory, ResampleUniformRejectsBadRate) {
  const Trajectory t = make_trajectory();
  for (const double rate : {0.0, -10.0, std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::infinity()}) {
    EXPECT_TRUE(throws_input_error([&] { (void)resample_uniform(t, rate); }, "made.csv", 0, 0)) << rate;
  }
}

// issue 19: a reference of 1e5 s at 100 Hz (1e7 samples) was resampled; the grid is bounded by an hour at 10 kHz
TEST(Trajectory, ResampleUniformRefusesAGridLongerThanAnHourAtTheHighestRate) {
  Trajectory t = make_trajectory();
  t.time_s(t.n_samples() - 1) = t.time_s(0) + 1e5;
  EXPECT_TRUE(throws_input_error([&] { (void)resample_uniform(t, 1000.0); }, "made.csv", 0, 0));
  EXPECT_EQ(resample_uniform(t, 0.1).n_samples(), 10001);
}

}  // namespace
}  // namespace prescient::core
