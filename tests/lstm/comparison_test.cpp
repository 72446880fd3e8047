// lstm/comparison_test.cpp: the Figs. S6-S7 experiment on motions whose errors are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/lstm/comparison.hpp"

namespace prescient::lstm {
namespace {

// a 100 Hz motion of `duration_s` whose six hand coordinates are ramps of slope (c + 1) * speed [m/s]
core::Motion ramp(const std::string& id, double duration_s, double speed) {
  const std::vector<std::string> names = {"right_hand_x", "right_hand_y", "right_hand_z",
                                          "left_hand_x",  "left_hand_y",  "left_hand_z"};
  const int n = static_cast<int>(std::lround(duration_s * 100.0)) + 1;
  core::Motion m{"ramp", id, {}};
  m.trajectory.source = "ramp" + id;
  m.trajectory.names = names;
  m.trajectory.units.assign(6, "m");
  m.trajectory.time_s.resize(n);
  m.trajectory.values.resize(n, 6);
  for (int i = 0; i < n; ++i) {
    const double t = i / 100.0;
    m.trajectory.time_s(i) = t;
    for (int c = 0; c < 6; ++c) m.trajectory.values(i, c) = 0.1 * c + (c + 1) * speed * t;
  }
  return m;
}

ComparisonOptions tiny() {
  ComparisonOptions o;
  o.seeds = 2;
  o.lstm.epochs = 2;
  o.threads = 1;
  o.promp.recognition.alpha_stride = 4;  // a quicker speed search (the ramps need no more)
  return o;
}

TEST(Comparison, DelayedErrorOfARampIsSlopeTimesHorizonAndEveryPairIsTested) {
  const std::vector<core::Motion> train = {ramp("1", 4.0, 0.10), ramp("2", 4.2, 0.095), ramp("3", 3.8, 0.105)};
  const std::vector<core::Motion> test = {ramp("4", 4.0, 0.1), ramp("5", 2.0, 0.1)};  // "5": too short for 2 s
  const ComparisonReport r = compare(train, test, tiny());
  ASSERT_EQ(r.horizons.size(), 2u);
  for (const HorizonResult& h : r.horizons) {
    EXPECT_EQ(h.window, static_cast<int>(std::lround(h.horizon_s * 10)));
    EXPECT_EQ(h.n_networks, 2 * 6);
    ASSERT_EQ(h.coordinates.size(), 6u);
    for (std::size_t c = 0; c < 6; ++c) {
      const CoordinateErrors& e = h.coordinates[c];
      ASSERT_EQ(static_cast<int>(e.delayed.size()), h.n_motions);
      EXPECT_EQ(e.lstm.size(), 2u * static_cast<std::size_t>(h.n_motions));
      // a robot that shows the command of t at t + h is off by slope x h on a ramp
      for (double d : e.delayed) EXPECT_NEAR(d, static_cast<double>(c + 1) * 0.1 * h.horizon_s, 1e-9);
      // ProMPs trained on ramps predict a ramp: far better than the delay
      for (double p : e.promp) EXPECT_LT(p, 0.25 * static_cast<double>(c + 1) * 0.1 * h.horizon_s);
    }
    EXPECT_EQ(h.tests.size(), 7u * 3u);  // six coordinates and "all", three pairs each
    EXPECT_EQ(h.tests.back().signal, "all");
  }
  // evaluation from the recognition window (0.5 s) to T - h: the 2 s motion has times for 1 s, none for 2 s
  EXPECT_EQ(r.horizons[0].n_motions, 2);
  EXPECT_EQ(r.horizons[1].n_motions, 1);
  ASSERT_EQ(r.horizons[1].skipped.size(), 1u);
  EXPECT_EQ(r.horizons[1].skipped.front(), "ramp/5");
  // a horizon between two 10 Hz steps has no LSTM output: refused
  ComparisonOptions odd = tiny();
  odd.horizons_s = {1.05};
  EXPECT_THROW(compare(train, test, odd), std::invalid_argument);
}

TEST(Comparison, SameSeedsSameReport) {
  const std::vector<core::Motion> motions = {ramp("1", 3.0, 0.10), ramp("2", 3.2, 0.095), ramp("3", 2.8, 0.105)};
  ComparisonOptions o = tiny();
  o.horizons_s = {1.0};
  o.threads = 2;
  o.lstm.epochs = 1;
  const ComparisonReport a = compare_loo(motions, o), b = compare_loo(motions, o);
  ASSERT_EQ(a.horizons.size(), 1u);
  for (std::size_t c = 0; c < 6; ++c) {  // bit-identical errors (the wall times differ)
    EXPECT_EQ(a.horizons[0].coordinates[c].lstm, b.horizons[0].coordinates[c].lstm);
    EXPECT_EQ(a.horizons[0].coordinates[c].promp, b.horizons[0].coordinates[c].promp);
  }
  EXPECT_EQ(a.horizons[0].tests.back().test.p_value, b.horizons[0].tests.back().test.p_value);
  EXPECT_EQ(a.split, "leave-one-out");
  EXPECT_EQ(a.horizons.front().n_motions, 3);
}

}  // namespace
}  // namespace prescient::lstm
