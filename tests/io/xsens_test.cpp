// core/xsens_test.cpp: tests of the Xsens MVN segment-pose and joint-angle readers, on real and synthetic files.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>

#include "core/core_test_util.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::io {
namespace {

namespace fs = std::filesystem;
using core::InputError;
using core::Trajectory;
using core::testing::kPutasideBox;
using core::testing::replace_cell;
using core::testing::TempFolder;
using core::testing::throws_input_error;


// a value with 17 significant digits
std::string format(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 17);
  return std::string(buffer, result.ptr);
}

// one synthetic pN.csv row: segment s at (s, row, 1) with the quaternion (0.5, 0.5, 0.5, 0.5) scaled by 180/pi
std::string segment_row(int row) {
  std::string line;
  for (int s = 0; s < 23; ++s) {
    const double cells[7] = {static_cast<double>(s), static_cast<double>(row), 1.0,
                             0.5 * kXsensQuaternionScale, 0.5 * kXsensQuaternionScale,
                             0.5 * kXsensQuaternionScale, 0.5 * kXsensQuaternionScale};
    for (const double cell : cells) {
      if (!line.empty()) {
        line += ',';
      }
      line += format(cell);
    }
  }
  return line + "\n";
}

std::string segment_file(int n_rows) {
  std::string text;
  for (int r = 0; r < n_rows; ++r) {
    text += segment_row(r);
  }
  return text;
}

TEST(XsensSegments, RealRecordingHasNamedColumnsUnitsAndTime) {
  const Trajectory t = read_xsens_segments(kPutasideBox / "p1.csv", 60.0);
  ASSERT_EQ(t.n_samples(), 272);
  ASSERT_EQ(t.n_signals(), kXsensSegmentColumns);
  EXPECT_EQ(t.values.cols(), 161);
  EXPECT_EQ(t.names[0], "Pelvis_x");
  EXPECT_EQ(t.names[2], "Pelvis_z");
  EXPECT_EQ(t.names[3], "Pelvis_qw");
  EXPECT_EQ(t.names[6], "Pelvis_qz");
  EXPECT_EQ(t.names[70], "RightHand_x");
  EXPECT_EQ(t.names[72], "RightHand_z");
  EXPECT_EQ(t.names[98], "LeftHand_x");
  EXPECT_EQ(t.names[100], "LeftHand_z");
  EXPECT_EQ(t.names[160], "LeftToe_qz");
  EXPECT_EQ(t.units[0], "m");
  EXPECT_EQ(t.units[3], "1");
  EXPECT_EQ(t.units[160], "1");
  EXPECT_EQ(t.time_s(0), 0.0);
  EXPECT_DOUBLE_EQ(t.time_s(60), 1.0);
  EXPECT_DOUBLE_EQ(t.duration_s(), 271.0 / 60.0);
  EXPECT_NO_THROW(t.validate());
  // the pelvis stands about 1 m above the ground and the toes near it
  EXPECT_NEAR(t.values(0, t.index("Pelvis_z")), 1.02, 0.05);
  EXPECT_LT(t.values(0, t.index("LeftToe_z")), 0.1);
}

TEST(XsensSegments, RealQuaternionsAreUnitAfterDescaling) {
  for (int k = 1; k <= 7; ++k) {
    std::string name = "p";
    name += std::to_string(k);
    name += ".csv";
    const Trajectory t = read_xsens_segments(kPutasideBox / name, 60.0);
    double worst = 0.0;
    for (int s = 0; s < 23; ++s) {
      for (int r = 0; r < t.n_samples(); ++r) {
        worst = std::max(worst, std::abs(t.values.row(r).segment(7 * s + 3, 4).norm() - 1.0));
      }
    }
    EXPECT_LT(worst, 1e-6) << "p" << k;
  }
}

TEST(XsensSegments, DividesOrientationByTheExportScale) {
  TempFolder temp;
  const fs::path path = temp.write("p1.csv", segment_file(3));
  const Trajectory t = read_xsens_segments(path, 100.0);
  ASSERT_EQ(t.n_samples(), 3);
  EXPECT_DOUBLE_EQ(t.values(2, t.index("Head_qw")), 0.5);
  EXPECT_DOUBLE_EQ(t.values(2, t.index("Head_qz")), 0.5);
  EXPECT_EQ(t.values(2, t.index("Head_x")), 6.0);
  EXPECT_EQ(t.values(2, t.index("Head_y")), 2.0);
  EXPECT_DOUBLE_EQ(t.time_s(2), 0.02);
}

TEST(XsensSegments, RejectsBadRate) {
  const fs::path path = kPutasideBox / "p1.csv";
  for (const double rate : {0.0, -60.0, std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::infinity()}) {
    EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(path, rate); }, path, 0, 0)) << rate;
    EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_joints(kPutasideBox / "1.csv", rate); }, kPutasideBox / "1.csv", 0, 0));
  }
}

