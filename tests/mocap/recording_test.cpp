// mocap/recording_test.cpp: tests of reading Xsens exports as frames, and of the joint-angle time mapping.
#include "prescient/mocap/recording.hpp"

#include <gtest/gtest.h>

#include <string>

#include "core/core_test_util.hpp"
#include "mocap_test_util.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::mocap {
namespace {

using core::testing::TempFolder;
using core::testing::throws_input_error;
using testing::kPutasideBox;

// n rows of a pN.csv: segment s at (s + row / 10, 0, 1) with the identity orientation scaled by 180/pi
std::string segment_file(int n_rows, double first_x = 0.0) {
  std::string text;
  for (int r = 0; r < n_rows; ++r) {
    for (int s = 0; s < kSegmentCount; ++s) {
      text += (s > 0 ? "," : "") + std::to_string(first_x + s + r / 10.0) + ",0,1," +
              std::to_string(io::kXsensQuaternionScale) + ",0,0,0";
    }
    text += "\n";
  }
  return text;
}

// an N.csv whose row r holds the value rows[r] in every column
std::string joint_file(const std::vector<double>& rows) {
  std::string text;
  for (const double v : rows) {
    for (int c = 0; c < io::kXsensJointColumns; ++c) text += (c > 0 ? "," : "") + std::to_string(v);
    text += "\n";
  }
  return text;
}

TEST(Recording, EveryShippedTakeLoadsWithItsJointAngles) {
  for (int take = 1; take <= 7; ++take) {
    const auto segments = kPutasideBox / ("p" + std::to_string(take) + ".csv");
    const auto joints = kPutasideBox / (std::to_string(take) + ".csv");
    const Recording r = load_recording(segments, 60.0, joints);
    const core::Trajectory t = io::read_xsens_segments(segments, 60.0);
    ASSERT_EQ(r.n_frames(), t.n_samples());
    ASSERT_TRUE(r.has_joint_angles());
    BodyFrame frame;
    for (int i = 0; i < r.n_frames(); ++i) {
      read_frame(r, i, frame);
      ASSERT_EQ(check_frame(frame), FrameStatus::kOk) << take << ":" << i;
    }
  }
}

TEST(Recording, FrameHoldsTheSegmentExportAsRead) {
  const Recording r = load_recording(kPutasideBox / "p2.csv", 60.0);
  const core::Trajectory t = io::read_xsens_segments(kPutasideBox / "p2.csv", 60.0);
  EXPECT_FALSE(r.has_joint_angles());
  BodyFrame frame;
  for (const int i : {0, 1, 100, r.n_frames() - 1}) {
    read_frame(r, i, frame);
    EXPECT_EQ(frame.sample_counter, static_cast<std::uint32_t>(i));
    EXPECT_EQ(frame.time_code_ms, static_cast<std::uint32_t>(std::llround(i * 1000.0 / 60.0)));
    EXPECT_FALSE(frame.has_joint_angles);
    EXPECT_FALSE(frame.has_com);
    for (int s = 0; s < kSegmentCount; ++s) {
      const std::string name(io::kXsensSegments[static_cast<std::size_t>(s)]);
      EXPECT_EQ(frame.segment_position_m(2, s), t.values(i, t.index(name + "_z")));
      EXPECT_EQ(frame.segment_orientation_wxyz(0, s), t.values(i, t.index(name + "_qw")));
      EXPECT_EQ(frame.segment_orientation_wxyz(3, s), t.values(i, t.index(name + "_qz")));
    }
  }
  EXPECT_NEAR(r.duration_s(), (t.n_samples() - 1) / 60.0, 1e-12);
}

TEST(Recording, JointAnglesSpanTheSegmentFramesFromFirstToLastRow) {
  const Recording r = load_recording(kPutasideBox / "p1.csv", 60.0, kPutasideBox / "1.csv");
  const core::Trajectory j = io::read_xsens_joints(kPutasideBox / "1.csv", 60.0);
  BodyFrame first, last;
  read_frame(r, 0, first);
  read_frame(r, r.n_frames() - 1, last);
  for (int c = 0; c < io::kXsensJointColumns; ++c) {
    EXPECT_EQ(first.joint_angle_deg(c % 3, c / 3), j.values(0, c));
    EXPECT_EQ(last.joint_angle_deg(c % 3, c / 3), j.values(j.n_samples() - 1, c));
  }
  // column order: joint j, angle k is column 3 j + k of N.csv
  EXPECT_EQ(first.joint_angle_deg(2, 15), j.values(0, j.index("jRightKnee_z")));
}

TEST(Recording, JointRowsAreInterpolatedByNormalisedTime) {
  TempFolder folder;
  const auto segments = folder.write("p.csv", segment_file(3));
  // 3 frames over 5 joint rows: frame 1 is row 2 exactly; over 4 rows: frame 1 is halfway between rows 1 and 2
  const Recording five = load_recording(segments, 60.0, folder.write("five.csv", joint_file({0, 10, 20, 30, 40})));
  const Recording four = load_recording(segments, 60.0, folder.write("four.csv", joint_file({0, 10, 30, 40})));
  BodyFrame frame;
  read_frame(five, 1, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(1, 7), 20.0);
  read_frame(four, 1, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(0, 21), 20.0);
  read_frame(four, 2, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(2, 0), 40.0);
}

TEST(Recording, AngleWrapTakesTheNearerRowInsteadOfInterpolating) {
  TempFolder folder;
  const auto segments = folder.write("p.csv", segment_file(5));
  // 5 frames over 4 rows: frame 1 is at row 0.75 (nearer row 1), frame 2 at row 1.5, frame 3 at 2.25
  const Recording r = load_recording(segments, 60.0, folder.write("j.csv", joint_file({170, 179, -179, -170})));
  BodyFrame frame;
  read_frame(r, 1, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(0, 0), 170.0 + 0.75 * 9.0);  // no wrap between rows 0 and 1
  read_frame(r, 2, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(0, 0), -179.0);  // 179 -> -179 wraps: the nearer row (1.5 rounds to 2)
  read_frame(r, 3, frame);
  EXPECT_DOUBLE_EQ(frame.joint_angle_deg(0, 0), -179.0 + 0.25 * 9.0);
}

TEST(Recording, OneFrameTakesTheFirstJointRow) {
  TempFolder folder;
  const Recording r = load_recording(folder.write("p.csv", segment_file(1)), 60.0,
                                     folder.write("j.csv", joint_file({5, 6, 7})));
  BodyFrame frame;
  read_frame(r, 0, frame);
  EXPECT_EQ(frame.joint_angle_deg(0, 0), 5.0);
  EXPECT_EQ(r.duration_s(), 0.0);
}

TEST(Recording, ValuesBeyondTheBoundsAreInputErrorsAtTheirCell) {
  TempFolder folder;
  const auto far = folder.write("far.csv", segment_file(2, 2e4));  // segment 0 at x = 20 km
  EXPECT_TRUE(throws_input_error([&] { load_recording(far, 60.0); }, far, 1, 1));
  const auto segments = folder.write("p.csv", segment_file(2));
  const auto joints = folder.write("j.csv", joint_file({0, 900}));
  EXPECT_TRUE(throws_input_error([&] { load_recording(segments, 60.0, joints); }, joints, 2, 1));
  const auto missing = folder.path() / "absent.csv";
  EXPECT_THROW(load_recording(segments, 60.0, missing), core::InputError);
  EXPECT_THROW(load_recording(segments, 0.0), core::InputError);
}

}  // namespace
}  // namespace prescient::mocap
