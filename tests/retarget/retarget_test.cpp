// retarget/retarget_test.cpp: retargeting real and synthetic operators — limits, hands, S2 offsets, CoM offsets.
#include "prescient/retarget/retarget.hpp"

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

const RetargetModel& model() {
  static const RetargetModel m = make_retarget_model(load_default_robot_home());
  return m;
}

core::Trajectory recording(int id) {
  return io::read_xsens_segments(
      fs::path(PRESCIENT_SOURCE_DIR) / "data" / "putaside_box" / ("p" + std::to_string(id) + ".csv"), 60.0);
}

int column(const core::Trajectory& t, std::string_view name) { return t.index(name); }

TEST(CoMOffset, IsZeroOnTheLeftFootHalfMidwayAndOneOnTheRightFoot) {
  const Eigen::Vector2d l(0.1, 0.2), r(0.3, -0.2);
  EXPECT_NEAR(com_line_offset(l, l, r), 0.0, 1e-15);
  EXPECT_NEAR(com_line_offset(0.5 * (l + r), l, r), 0.5, 1e-15);
  EXPECT_NEAR(com_line_offset(r, l, r), 1.0, 1e-15);
  // a point off the line projects onto it: moving along the normal does not change o
  const Eigen::Vector2d n = feet_forward(l, r);
  EXPECT_NEAR(com_line_offset(0.5 * (l + r) + 0.07 * n, l, r), 0.5, 1e-12);
  EXPECT_NEAR(n.norm(), 1.0, 1e-15);
  EXPECT_NEAR(n.dot(r - l), 0.0, 1e-15);
}

TEST(CoMOffset, ForwardNormalPointsAheadOfAnOperatorFacingX) {
  const Eigen::Vector2d n = feet_forward({0.0, 0.15}, {0.0, -0.15});
  EXPECT_NEAR(n.x(), 1.0, 1e-15);
  EXPECT_NEAR(n.y(), 0.0, 1e-15);
  EXPECT_NEAR(com_orthogonal_offset({0.05, 0.0}, {0.0, 0.15}, {0.0, -0.15}, 0.1, 0.05), 0.5, 1e-12);
  EXPECT_NEAR(com_orthogonal_offset({-0.025, 0.0}, {0.0, 0.15}, {0.0, -0.15}, 0.1, 0.05), -0.5, 1e-12);
  EXPECT_EQ(com_orthogonal_offset({0.5, 0.0}, {0.0, 0.15}, {0.0, -0.15}, 0.1, 0.05), 1.0);
}

TEST(CoMOffset, RobotCoMIsRebuiltBetweenItsSoles) {
  const RobotHome& robot = model().robot;
  EXPECT_LT((robot_com_ground(robot, 0.0, 0.0) - robot.l_sole_m.head<2>()).norm(), 1e-15);
  EXPECT_LT((robot_com_ground(robot, 1.0, 0.0) - robot.r_sole_m.head<2>()).norm(), 1e-15);
  const Eigen::Vector2d mid = 0.5 * (robot.l_sole_m + robot.r_sole_m).head<2>();
  EXPECT_LT((robot_com_ground(robot, 0.5, 0.0) - mid).norm(), 1e-15);
  EXPECT_NEAR(robot_com_ground(robot, 0.5, 1.0).x() - mid.x(), robot.com_forward_m, 1e-15);
  EXPECT_NEAR(robot_com_ground(robot, 0.5, -1.0).x() - mid.x(), -robot.com_backward_m, 1e-15);
}

TEST(JointOffset, IsS2WithTheHumanDifferenceWrapped) {
  EXPECT_DOUBLE_EQ(joint_offset(0.5, 0.3, 0.1), 0.5 + (0.3 - 0.1));
  EXPECT_NEAR(joint_offset(0.0, -3.1, 3.1), 2.0 * std::numbers::pi - 6.2, 1e-12);
  EXPECT_NEAR(joint_offset(0.0, 3.1, -3.1), 6.2 - 2.0 * std::numbers::pi, 1e-12);
}

