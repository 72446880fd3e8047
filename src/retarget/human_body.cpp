// retarget/human_body.cpp: anatomical frames, MVN joint angles, centre of mass and heading of an Xsens body pose.
#include "prescient/retarget/human_body.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "prescient/io/xsens.hpp"

namespace prescient::retarget {

namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;

Eigen::Matrix3d rotation_x(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

// the 22 MVN joints: parent, child, side, flexion sign (see human_body.hpp)
const std::array<MvnJoint, kJointCount> kJoints = {{
    {kPelvis, kL5, 0, 1},            // jL5S1
    {kL5, kL3, 0, 1},                // jL4L3
    {kL3, kT12, 0, 1},               // jL1T12
    {kT12, kT8, 0, 1},               // jT9T8
    {kT8, kNeck, 0, 1},              // jT1C7
    {kNeck, kHead, 0, 1},            // jC1Head
    {kT8, kRightShoulder, -1, -1},   // jRightT4Shoulder
    {kRightShoulder, kRightUpperArm, -1, -1},  // jRightShoulder
    {kRightUpperArm, kRightForeArm, -1, -1},   // jRightElbow
    {kRightForeArm, kRightHand, -1, -1},       // jRightWrist
    {kT8, kLeftShoulder, 1, -1},     // jLeftT4Shoulder
    {kLeftShoulder, kLeftUpperArm, 1, -1},     // jLeftShoulder
    {kLeftUpperArm, kLeftForeArm, 1, -1},      // jLeftElbow
    {kLeftForeArm, kLeftHand, 1, -1},          // jLeftWrist
    {kPelvis, kRightUpperLeg, -1, -1},         // jRightHip
    {kRightUpperLeg, kRightLowerLeg, -1, 1},   // jRightKnee
    {kRightLowerLeg, kRightFoot, -1, -1},      // jRightAnkle
    {kRightFoot, kRightToe, -1, -1},           // jRightBallFoot
    {kPelvis, kLeftUpperLeg, 1, -1},           // jLeftHip
    {kLeftUpperLeg, kLeftLowerLeg, 1, 1},      // jLeftKnee
    {kLeftLowerLeg, kLeftFoot, 1, -1},         // jLeftAnkle
    {kLeftFoot, kLeftToe, 1, -1},              // jLeftBallFoot
}};

Eigen::Vector3d origin(const BodyPose& pose, int s) { return pose.position_m.col(s); }

// relative rotation of child's anatomical frame in parent's
Eigen::Matrix3d relative(const BodyPose& pose, int parent, int child) {
  return anatomical_rotation(pose, parent).transpose() * anatomical_rotation(pose, child);
}

}  // namespace

SegmentColumns segment_columns(const core::Trajectory& segments) {
  SegmentColumns columns;
  for (int s = 0; s < kSegmentCount; ++s) {
    const std::string name(io::kXsensSegments[static_cast<std::size_t>(s)]);
    columns.position[s] = segments.index(name + "_x");
    columns.orientation[s] = segments.index(name + "_qw");
  }
  return columns;
}

void read_pose(const core::Trajectory& segments, const SegmentColumns& columns, int row, BodyPose& pose) {
  for (int s = 0; s < kSegmentCount; ++s) {
    for (int k = 0; k < 3; ++k) {
      pose.position_m(k, s) = segments.values(row, columns.position[s] + k);
    }
    for (int k = 0; k < 4; ++k) {
      pose.orientation_wxyz(k, s) = segments.values(row, columns.orientation[s] + k);
    }
  }
}

Eigen::Matrix3d segment_rotation(const BodyPose& pose, int s) {
  const auto q = pose.orientation_wxyz.col(s);
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
}

Eigen::Matrix3d anatomical_offset(int s) {
  switch (s) {
    case kRightUpperArm:
    case kRightForeArm:
    case kRightHand:
      return rotation_x(-kHalfPi);
    case kLeftUpperArm:
    case kLeftForeArm:
    case kLeftHand:
      return rotation_x(kHalfPi);
    default:
      return Eigen::Matrix3d::Identity();
  }
}

Eigen::Matrix3d anatomical_rotation(const BodyPose& pose, int s) { return segment_rotation(pose, s) * anatomical_offset(s); }

// R = Ry(a) Rx(b) Rz(c) = [[ca cc + sa sb sc, -ca sc + sa sb cc, sa cb], [cb sc, cb cc, -sb],
//                          [-sa cc + ca sb sc, sa sc + ca sb cc, ca cb]]
Eigen::Vector3d euler_yxz(const Eigen::Matrix3d& r) {
  const double sb = std::clamp(-r(1, 2), -1.0, 1.0);
  const double b = std::asin(sb);
  const double cb = std::sqrt(std::max(0.0, 1.0 - sb * sb));
  if (cb < 1e-6) {
    // gimbal lock: only a - c (b = +pi/2) or a + c (b = -pi/2) is defined; c = 0
    const double a = std::atan2(-r(2, 0), r(0, 0));
    return {a, b, 0.0};
  }
  return {std::atan2(r(0, 2), r(2, 2)), b, std::atan2(r(1, 0), r(1, 1))};
}

Eigen::Matrix3d rotation_yxz(double a_rad, double b_rad, double c_rad) {
  return (Eigen::AngleAxisd(a_rad, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(b_rad, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(c_rad, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

const MvnJoint& mvn_joint(int j) { return kJoints[static_cast<std::size_t>(j)]; }

Eigen::Matrix<double, 3, kJointCount> joint_angles_rad(const BodyPose& pose) {
  Eigen::Matrix<double, 3, kJointCount> angles;
  for (int j = 0; j < kJointCount; ++j) {
    const MvnJoint& joint = kJoints[static_cast<std::size_t>(j)];
    const Eigen::Vector3d abc = euler_yxz(relative(pose, joint.parent, joint.child));
    const double side_x = joint.side == -1 ? -1.0 : 1.0;
    const double side_y = joint.side == 1 ? -1.0 : 1.0;
    angles(0, j) = side_x * abc(1);
    angles(1, j) = side_y * abc(2);
    angles(2, j) = joint.flexion_sign * abc(0);
  }
  return angles;
}

HumanPosture human_posture(const BodyPose& pose) {
  HumanPosture p;
  const Eigen::Vector3d torso = euler_yxz(relative(pose, kPelvis, kT8));
  p.torso_flexion_rad = torso(0);
  p.torso_lateral_rad = torso(1);
  p.torso_axial_rad = torso(2);
  const Eigen::Vector3d neck = euler_yxz(relative(pose, kT8, kHead));
  p.neck_flexion_rad = neck(0);
  p.neck_axial_rad = neck(2);
  p.r_shoulder_rotation_rad = euler_yxz(relative(pose, kT8, kRightUpperArm))(2);
  p.l_shoulder_rotation_rad = -euler_yxz(relative(pose, kT8, kLeftUpperArm))(2);
  const Eigen::Vector3d r_elbow = euler_yxz(relative(pose, kRightUpperArm, kRightForeArm));
  const Eigen::Vector3d l_elbow = euler_yxz(relative(pose, kLeftUpperArm, kLeftForeArm));
  p.r_elbow_flexion_rad = -r_elbow(0);
  p.l_elbow_flexion_rad = -l_elbow(0);
  p.r_pronation_rad = r_elbow(2) + euler_yxz(relative(pose, kRightForeArm, kRightHand))(2);
  p.l_pronation_rad = -(l_elbow(2) + euler_yxz(relative(pose, kLeftForeArm, kLeftHand))(2));
  return p;
}

Eigen::Vector3d estimate_com_m(const BodyPose& pose) {
  const SegmentMassShare share;
  const Eigen::Vector3d cervicale = origin(pose, kNeck);
  const Eigen::Vector3d mid_hip = 0.5 * (origin(pose, kRightUpperLeg) + origin(pose, kLeftUpperLeg));
  const Eigen::Vector3d head_axis = anatomical_rotation(pose, kHead).col(2);
  Eigen::Vector3d com = share.head * (cervicale + 0.5002 * kHeadLength_m * head_axis);
  com += share.trunk * (cervicale + 0.5138 * (mid_hip - cervicale));
  // limbs: (first joint, second joint) segment pairs of one side, then the hand and foot
  auto along = [&](int from, int to, double at) -> Eigen::Vector3d { return origin(pose, from) + at * (origin(pose, to) - origin(pose, from)); };
  for (const bool right : {true, false}) {
    const int upper_arm = right ? kRightUpperArm : kLeftUpperArm;
    const int forearm = right ? kRightForeArm : kLeftForeArm;
    const int hand = right ? kRightHand : kLeftHand;
    const int thigh = right ? kRightUpperLeg : kLeftUpperLeg;
    const int shank = right ? kRightLowerLeg : kLeftLowerLeg;
    const int foot = right ? kRightFoot : kLeftFoot;
    const int toe = right ? kRightToe : kLeftToe;
    com += share.upper_arm * along(upper_arm, forearm, 0.5772);
    com += share.forearm * along(forearm, hand, 0.4574);
    // the hand's long axis points distally along its anatomical -z
    const Eigen::Vector3d met3 = origin(pose, hand) - kHandLength_m * anatomical_rotation(pose, hand).col(2);
    com += share.hand * (origin(pose, hand) + 0.79 * (met3 - origin(pose, hand)));
    com += share.thigh * along(thigh, shank, 0.4095);
    com += share.shank * along(shank, foot, 0.4395);
    com += share.foot * along(foot, toe, 0.5);
  }
  return com;
}

double heading_rad(const BodyPose& pose) {
  const Eigen::Vector3d forward = anatomical_rotation(pose, kPelvis).col(0);
  return std::atan2(forward.y(), forward.x());
}

}  // namespace prescient::retarget
