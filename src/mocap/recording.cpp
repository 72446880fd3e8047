// mocap/recording.cpp: loading Xsens MVN exports as a recording and reading its frames.
#include "prescient/mocap/recording.hpp"

#include <cmath>

#include <fmt/format.h>

#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::mocap {

namespace {

// throws InputError at (row, column) of file unless |value| <= max_abs (both 0-based, reported 1-based)
void check_bound(const core::Trajectory& t, Eigen::Index row, Eigen::Index column, double max_abs, const char* what) {
  const double value = t.values(row, column);
  if (!std::isfinite(value) || std::abs(value) > max_abs) {
    throw core::InputError(t.source, static_cast<int>(row) + 1, static_cast<int>(column) + 1,
                           fmt::format("{} {} is beyond +-{}", what, value, max_abs));
  }
}

// (66 x n_frames) the joint rows mapped onto n_frames frames by normalised time
Eigen::MatrixXd map_joints(const core::Trajectory& joints, int n_frames) {
  const Eigen::Index m = joints.values.rows();
  Eigen::MatrixXd mapped(joints.values.cols(), n_frames);
  for (int i = 0; i < n_frames; ++i) {
    const double p = n_frames > 1 ? static_cast<double>(i) * static_cast<double>(m - 1) / (n_frames - 1) : 0.0;
    const Eigen::Index lo = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(p)), m - 1);
    const Eigen::Index hi = std::min<Eigen::Index>(lo + 1, m - 1);
    const double f = p - static_cast<double>(lo);
    for (Eigen::Index c = 0; c < joints.values.cols(); ++c) {
      const double a = joints.values(lo, c);
      const double b = joints.values(hi, c);
      mapped(c, i) = std::abs(b - a) > 180.0 ? (f < 0.5 ? a : b) : a + f * (b - a);
    }
  }
  return mapped;
}

}  // namespace

Recording load_recording(const std::filesystem::path& segments_csv, double rate_hz,
                         const std::filesystem::path& joints_csv) {
  const core::Trajectory segments = io::read_xsens_segments(segments_csv, rate_hz);
  if (segments.n_samples() < 1) throw core::InputError(segments.source, "no frames");
  for (Eigen::Index r = 0; r < segments.values.rows(); ++r) {
    for (int s = 0; s < kSegmentCount; ++s) {
      for (int k = 0; k < 3; ++k) check_bound(segments, r, 7 * s + k, kMaxAbsPositionM, "position [m]");
    }
  }
  Recording recording;
  recording.source = segments.source;
  recording.rate_hz = rate_hz;
  recording.segment_values = segments.values.transpose();
  if (!joints_csv.empty()) {
    const core::Trajectory joints = io::read_xsens_joints(joints_csv, rate_hz);
    if (joints.n_samples() < 1) throw core::InputError(joints.source, "no frames");
    for (Eigen::Index r = 0; r < joints.values.rows(); ++r) {
      for (Eigen::Index c = 0; c < joints.values.cols(); ++c) {
        check_bound(joints, r, c, kMaxAbsJointAngleDeg, "joint angle [deg]");
      }
    }
    recording.joint_angle_deg = map_joints(joints, recording.n_frames());
  }
  return recording;
}

void read_frame(const Recording& recording, int index, BodyFrame& frame) {
  const auto column = recording.segment_values.col(index);
  for (int s = 0; s < kSegmentCount; ++s) {
    frame.segment_position_m.col(s) = column.segment<3>(7 * s);
    frame.segment_orientation_wxyz.col(s) = column.segment<4>(7 * s + 3);
  }
  frame.has_joint_angles = recording.has_joint_angles();
  if (frame.has_joint_angles) {
    frame.joint_angle_deg = recording.joint_angle_deg.col(index).reshaped(3, kJointCount);
  } else {
    frame.joint_angle_deg.setZero();
  }
  frame.has_com = false;
  frame.com_position_m.setZero();
  frame.sample_counter = static_cast<std::uint32_t>(index);
  frame.time_code_ms = static_cast<std::uint32_t>(std::llround(1000.0 * index / recording.rate_hz));
}

}  // namespace prescient::mocap