TEST(Retarget, PosturesAreHomePlusTheHumanJointChangesExactly) {
  RetargetState state = make_retarget_state();
  const BodyPose start = testing::n_pose();
  const RobotReference r0 = retarget_step(model(), state, start);
  const RobotHome& robot = model().robot;
  for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
    EXPECT_DOUBLE_EQ(r0.posture_rad[k], robot.q_home_rad(model().posture_index[k])) << kPostureJoints[k];
  }
  // the operator leans forward 20 deg, turns the chest 10 deg left, bends the right elbow 30 deg more and looks
  // 15 deg down
  BodyPose pose = start;
  const Eigen::Vector3d hip = pose.position_m.col(kPelvis);
  const Eigen::Matrix3d lean = (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  for (int s = kL5; s <= kLeftHand; ++s) testing::rotate_segment(pose, s, lean, hip);
  const Eigen::Matrix3d bend = lean * Eigen::AngleAxisd(-30 * kDeg, Eigen::Vector3d::UnitY()) * lean.transpose();
  for (int s : {kRightForeArm, kRightHand}) testing::rotate_segment(pose, s, bend, pose.position_m.col(kRightForeArm));
  const Eigen::Matrix3d nod = lean * Eigen::AngleAxisd(15 * kDeg, Eigen::Vector3d::UnitY()) * lean.transpose();
  testing::rotate_segment(pose, kHead, nod, pose.position_m.col(kHead));
  const RobotReference r = retarget_step(model(), state, pose);
  auto q = [&](std::string_view name) {
    for (std::size_t k = 0; k < kPostureJoints.size(); ++k)
      if (kPostureJoints[k] == name) return r.posture_rad[k];
    return std::nan("");
  };
  auto home = [&](std::string_view name) { return robot.q_home_rad(robot.joint_index(name)); };
  EXPECT_NEAR(q("torso_pitch"), home("torso_pitch") + 20 * kDeg, 1e-9);
  EXPECT_NEAR(q("torso_yaw"), home("torso_yaw") - 10 * kDeg, 1e-9);  // iCub's torso_yaw turns right when positive
  EXPECT_NEAR(q("torso_roll"), home("torso_roll"), 1e-9);
  EXPECT_NEAR(q("r_elbow"), home("r_elbow") + 30 * kDeg, 1e-9);
  EXPECT_NEAR(q("l_elbow"), home("l_elbow"), 1e-9);
  EXPECT_NEAR(q("neck_pitch"), home("neck_pitch") - 15 * kDeg, 1e-9);  // negative neck_pitch looks down
  EXPECT_NEAR(q("neck_yaw"), home("neck_yaw"), 1e-9);
}

TEST(Retarget, PosturesAreClampedToTheJointLimits) {
  RetargetState state = make_retarget_state();
  BodyPose pose = testing::n_pose();
  retarget_step(model(), state, pose);
  // a 120 deg lean exceeds torso_pitch's 70 deg limit
  const Eigen::Matrix3d lean = Eigen::AngleAxisd(120 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int s = kL5; s <= kLeftHand; ++s) testing::rotate_segment(pose, s, lean, pose.position_m.col(kPelvis));
  const RobotReference r = retarget_step(model(), state, pose);
  const int j = model().robot.joint_index("torso_pitch");
  EXPECT_DOUBLE_EQ(r.posture_rad[8], model().robot.q_max_rad(j));
}

TEST(Retarget, IsIndependentOfTheXsensHeadingAndOrigin) {
  const core::Trajectory segments = recording(3);
  const SegmentColumns columns = segment_columns(segments);
  RetargetState a = make_retarget_state(), b = make_retarget_state();
  BodyPose pose;
  for (int i = 0; i < segments.n_samples(); i += 7) {
    read_pose(segments, columns, i, pose);
    const RobotReference ra = retarget_step(model(), a, pose);
    const RobotReference rb = retarget_step(model(), b, testing::moved(pose, 2.2, {-4.0, 1.5, 0.0}));
    EXPECT_LT((ra.right_hand_m - rb.right_hand_m).norm(), 1e-9);
    EXPECT_LT((ra.left_hand_m - rb.left_hand_m).norm(), 1e-9);
    EXPECT_NEAR(ra.com_x_m, rb.com_x_m, 1e-9);
    EXPECT_NEAR(ra.com_y_m, rb.com_y_m, 1e-9);
    for (std::size_t k = 0; k < kPostureJoints.size(); ++k) EXPECT_NEAR(ra.posture_rad[k], rb.posture_rad[k], 1e-9);
  }
}

