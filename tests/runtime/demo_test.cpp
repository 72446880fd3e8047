// tests/runtime/demo_test.cpp: the demo's metrics of an operator log, on a hand-made log with known errors.
#include "prescient/runtime/demo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "prescient/core/error.hpp"

namespace prescient::runtime {
namespace {

// two motions; motion 0: right-hand error 3 cm (x) before motion time 1.0, 4 cm after, compensated from 1.0;
// motion 1: error 1 cm throughout, never compensated
std::string write_log() {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "prescient_demo_metrics_log.csv";
  std::ofstream f(p);
  f << "t_s,motion,segment,motion_t_s";
  for (const char* b : {"op_", "seen_", "ref_"})
    for (const char* a : {"x", "y", "z"}) f << ',' << b << "right_hand_" << a;
  f << ",mode\n";
  int row = 0;
  for (int m = 0; m < 2; ++m) {
    f << row++ * 0.01 << ',' << m << ",rest_before,-0.5,0,0,0,9,9,9,0,0,0,0\n";  // not part of the motion
    for (int k = 0; k < 200; ++k) {
      const double mt = k * 0.01;
      const bool after = m == 0 && mt >= 1.0;
      const double e = m == 0 ? (after ? 0.04 : 0.03) : 0.01;
      f << row++ * 0.01 << ',' << m << ",motion," << mt << ",0.2,0.1,0.5," << 0.2 + e << ",0.1,0.5,0.2,0.1,0.5,"
        << (after ? 3 : 0) << '\n';
    }
  }
  return p.string();
}

TEST(SessionMetrics, RmsPerMotionMeanOverMotionsAndTheAfterWindow) {
  const std::string log = write_log();
  const SessionMetrics m = session_metrics(log);
  ASSERT_EQ(m.signals.front(), "right_hand");
  EXPECT_EQ(m.motions, 2);
  EXPECT_EQ(m.motions_after, 1);
  EXPECT_NEAR(m.transition_end_s[0], 1.0, 1e-9);
  EXPECT_TRUE(std::isnan(m.transition_end_s[1]));
  // motion 0: RMS over all = sqrt((100 * 0.03^2 + 100 * 0.04^2) / 200); motion 1: 0.01
  const double rms0 = std::sqrt((100 * 0.0009 + 100 * 0.0016) / 200.0);
  EXPECT_NEAR(m.per_motion_all[0], rms0, 1e-9);
  EXPECT_NEAR(m.all[0], (rms0 + 0.01) / 2.0, 1e-9);
  EXPECT_NEAR(m.after[0], 0.04, 1e-9);  // only motion 0 has an after window
  // the reference block has no error; the window can be imposed (the compensated run's, on the delayed run)
  const SessionMetrics r = session_metrics(log, {0.5, 1.5}, "ref_");
  EXPECT_NEAR(r.all[0], 0.0, 1e-12);
  EXPECT_EQ(r.motions_after, 2);
}

TEST(SessionMetrics, AMalformedLogNamesItsLineAndColumn) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "prescient_demo_bad_log.csv";
  {
    std::ofstream f(p);
    f << "t_s,motion,segment,motion_t_s,op_right_hand_x,seen_right_hand_x,mode\n0,0,motion,0,0.1,0.1,0\n0,0,motion,x,0.1,0.1,0\n";
  }
  try {
    session_metrics(p.string());
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 4);
  }
}

}  // namespace
}  // namespace prescient::runtime