TEST(XsensSegments, RejectsNonUnitQuaternionAtItsLineAndColumn) {
  TempFolder temp;
  // RightHand (segment 10) qw is column 7 * 10 + 3 (0-based) = 74 (1-based), on line 3
  const fs::path path = temp.write("p1.csv", replace_cell(segment_file(5), 2, 73, "30.0"));
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(path, 60.0); }, path, 3, 74));
  // a unit quaternion that is not scaled by 180/pi is an error too
  std::string unscaled = segment_file(2);
  for (int c = 0; c < 4; ++c) {
    unscaled = replace_cell(unscaled, 1, 3 + c, "0.5");
  }
  const fs::path unscaled_path = temp.write("p2.csv", unscaled);
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(unscaled_path, 60.0); }, unscaled_path, 2, 4));
}

TEST(XsensSegments, ToleratesQuaternionNormWithin1e3) {
  TempFolder temp;
  const double nearly = 0.5 * kXsensQuaternionScale * (1.0 + 0.9e-3);
  std::string text = segment_file(2);
  for (int c = 0; c < 4; ++c) {
    text = replace_cell(text, 1, 10 + c, format(nearly));
  }
  EXPECT_NO_THROW((void)read_xsens_segments(temp.write("p1.csv", text), 60.0));
}

TEST(XsensSegments, RejectsWrongColumnCount) {
  TempFolder temp;
  std::string text = segment_file(4);
  const std::size_t line_start = text.find('\n', text.find('\n') + 1) + 1;  // third line
  const std::size_t line_end = text.find('\n', line_start);
  const std::size_t last_comma = text.rfind(',', line_end);
  text.erase(last_comma, line_end - last_comma);  // drop the last cell
  const fs::path path = temp.write("p1.csv", text);
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(path, 60.0); }, path, 3, 161));
  const fs::path joints = temp.write("1.csv", "1,2,3\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(joints, 60.0); }, joints, 1, 4));
}

TEST(XsensSegments, RejectsBadCellsAtTheirLineAndColumn) {
  TempFolder temp;
  const std::string good = segment_file(6);
  const fs::path word = temp.write("word.csv", replace_cell(good, 4, 99, "oops"));
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(word, 60.0); }, word, 5, 100));
  const fs::path nan = temp.write("nan.csv", replace_cell(good, 0, 0, "nan"));
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(nan, 60.0); }, nan, 1, 1));
  const fs::path garbage = temp.write("garbage.csv", replace_cell(good, 5, 160, "28.6x"));
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(garbage, 60.0); }, garbage, 6, 161));
  const fs::path empty = temp.write("empty.csv", "");
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(empty, 60.0); }, empty, 1, 1));
  const fs::path blank = temp.write("blank.csv", segment_row(0) + "\n" + segment_row(1));
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(blank, 60.0); }, blank, 2, 1));
  const fs::path missing = temp.path() / "p9.csv";
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_segments(missing, 60.0); }, missing, 0, 0));
}

TEST(XsensJoints, RealRecordingHasNamedColumnsInDegrees) {
  const Trajectory t = read_xsens_joints(kPutasideBox / "1.csv", 60.0);
  ASSERT_EQ(t.n_samples(), 369);
  ASSERT_EQ(t.n_signals(), kXsensJointColumns);
  EXPECT_EQ(t.names[0], "jL5S1_x");
  EXPECT_EQ(t.names[47], "jRightKnee_z");
  EXPECT_EQ(t.names[65], "jLeftBallFoot_z");
  EXPECT_EQ(t.units[47], "deg");
  EXPECT_DOUBLE_EQ(t.time_s(3), 0.05);
  // knee flexion is the third angle and reaches about 58 degrees in recording 1
  EXPECT_NEAR(t.values.col(47).maxCoeff(), 57.7, 0.5);
  // Xsens reports jL4L3 like jL1T12
  EXPECT_EQ(t.values.col(3), t.values.col(6));
}

TEST(XsensJoints, RejectsWrongColumnCountAndBadCells) {
  TempFolder temp;
  std::string row;
  for (int c = 0; c < 66; ++c) {
    if (c > 0) {
      row += ',';
    }
    row += std::to_string(c);
  }
  const fs::path good = temp.write("1.csv", row + "\n" + row + "\n");
  EXPECT_EQ(read_xsens_joints(good, 60.0).n_samples(), 2);
  const fs::path short_row = temp.write("2.csv", row + "\n" + row.substr(0, row.rfind(',')) + "\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_joints(short_row, 60.0); }, short_row, 2, 66));
  const fs::path inf = temp.write("3.csv", row + "\n" + row + "\n" + "inf" + row.substr(1) + "\n");
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_joints(inf, 60.0); }, inf, 3, 1));
  const fs::path segments = kPutasideBox / "p1.csv";
  EXPECT_TRUE(throws_input_error([&] { (void)read_xsens_joints(segments, 60.0); }, segments, 1, 67));
}

}  // namespace
}  // namespace prescient::io