TEST(Retarget, RealRecordingsGiveFiniteReferencesWithinLimits) {
  const RobotHome& robot = model().robot;
  for (int id = 1; id <= 7; ++id) {
    const core::Trajectory segments = recording(id);
    const core::Trajectory ref = retarget_trajectory(model(), segments);
    ASSERT_EQ(ref.n_samples(), segments.n_samples());
    ASSERT_EQ(ref.names, reference_signal_names());
    EXPECT_NO_THROW(ref.validate());
    EXPECT_TRUE(ref.values.allFinite());
    for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
      const int j = robot.joint_index(kPostureJoints[k]);
      const auto col = ref.values.col(column(ref, kPostureJoints[k]));
      EXPECT_GE(col.minCoeff(), robot.q_min_rad(j)) << kPostureJoints[k] << " in p" << id;
      EXPECT_LE(col.maxCoeff(), robot.q_max_rad(j)) << kPostureJoints[k] << " in p" << id;
    }
    const auto waist = ref.values.col(column(ref, "waist_z"));
    EXPECT_GE(waist.minCoeff(), robot.waist_min_m);
    EXPECT_LE(waist.maxCoeff(), robot.waist_max_m);
    // the CoM stays in the robot's support region
    const auto com_y = ref.values.col(column(ref, "com_y"));
    EXPECT_GE(com_y.minCoeff(), robot.r_sole_m.y() - 1e-12);
    EXPECT_LE(com_y.maxCoeff(), robot.l_sole_m.y() + 1e-12);
    // putting a box aside lowers the waist: the pelvis drops in every recording
    EXPECT_LT(waist.minCoeff(), robot.waist_home_m - 0.02) << "p" << id;
  }
}

TEST(Retarget, HandsStartAtHomeAndMove0Point4TimesTheHumanDisplacement) {
  for (int id = 1; id <= 7; ++id) {
    const core::Trajectory segments = recording(id);
    const core::Trajectory ref = retarget_trajectory(model(), segments);
    const RobotHome& robot = model().robot;
    const int rx = column(ref, "right_hand_x"), lx = column(ref, "left_hand_x");
    const int hx = column(segments, "RightHand_x"), gx = column(segments, "LeftHand_x");
    EXPECT_LT((ref.values.row(0).segment<3>(rx).transpose() - robot.r_hand_home_m).norm(), 1e-12);
    EXPECT_LT((ref.values.row(0).segment<3>(lx).transpose() - robot.l_hand_home_m).norm(), 1e-12);
    double largest = 0.0;
    for (int i = 1; i < ref.n_samples(); ++i) {
      const double robot_r = (ref.values.row(i).segment<3>(rx).transpose() - robot.r_hand_home_m).norm();
      const double human_r = (segments.values.row(i).segment<3>(hx) - segments.values.row(0).segment<3>(hx)).norm();
      const double robot_l = (ref.values.row(i).segment<3>(lx).transpose() - robot.l_hand_home_m).norm();
      const double human_l = (segments.values.row(i).segment<3>(gx) - segments.values.row(0).segment<3>(gx)).norm();
      EXPECT_NEAR(robot_r, 0.4 * human_r, 1e-12);
      EXPECT_NEAR(robot_l, 0.4 * human_l, 1e-12);
      largest = std::max(largest, human_r);
    }
    EXPECT_GT(largest, 0.3) << "p" << id;  // the hands really moved
    // and vertically by exactly 0.4 times as much (the heading turns about z only)
    const int last = ref.n_samples() - 1;
    EXPECT_NEAR(ref.values(last, rx + 2) - robot.r_hand_home_m.z(),
                0.4 * (segments.values(last, hx + 2) - segments.values(0, hx + 2)), 1e-12);
  }
}

}  // namespace
}  // namespace prescient::retarget
