// mocap/frame.hpp: one sample of the operator's motion (Xsens MVN body: 23 segment poses, 22 joints, centre of mass).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace prescient::mocap {

// the MVN full-body model: 23 segments and 22 joints, in the order of io::kXsensSegments / io::kXsensJoints
inline constexpr int kSegmentCount = 23;
inline constexpr int kJointCount = 22;

// sanity bounds at the input boundary (not physiology): a position beyond 10 km or a joint angle beyond 720 deg is
// a corrupt value, and an orientation must be a unit quaternion within 1e-3 (the tolerance of core's Xsens reader)
inline constexpr double kMaxAbsPositionM = 1.0e4;
inline constexpr double kMaxAbsJointAngleDeg = 720.0;
inline constexpr double kUnitQuaternionTolerance = 1.0e-3;

// (4 x 23) every column the identity quaternion (w, x, y, z) = (1, 0, 0, 0)
inline Eigen::Matrix<double, 4, kSegmentCount> identity_orientations() {
  Eigen::Matrix<double, 4, kSegmentCount> q = Eigen::Matrix<double, 4, kSegmentCount>::Zero();
  q.row(0).setOnes();
  return q;
}

// one body sample. All positions are in the MVN global frame (right-handed, z up, as MVN streams it and as the
// pN.csv exports store it): nothing is converted here, retargeting owns the change to the robot's frame.
// Fixed-size storage only (no heap), value-initialised; about 1.9 kB.
struct BodyFrame {
  std::uint32_t sample_counter = 0;  // MVN sample counter: the frame index of the stream (wraps at 2^32)
  std::uint32_t time_code_ms = 0;    // MVN time code [ms] (see mvn_protocol.hpp); for a recording, since its start

  // (3 x 23) column s: position of segment kXsensSegments[s] [m], global frame
  Eigen::Matrix<double, 3, kSegmentCount> segment_position_m = Eigen::Matrix<double, 3, kSegmentCount>::Zero();
  // (4 x 23) column s: orientation of segment s as a unit quaternion (w, x, y, z), segment to global frame
  Eigen::Matrix<double, 4, kSegmentCount> segment_orientation_wxyz = identity_orientations();

  bool has_joint_angles = false;  // joint_angle_deg holds data
  // (3 x 22) column j: the three MVN joint angles of kXsensJoints[j] [deg], the third being flexion/extension
  Eigen::Matrix<double, 3, kJointCount> joint_angle_deg = Eigen::Matrix<double, 3, kJointCount>::Zero();

  bool has_com = false;  // com_position_m holds data
  // (3) centre of mass of the body [m], global frame
  Eigen::Vector3d com_position_m = Eigen::Vector3d::Zero();
};

// the orientation of segment s as an Eigen quaternion
inline Eigen::Quaterniond segment_orientation(const BodyFrame& frame, int s) {
  const auto q = frame.segment_orientation_wxyz.col(s);
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3));
}

// what check_frame found
enum class FrameStatus : std::uint8_t {
  kOk,
  kNonFinite,          // a NaN or infinite value
  kOutOfRange,         // a position beyond kMaxAbsPositionM or a joint angle beyond kMaxAbsJointAngleDeg
  kNonUnitQuaternion,  // an orientation whose norm differs from 1 by more than kUnitQuaternionTolerance
};

// checks every value of a frame (joint angles only when has_joint_angles, the centre of mass only when has_com)
FrameStatus check_frame(const BodyFrame& frame);

// the frame with every value rounded to the nearest float32 (what the MVN protocol carries): a frame sent and
// received equals round_to_float32 of the frame given to the sender, bit for bit. Values beyond the float range
// become +-infinity (never undefined behaviour).
BodyFrame round_to_float32(const BodyFrame& frame);

// a double rounded to the nearest float32, +-infinity beyond its range, NaN for NaN
float to_float32(double value);

}  // namespace prescient::mocap
