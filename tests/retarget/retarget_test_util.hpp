// retarget/retarget_test_util.hpp: shared helpers of the retargeting tests — a synthetic N-pose and rigid motions.
#pragma once

#include <Eigen/Geometry>
#include <numbers>

#include "prescient/retarget/human_body.hpp"

namespace prescient::retarget::testing {

inline constexpr double kDeg = std::numbers::pi / 180.0;  // one degree [rad]

// an upright operator in the N-pose facing +x (every anatomical frame equal to the global frame), feet 0.3 m apart
inline BodyPose n_pose() {
  BodyPose pose;
  const double y_arm = 0.19, y_leg = 0.09, y_foot = 0.15;
  const double xyz[kSegmentCount][3] = {
      {0, 0, 0.93},        {0, 0, 1.03},        {0, 0, 1.14},        {0, 0, 1.24},         {0, 0, 1.34},
      {0, 0, 1.47},        {0, 0, 1.56},        {0, -0.03, 1.42},    {0, -y_arm, 1.43},    {0, -y_arm, 1.105},
      {0, -y_arm, 0.85},   {0, 0.03, 1.42},     {0, y_arm, 1.43},    {0, y_arm, 1.105},    {0, y_arm, 0.85},
      {0, -y_leg, 0.93},   {0, -y_leg, 0.50},   {0, -y_foot, 0.07},  {0.13, -y_foot, 0.02}, {0, y_leg, 0.93},
      {0, y_leg, 0.50},    {0, y_foot, 0.07},   {0.13, y_foot, 0.02}};
  for (int s = 0; s < kSegmentCount; ++s) {
    pose.position_m.col(s) = Eigen::Vector3d(xyz[s][0], xyz[s][1], xyz[s][2]);
    const Eigen::Quaterniond q(anatomical_offset(s).transpose());  // R_segment = C^T makes R_anat = I
    pose.orientation_wxyz.col(s) = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  }
  return pose;
}

// turns segment s's orientation by r (global frame, applied on the left) and moves its origin about `pivot`
inline void rotate_segment(BodyPose& pose, int s, const Eigen::Matrix3d& r, const Eigen::Vector3d& pivot) {
  const auto q = pose.orientation_wxyz.col(s);
  const Eigen::Quaterniond turned(Eigen::Matrix3d(r * Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix()));
  pose.orientation_wxyz.col(s) = Eigen::Vector4d(turned.w(), turned.x(), turned.y(), turned.z());
  pose.position_m.col(s) = pivot + r * (Eigen::Vector3d(pose.position_m.col(s)) - pivot);
}

// the whole body turned about z by yaw_rad and moved by offset (a change of the Xsens global frame)
inline BodyPose moved(const BodyPose& pose, double yaw_rad, const Eigen::Vector3d& offset) {
  BodyPose out = pose;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int s = 0; s < kSegmentCount; ++s) {
    rotate_segment(out, s, r, Eigen::Vector3d::Zero());
    out.position_m.col(s) += offset;
  }
  return out;
}

}  // namespace prescient::retarget::testing
