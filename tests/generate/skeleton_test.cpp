// generate/skeleton_test.cpp: Winter's proportions, limbs reaching their targets, angles measured back by retarget.
#include "prescient/generate/skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "prescient/retarget/human_body.hpp"

namespace prescient::generate {
namespace {

using namespace retarget;

BodyCommand standing(const Skeleton& s) {
  BodyCommand c;
  c.r_ankle_m = Eigen::Vector3d(0.0, -0.13, s.ankle_height_m);
  c.l_ankle_m = Eigen::Vector3d(0.0, 0.13, s.ankle_height_m);
  c.pelvis_m = Eigen::Vector3d(0.0, 0.0, standing_pelvis_height_m(s, 0.13, 0.1));
  c.r_wrist_m = Eigen::Vector3d(0.28, -0.22, 1.02);
  c.l_wrist_m = Eigen::Vector3d(0.28, 0.22, 1.02);
  return c;
}

double length(const BodyPose& p, int a, int b) { return (p.position_m.col(a) - p.position_m.col(b)).norm(); }

TEST(Skeleton, HasWintersProportions) {
  const Skeleton s = make_skeleton(1.75);
  EXPECT_NEAR(s.upper_arm_m, 0.186 * 1.75, 1e-12);
  EXPECT_NEAR(s.forearm_m, 0.146 * 1.75, 1e-12);
  EXPECT_NEAR(s.thigh_m, 0.245 * 1.75, 1e-12);
  EXPECT_NEAR(s.shank_m, 0.246 * 1.75, 1e-12);
  // standing straight, the hip joint centres are at Winter's 0.530 H (the legs sum up to it)
  EXPECT_NEAR(s.ankle_height_m + s.thigh_m + s.shank_m, 0.530 * 1.75, 1e-12);
  const BodyPose p = pose_body(s, standing(s));
  EXPECT_NEAR(length(p, kRightUpperArm, kRightForeArm), s.upper_arm_m, 1e-9);
  EXPECT_NEAR(length(p, kLeftForeArm, kLeftHand), s.forearm_m, 1e-9);
  EXPECT_NEAR(length(p, kRightUpperLeg, kRightLowerLeg), s.thigh_m, 1e-9);
  EXPECT_NEAR(length(p, kLeftLowerLeg, kLeftFoot), s.shank_m, 1e-9);
  // the head sits where an adult's is: the atlas about 0.89 H up, the shoulder joints ~0.8 H
  EXPECT_NEAR(p.position_m(2, kHead), 0.89 * 1.75, 0.03);
  EXPECT_NEAR(p.position_m(2, kRightUpperArm), 0.80 * 1.75, 0.03);
  EXPECT_NEAR(p.position_m(1, kRightUpperArm), -s.shoulder_half_width_m, 1e-9);
  // the whole-body CoM of an upright adult: 0.55-0.57 of the stature
  const double com_share = estimate_com_m(p).z() / 1.75;
  EXPECT_GT(com_share, 0.53);
  EXPECT_LT(com_share, 0.59);
}

TEST(Skeleton, WristsReachTheirTargetsAndFeetStayOnTheFloor) {
  const Skeleton s = make_skeleton(1.75);
  BodyCommand c = standing(s);
  c.spine_flexion_rad = 0.3;
  c.pelvis_m.z() -= 0.1;
  c.r_wrist_m = Eigen::Vector3d(0.45, -0.25, 0.9);
  const BodyPose p = pose_body(s, c);
  EXPECT_LT((Eigen::Vector3d(p.position_m.col(kRightHand)) - c.r_wrist_m).norm(), 1e-9);
  EXPECT_LT((Eigen::Vector3d(p.position_m.col(kLeftHand)) - c.l_wrist_m).norm(), 1e-9);
  EXPECT_LT((Eigen::Vector3d(p.position_m.col(kRightFoot)) - c.r_ankle_m).norm(), 1e-9);
  EXPECT_NEAR(p.position_m(2, kLeftToe), s.ball_height_m, 1e-12);
  // a target out of reach: the wrist stops at 0.98 of the arm's length on the line to it
  c.r_wrist_m = Eigen::Vector3d(2.0, -0.2, 1.3);
  const BodyPose far = pose_body(s, c);
  EXPECT_NEAR(length(far, kRightUpperArm, kRightHand), 0.98 * (s.upper_arm_m + s.forearm_m), 1e-9);
  // the quaternions are unit and the knees bend forward
  for (int seg = 0; seg < kSegmentCount; ++seg) EXPECT_NEAR(p.orientation_wxyz.col(seg).norm(), 1.0, 1e-12);
  EXPECT_GT(p.position_m(0, kRightLowerLeg), p.position_m(0, kRightFoot));
}

TEST(Skeleton, RetargetingMeasuresTheCommandedAngles) {
  const Skeleton s = make_skeleton(1.75);
  BodyCommand c = standing(s);
  c.spine_flexion_rad = 0.4;
  c.spine_axial_rad = 0.15;
  c.neck_flexion_rad = 0.3;
  c.neck_axial_rad = -0.2;
  c.r_pronation_rad = 0.35;
  c.l_pronation_rad = -0.25;
  const HumanPosture h = human_posture(pose_body(s, c));
  // the four spine joints compose to the commanded trunk angles (exactly when only two axes turn: nearly)
  EXPECT_NEAR(h.torso_flexion_rad, 0.4, 0.01);
  EXPECT_NEAR(h.torso_axial_rad, 0.15, 0.01);
  EXPECT_NEAR(h.neck_flexion_rad, 0.3, 0.01);
  EXPECT_NEAR(h.neck_axial_rad, -0.2, 0.01);
  EXPECT_NEAR(h.r_pronation_rad, 0.35, 1e-9);
  EXPECT_NEAR(h.l_pronation_rad, -0.25, 1e-9);
  // elbow flexion is the angle between upper arm and forearm
  const BodyPose p = pose_body(s, c);
  const Eigen::Vector3d u = p.position_m.col(kRightForeArm) - p.position_m.col(kRightUpperArm);
  const Eigen::Vector3d f = p.position_m.col(kRightHand) - p.position_m.col(kRightForeArm);
  EXPECT_NEAR(h.r_elbow_flexion_rad, std::acos(u.normalized().dot(f.normalized())), 1e-9);
}

}  // namespace
}  // namespace prescient::generate
