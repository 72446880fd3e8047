// mocap/recording.hpp: an Xsens MVN recording (pN.csv segments, optionally N.csv joint angles) read frame by frame.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

#include "prescient/mocap/frame.hpp"

namespace prescient::mocap {

// a recording loaded once and only read afterwards; frame i is sample i of the segment export
struct Recording {
  std::string source;  // the segment file, for messages
  double rate_hz = 60.0;
  // (161 x n_frames) column i: frame i as io::read_xsens_segments gives it, segment s at rows 7s..7s+6:
  // x, y, z [m] then qw, qx, qy, qz (unit), MVN global frame (z up), kept as recorded
  Eigen::MatrixXd segment_values;
  // (66 x n_frames) column i: the 22 x 3 joint angles [deg] at frame i, mapped from the joint export by normalised
  // time (see load_recording); (0 x 0) when no joint file was given
  Eigen::MatrixXd joint_angle_deg;

  // number of frames
  int n_frames() const { return static_cast<int>(segment_values.cols()); }
  // whether joint angles were loaded
  bool has_joint_angles() const { return joint_angle_deg.size() > 0; }
  // duration from the first to the last frame [s]
  double duration_s() const { return n_frames() > 1 ? (n_frames() - 1) / rate_hz : 0.0; }
};

// reads a segment export (io::read_xsens_segments at rate_hz) and, when joints_csv is not empty, a joint-angle
// export (io::read_xsens_joints). The two exports of one take have different row counts (data/putaside_box:
// 206-272 segment rows against 280-369 joint rows: another rate and trimming, neither stated), so the joint file is
// taken to span the same motion from its first row to its last: frame i of n takes the joint angles at row
// p = i (m - 1) / (n - 1) of the m joint rows, linearly interpolated between rows floor(p) and floor(p) + 1 (the
// nearer row where the two differ by more than 180 deg, i.e. across an angle wrap). Every value is checked against
// the bounds of frame.hpp. Throws core::InputError naming the file on any fault.
Recording load_recording(const std::filesystem::path& segments_csv, double rate_hz,
                         const std::filesystem::path& joints_csv = {});

// [out] frame: frame index of the recording (0 <= index < n_frames), with sample_counter = index and time_code_ms
// = round(1000 index / rate_hz) (time since the recording's start); no centre of mass (the exports have none).
// Allocation-free.
void read_frame(const Recording& recording, int index, BodyFrame& frame);

}  // namespace prescient::mocap
