// generate/skeleton.hpp: a kinematic adult skeleton with the 23 MVN segments, posed from a few whole-body commands
// (pelvis, spine, neck, wrist targets, ankles) by forward kinematics and two-link inverse kinematics of the limbs.
//
// Proportions: the segment-length fractions of the stature H of Winter, "Biomechanics and Motor Control of Human
// Movement" (4th ed., 2009, Fig. 4.1, after Drillis & Contini 1966): upper arm 0.186 H, forearm 0.146 H, thigh
// 0.245 H, shank 0.246 H, ankle height 0.039 H, hip (trochanter) height 0.530 H, shoulder height 0.818 H, chin
// 0.870 H, biacromial breadth 0.259 H, foot length 0.152 H. Landmarks the diagram does not give are my choices and
// say so: the shoulder joint centres 0.05 m inside the acromia and 0.03 m below them, the cervicale (MVN Neck
// origin) 0.03 H above the shoulder joints, the atlas (Head origin) 0.05 H above it, the hip joint centres 0.05 H
// from the midline, the hip-to-cervicale spine split over Pelvis, L5, L3, T12, T8 as 19/20/18/18/25 % (the split of
// the MVN body in data/putaside_box), the ball of the foot 0.72 of the foot length ahead of the heel with the ankle
// at 0.25 of it.
//
// Frames: every segment is built in its anatomical frame (retarget/human_body.hpp: the global frame in the N-pose)
// and stored as MVN stores it (segment frame = anatomical frame * C^T), so retarget::human_posture() measures back
// the commanded angles. The body is built in the operator's own frame: x forward, y left, z up, floor at z = 0.
#pragma once

#include <Eigen/Core>
#include <array>

#include "prescient/retarget/human_body.hpp"

namespace prescient::generate {

// segment lengths and joint offsets of one operator [m]; fixed once built
struct Skeleton {
  double stature_m = 1.75;
  double upper_arm_m = 0.0;          // shoulder joint centre -> elbow
  double forearm_m = 0.0;            // elbow -> wrist
  double thigh_m = 0.0;              // hip joint centre -> knee
  double shank_m = 0.0;              // knee -> ankle
  double ankle_height_m = 0.0;       // ankle above the floor
  double ball_forward_m = 0.0;       // ball of the foot (MVN Toe origin) ahead of the ankle
  double ball_height_m = 0.02;       // ball of the foot above the floor
  double hip_half_width_m = 0.0;     // hip joint centre from the midline
  double shoulder_half_width_m = 0.0;  // shoulder joint centre from the midline
  std::array<double, 5> spine_m{};   // Pelvis->L5, L5->L3, L3->T12, T12->T8, T8->Neck (cervicale)
  double neck_m = 0.0;               // cervicale -> atlas (Head origin)
  Eigen::Vector3d clavicle_in_t8_m = Eigen::Vector3d::Zero();  // RightShoulder origin in T8's frame (left: y mirrored)
  double shoulder_below_clavicle_m = 0.0;  // shoulder joint centre below the clavicle origin
  std::array<double, 4> spine_share = {0.2, 0.25, 0.25, 0.3};  // flexion share of jL5S1, jL4L3, jL1T12, jT9T8
  double neck_share = 0.4;           // share of the neck's flexion and rotation at jT1C7 (the rest at jC1Head)
};

// the skeleton of an adult of the given stature (Winter's fractions, see the file comment)
Skeleton make_skeleton(double stature_m = 1.75);

// the whole-body command of one instant, operator frame; angles [rad] as retarget::HumanPosture measures them
struct BodyCommand {
  Eigen::Vector3d pelvis_m = Eigen::Vector3d::Zero();  // midpoint of the hip joint centres
  double pelvis_yaw_rad = 0.0;      // about z, positive to the left
  double pelvis_pitch_rad = 0.0;    // forward tilt (about the lateral axis)
  double pelvis_roll_rad = 0.0;     // about the forward axis, positive raises the left hip
  double spine_flexion_rad = 0.0;   // T8 in Pelvis, spread over the four spine joints
  double spine_lateral_rad = 0.0;   // positive to the right
  double spine_axial_rad = 0.0;     // positive to the left
  double neck_flexion_rad = 0.0;    // Head in T8, positive looking down
  double neck_axial_rad = 0.0;      // positive to the left
  Eigen::Vector3d r_wrist_m = Eigen::Vector3d::Zero();  // wrist targets (MVN Hand origins)
  Eigen::Vector3d l_wrist_m = Eigen::Vector3d::Zero();
  double r_swivel_rad = 0.3;        // elbow swivel about the shoulder-wrist line: 0 down-and-back, positive outward
  double l_swivel_rad = 0.3;
  double r_pronation_rad = 0.0;     // forearm rotation, 0 = thumb along the forearm's anatomical x (N-pose: forward)
  double l_pronation_rad = 0.0;
  double r_wrist_flexion_rad = 0.0; // hand in forearm about the lateral axis
  double l_wrist_flexion_rad = 0.0;
  Eigen::Vector3d r_ankle_m = Eigen::Vector3d::Zero();  // ankles (MVN Foot origins), feet flat on the floor
  Eigen::Vector3d l_ankle_m = Eigen::Vector3d::Zero();
  double r_foot_yaw_rad = 0.0;      // heading of each foot
  double l_foot_yaw_rad = 0.0;
};

// the pose the command gives: forward kinematics of pelvis, spine, neck and clavicles; each arm reaches its wrist
// target (or the point at 0.98 of its length along the shoulder-wrist line when the target is farther) with the
// elbow on the commanded swivel; each leg joins its hip to its ankle with the knee forward over the foot (the hip
// is held at 0.995 of the leg's length from the ankle at most)
retarget::BodyPose pose_body(const Skeleton& skeleton, const BodyCommand& command);

// the standing height of the pelvis over ankles at the given lateral offset, with the knees bent by knee_rad
double standing_pelvis_height_m(const Skeleton& skeleton, double ankle_half_width_m, double knee_rad);

// the position of a shoulder joint centre (right: right = true) for a command, without posing the arms
Eigen::Vector3d shoulder_m(const Skeleton& skeleton, const BodyCommand& command, bool right);

// [out] rotation_t8 (anatomical to operator frame) and origin_t8_m of T8 for a command
void trunk_frame(const Skeleton& skeleton, const BodyCommand& command, Eigen::Matrix3d& rotation_t8,
                 Eigen::Vector3d& origin_t8_m);

}  // namespace prescient::generate
