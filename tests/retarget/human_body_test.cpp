// retarget/human_body_test.cpp: anatomical frames, joint angles, CoM and heading of Xsens body poses.
#include "prescient/retarget/human_body.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "prescient/io/xsens.hpp"
#include "retarget/retarget_test_util.hpp"

namespace prescient::retarget {
namespace {

namespace fs = std::filesystem;
using testing::kDeg;

fs::path putaside(const std::string& file) { return fs::path(PRESCIENT_SOURCE_DIR) / "data" / "putaside_box" / file; }

TEST(EulerYxz, RoundTripsAwayFromTheSingularity) {
  for (double a : {-2.5, -0.7, 0.0, 0.4, 3.0})
    for (double b : {-1.4, -0.3, 0.0, 0.9})
      for (double c : {-3.0, -1.0, 0.2, 2.2}) {
        const Eigen::Vector3d abc = euler_yxz(rotation_yxz(a, b, c));
        EXPECT_NEAR(abc(0), a, 1e-9);
        EXPECT_NEAR(abc(1), b, 1e-9);
        EXPECT_NEAR(abc(2), c, 1e-9);
      }
}

TEST(EulerYxz, GimbalLockKeepsTheRotation) {
  const Eigen::Matrix3d r = rotation_yxz(0.3, std::numbers::pi / 2, 0.5);
  const Eigen::Vector3d abc = euler_yxz(r);
  EXPECT_EQ(abc(2), 0.0);
  EXPECT_LT((rotation_yxz(abc(0), abc(1), abc(2)) - r).norm(), 1e-6);
}

TEST(HumanBody, NPoseHasZeroJointAngles) {
  const BodyPose pose = testing::n_pose();
  EXPECT_LT(joint_angles_rad(pose).cwiseAbs().maxCoeff(), 1e-12);
  const HumanPosture p = human_posture(pose);
  EXPECT_NEAR(p.r_elbow_flexion_rad, 0.0, 1e-12);
  EXPECT_NEAR(p.torso_flexion_rad, 0.0, 1e-12);
  EXPECT_NEAR(heading_rad(pose), 0.0, 1e-12);
}

TEST(HumanBody, ArmSegmentsOfTheNPoseHangAlongTheirTPoseAxes) {
  // in MVN's segment frames an arm's long axis is -y (right) or +y (left); in the N-pose it points down
  const BodyPose pose = testing::n_pose();
  EXPECT_LT((segment_rotation(pose, kRightUpperArm) * Eigen::Vector3d(0, -1, 0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((segment_rotation(pose, kLeftUpperArm) * Eigen::Vector3d(0, 1, 0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

TEST(HumanBody, ElbowBendingForwardIsPositiveFlexionOnBothSides) {
  BodyPose pose = testing::n_pose();
  // forearms and hands swing forward about the elbows' lateral axis by 60 deg
  const Eigen::Matrix3d r = Eigen::AngleAxisd(-60 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int s : {kRightForeArm, kRightHand, kLeftForeArm, kLeftHand}) {
    const int elbow = s <= kRightHand ? kRightForeArm : kLeftForeArm;
    testing::rotate_segment(pose, s, r, pose.position_m.col(elbow));
  }
  EXPECT_GT(pose.position_m(0, kRightHand), 0.2);  // the wrists went forward
  const HumanPosture p = human_posture(pose);
  EXPECT_NEAR(p.r_elbow_flexion_rad, 60 * kDeg, 1e-9);
  EXPECT_NEAR(p.l_elbow_flexion_rad, 60 * kDeg, 1e-9);
  const auto angles = joint_angles_rad(pose);
  EXPECT_NEAR(angles(2, 8), 60 * kDeg, 1e-9);   // jRightElbow z
  EXPECT_NEAR(angles(2, 12), 60 * kDeg, 1e-9);  // jLeftElbow z
}

TEST(HumanBody, InternalRotationAndPronationArePositiveOnBothSides) {
  BodyPose pose = testing::n_pose();
  // right upper arm (with forearm and hand) rotates about +z, left about -z: both internal (toward the body)
  const Eigen::Matrix3d right = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d left = right.transpose();
  for (int s : {kRightUpperArm, kRightForeArm, kRightHand}) testing::rotate_segment(pose, s, right, pose.position_m.col(kRightUpperArm));
  for (int s : {kLeftUpperArm, kLeftForeArm, kLeftHand}) testing::rotate_segment(pose, s, left, pose.position_m.col(kLeftUpperArm));
  HumanPosture p = human_posture(pose);
  EXPECT_NEAR(p.r_shoulder_rotation_rad, 0.3, 1e-9);
  EXPECT_NEAR(p.l_shoulder_rotation_rad, 0.3, 1e-9);
  EXPECT_NEAR(p.r_pronation_rad, 0.0, 1e-9);
  // the forearms alone turn the same way: pronation
  pose = testing::n_pose();
  for (int s : {kRightForeArm, kRightHand}) testing::rotate_segment(pose, s, right, pose.position_m.col(kRightForeArm));
  for (int s : {kLeftForeArm, kLeftHand}) testing::rotate_segment(pose, s, left, pose.position_m.col(kLeftForeArm));
  p = human_posture(pose);
  EXPECT_NEAR(p.r_pronation_rad, 0.3, 1e-9);
  EXPECT_NEAR(p.l_pronation_rad, 0.3, 1e-9);
  EXPECT_NEAR(p.r_shoulder_rotation_rad, 0.0, 1e-9);
}

TEST(HumanBody, TrunkAndHeadAnglesFollowTheirMotions) {
  BodyPose pose = testing::n_pose();
  // the upper body leans forward 25 deg about the pelvis, then the head turns left 20 deg
  const Eigen::Matrix3d lean = Eigen::AngleAxisd(25 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int s = kL5; s <= kLeftHand; ++s) testing::rotate_segment(pose, s, lean, pose.position_m.col(kPelvis));
  EXPECT_GT(pose.position_m(0, kHead), 0.2);  // forward is +x
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(20 * kDeg, lean * Eigen::Vector3d::UnitZ()).toRotationMatrix();
  testing::rotate_segment(pose, kHead, turn, pose.position_m.col(kHead));
  const HumanPosture p = human_posture(pose);
  EXPECT_NEAR(p.torso_flexion_rad, 25 * kDeg, 1e-9);
  EXPECT_NEAR(p.torso_lateral_rad, 0.0, 1e-9);
  EXPECT_NEAR(p.neck_axial_rad, 20 * kDeg, 1e-9);
  EXPECT_NEAR(p.neck_flexion_rad, 0.0, 1e-9);
}

TEST(HumanBody, MassSharesSumToOneAndTheUprightCoMLiesMidwayBetweenTheFeet) {
  const SegmentMassShare m;
  EXPECT_NEAR(m.head + m.trunk + 2 * (m.upper_arm + m.forearm + m.hand + m.thigh + m.shank + m.foot), 1.0, 1e-12);
  const Eigen::Vector3d com = estimate_com_m(testing::n_pose());
  EXPECT_NEAR(com.y(), 0.0, 1e-12);
  EXPECT_GT(com.z(), 0.85);  // adults: about 0.55-0.57 of the stature
  EXPECT_LT(com.z(), 1.05);
}

TEST(HumanBody, HeadingFollowsThePelvis) {
  const BodyPose pose = testing::moved(testing::n_pose(), 1.1, {2.0, -3.0, 0.0});
  EXPECT_NEAR(heading_rad(pose), 1.1, 1e-12);
}

TEST(HumanBody, ElbowFlexionMatchesTheMvnExportOnTheFirstSample) {
  // the shipped segment and joint exports start at the same sample (they end differently)
  for (const char* id : {"1", "2", "3", "4", "5", "6", "7"}) {
    const core::Trajectory segments = io::read_xsens_segments(putaside(std::string("p") + id + ".csv"), 60.0);
    const core::Trajectory joints = io::read_xsens_joints(putaside(std::string(id) + ".csv"), 60.0);
    BodyPose pose;
    read_pose(segments, segment_columns(segments), 0, pose);
    const auto angles = joint_angles_rad(pose);
    EXPECT_NEAR(angles(2, 8) / kDeg, joints.values(0, joints.index("jRightElbow_z")), 1.0) << "recording " << id;
    EXPECT_NEAR(angles(2, 12) / kDeg, joints.values(0, joints.index("jLeftElbow_z")), 1.0) << "recording " << id;
  }
}

TEST(HumanBody, RealRecordingsGiveAPlausibleCoM) {
  const core::Trajectory segments = io::read_xsens_segments(putaside("p1.csv"), 60.0);
  const SegmentColumns columns = segment_columns(segments);
  BodyPose pose;
  for (int i = 0; i < segments.n_samples(); i += 10) {
    read_pose(segments, columns, i, pose);
    const Eigen::Vector3d com = estimate_com_m(pose);
    // between the feet and the pelvis height, above the ankles
    EXPECT_GT(com.z(), 0.5);
    EXPECT_LT(com.z(), pose.position_m(2, kPelvis) + 0.25);
    const double lo = std::min(pose.position_m(1, kRightFoot), pose.position_m(1, kLeftFoot)) - 0.1;
    const double hi = std::max(pose.position_m(1, kRightFoot), pose.position_m(1, kLeftFoot)) + 0.1;
    EXPECT_GT(com.y(), lo);
    EXPECT_LT(com.y(), hi);
  }
}

}  // namespace
}  // namespace prescient::retarget
