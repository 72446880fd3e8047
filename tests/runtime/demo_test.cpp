// tests/runtime/demo_test.cpp: the demo's metrics of an operator log, on a hand-made log with known errors; the
// report's shipped files (data/demo) refused, naming the file, before any session starts.
#include "prescient/runtime/demo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>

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

// a copy of the shipped data/demo (the report's template and plot scripts) under a fresh data folder, whose
// template's text goes through edit
std::filesystem::path demo_data_copy(const std::string& name, const std::function<std::string(std::string)>& edit) {
  namespace fs = std::filesystem;
  const fs::path data = fs::temp_directory_path() / ("prescient_demo_data_" + name);
  fs::remove_all(data);
  fs::create_directories(data / "demo");
  for (const char* f : {"session_plot.py", "summary_plot.py"})
    fs::copy_file(fs::path(PRESCIENT_DATA_DIR) / "demo" / f, data / "demo" / f);
  std::stringstream text;
  text << std::ifstream(fs::path(PRESCIENT_DATA_DIR) / "demo" / "report.html.in").rdbuf();
  std::ofstream(data / "demo" / "report.html.in") << edit(text.str());
  return data;
}

// run_demo's error on a data folder; nothing may have run (out_dir is not even created)
std::string demo_error(const std::filesystem::path& data, const std::string& name) {
  DemoConfig cfg;
  cfg.data_dir = data.string();
  cfg.out_dir = (std::filesystem::temp_directory_path() / ("prescient_demo_out_" + name)).string();
  std::filesystem::remove_all(cfg.out_dir);
  bool progressed = false;
  try {
    run_demo(cfg, [&](const std::string&) { progressed = true; });
  } catch (const core::InputError& e) {
    EXPECT_FALSE(progressed);
    EXPECT_FALSE(std::filesystem::exists(cfg.out_dir));
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

TEST(DemoFiles, AMissingTemplateIsRefusedNamingTheFileBeforeAnySession) {
  const std::filesystem::path data = demo_data_copy("missing", [](std::string t) { return t; });
  std::filesystem::remove(data / "demo" / "report.html.in");
  const std::string message = demo_error(data, "missing");
  EXPECT_NE(message.find((data / "demo" / "report.html.in").string()), std::string::npos) << message;
}

TEST(DemoFiles, AMissingPlotScriptIsRefusedNamingTheFile) {
  const std::filesystem::path data = demo_data_copy("script", [](std::string t) { return t; });
  std::filesystem::remove(data / "demo" / "summary_plot.py");
  const std::string message = demo_error(data, "script");
  EXPECT_NE(message.find("summary_plot.py"), std::string::npos) << message;
}

TEST(DemoFiles, ATemplateWithAnUnknownOrWithoutAPlaceholderIsRefused) {
  const std::filesystem::path unknown = demo_data_copy("unknown", [](std::string t) { return t + "@NO_SUCH@\n"; });
  std::string message = demo_error(unknown, "unknown");
  EXPECT_NE(message.find("report.html.in"), std::string::npos) << message;
  EXPECT_NE(message.find("@NO_SUCH@"), std::string::npos) << message;
  const std::filesystem::path lacking = demo_data_copy("lacking", [](std::string t) {
    const std::size_t at = t.find("@FAULT@\n");
    return at == std::string::npos ? t : t.erase(at, 8);
  });
  message = demo_error(lacking, "lacking");
  EXPECT_NE(message.find("@FAULT@"), std::string::npos) << message;
}

}  // namespace
}  // namespace prescient::runtime
