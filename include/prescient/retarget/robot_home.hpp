// retarget/robot_home.hpp: the robot's home posture, joint limits and reference points that retargeting adds offsets to.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace prescient::retarget {

// the robot as retargeting sees it; read once from data/robot and never changed (world frame: x forward, y left,
// z up, floor at z = 0; angles in rad with iCub's signs)
struct RobotHome {
  std::string source;                   // the files it was read from, for messages
  std::vector<std::string> joint_names;  // (32) in the order of io::paper_joint_names()
  Eigen::VectorXd q_home_rad;            // (32) home joint angles
  Eigen::VectorXd q_min_rad;             // (32) lower joint limits
  Eigen::VectorXd q_max_rad;             // (32) upper joint limits
  Eigen::Vector3d r_hand_home_m = Eigen::Vector3d::Zero();  // right palm site at home
  Eigen::Vector3d l_hand_home_m = Eigen::Vector3d::Zero();  // left palm site at home
  Eigen::Vector3d com_home_m = Eigen::Vector3d::Zero();     // whole-body centre of mass at home
  Eigen::Vector3d r_sole_m = Eigen::Vector3d::Zero();       // right sole frame (under the ankle)
  Eigen::Vector3d l_sole_m = Eigen::Vector3d::Zero();       // left sole frame
  double waist_home_m = 0.0;      // height of the pelvis (root_link origin) at home
  double waist_min_m = 0.0;       // lowest waist height retargeting commands (a deep squat)
  double waist_max_m = 0.0;       // highest (legs almost straight)
  double com_forward_m = 0.0;     // largest CoM ground offset commanded in front of the line between the soles
  double com_backward_m = 0.0;    // largest behind it

  // index of a joint in joint_names, or -1
  int joint_index(std::string_view name) const;
};

// robot numbers that are not in the model files, with their reasons
// the foot contact box reaches 0.106 m in front of and 0.054 m behind the ankle axis (data/robot/README.md, from
// the iCub model facts); the commanded CoM stays within this share of it, a stability margin for the ZMP
inline constexpr double kFootFrontOfAnkle_m = 0.106;
inline constexpr double kFootBehindAnkle_m = 0.054;
inline constexpr double kComSupportShare = 0.7;
// the waist may go this far below its home height (with the hips above the ankles, the 0.2345 m thigh and 0.2005 m
// shank then bend the knees to about -100 deg, inside their -124 deg limit) and this far above (the 0.630 m of
// straight legs)
inline constexpr double kWaistDropMax_m = 0.15;
inline constexpr double kWaistRiseMax_m = 0.006;

// reads the home pose (data/robot/home_pose.json: joint_order, q_rad, waist_height_m, com_m, l/r_hand_pos_m,
// l/r_sole_pos_m) and the joint limits (the `range` of every hinge <joint> of the MJCF, degrees or radians as its
// <compiler angle=...> says). Every one of io::paper_joint_names() must have a home angle and a range, and the
// home angle must lie within it. Throws core::InputError naming the file otherwise.
RobotHome load_robot_home(const std::filesystem::path& home_json, const std::filesystem::path& mjcf);

// the shipped robot: PRESCIENT_DATA_DIR/robot/home_pose.json and icub_like.xml
RobotHome load_default_robot_home();

}  // namespace prescient::retarget
