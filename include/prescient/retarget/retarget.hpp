// retarget/retarget.hpp: the operator's body -> the robot's reference trajectories (paper Supplementary I-C): CoM
// ground projection by the normalised offset between the feet, waist height, hand positions and joint postures (S2).
//
// Each sample, in the robot frame (x forward, y left, z up; the home pose's world frame):
//   hands    p_R(i) = p_R,home + 0.4 * R^T (p_H(i) - p_H(0))      R: rotation about z by the operator's heading at
//                                                                 sample 0 (retarget/human_body.hpp, heading_rad);
//                                                                 p_H: the Xsens RightHand / LeftHand origins (wrists)
//   postures q_R(i) = clamp(q_R,home + (q_H(i) - q_H(0)))          S2, per joint of kPostureJoints, clamped to the
//                                                                 joint limits; q_H as mapped below
//   CoM      o      = (c - l).(r - l) / |r - l|^2                  the paper's normalised offset on the line between
//                                                                 the feet (c, l, r: ground projections of the human
//                                                                 CoM and of the left/right ankles), clamped to [0, 1]
//            d      = (c - l).n,  n the unit normal of the feet line pointing forward; normalised by the human's
//                     forward range (d >= 0) or backward range (d < 0) into u in [-1, 1]
//            c_R    = l_R + o (r_R - l_R) + u * (forward or backward range of the robot) n_R   (robot soles l_R, r_R)
//   waist    z_R(i) = clamp(z_R,home + k (z_pelvis(i) - z_pelvis(0)), waist_min, waist_max)
//   CoM z    z_R,home,com + k (z_com(i) - z_com(0))               k = 0.4, the hands' factor (a drop of the human
//                                                                 pelvis by 0.3 m is 0.12 m for the robot, inside
//                                                                 the 0.15 m it can squat)
// Sample 0 is the first sample retargeted, or the calibration pose given to calibrate().
//
// Human -> iCub joint mapping (human angles of human_body.hpp; iCub signs from data/robot: positive torso_pitch
// leans forward, torso_roll leans left, torso_yaw turns right, neck_pitch looks up, neck_yaw turns left,
// *_shoulder_yaw rotates the arm internally, *_elbow bends, *_wrist_prosup pronates):
//   torso_pitch    = +torso_flexion      torso_roll = -torso_lateral      torso_yaw = -torso_axial
//   neck_pitch     = -neck_flexion       neck_yaw   = +neck_axial
//   r_shoulder_yaw = +r_shoulder_rotation   r_elbow = +r_elbow_flexion   r_wrist_prosup = +r_pronation
//   l_shoulder_yaw = +l_shoulder_rotation   l_elbow = +l_elbow_flexion   l_wrist_prosup = +l_pronation
// The other iCub joints stay at home (the whole-body controller solves them for the hands, waist and CoM). The
// human angles come from the segment orientations of pN.csv, not from the N.csv joint export, which the shipped
// recordings give at another rate and trimming.
#pragma once

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/core/trajectory.hpp"
#include "prescient/retarget/human_body.hpp"
#include "prescient/retarget/robot_home.hpp"

namespace prescient::retarget {

// the iCub joints retargeting drives, in the order of RobotReference::posture_rad
inline constexpr std::array<std::string_view, 11> kPostureJoints = {
    "r_shoulder_yaw", "r_elbow",   "r_wrist_prosup", "l_shoulder_yaw", "l_elbow",  "l_wrist_prosup",
    "neck_pitch",     "neck_yaw",  "torso_pitch",    "torso_roll",     "torso_yaw"};

// the fixed parameters of retargeting
struct RetargetModel {
  RobotHome robot;
  std::array<int, kPostureJoints.size()> posture_index{};  // index of each posture joint in robot.joint_names
  double hand_scale = 0.4;            // the paper's fixed scaling factor of end-effector translations
  double height_scale = 0.4;          // k of the waist and CoM heights: the paper's factor of every translation;
                                      // 0: robot waist_home / human pelvis z at sample 0 (same-shape squats)
  double human_forward_m = 0.0;       // the operator's forward CoM range from the ankle line; 0: the distance to
                                      // the balls of the feet (Toe origins) at sample 0
  double human_backward_m = 0.06;     // backward range: the heel, about a quarter of a 0.26 m foot behind the ankle
};

// a model over a robot, with the defaults above; throws core::InputError if a posture joint is missing
RetargetModel make_retarget_model(RobotHome robot);

// what retargeting keeps from sample 0 (the "0" of S2), per run
struct RetargetState {
  bool initialised = false;
  double heading_rad = 0.0;
  Eigen::Matrix3d world_to_robot = Eigen::Matrix3d::Identity();  // rotation about z by -heading
  Eigen::Vector3d r_hand0_m = Eigen::Vector3d::Zero();           // human wrists at 0, global frame
  Eigen::Vector3d l_hand0_m = Eigen::Vector3d::Zero();
  double pelvis0_z_m = 0.0;
  double com0_z_m = 0.0;
  double height_scale = 1.0;
  double human_forward_m = 0.1;
  double human_backward_m = 0.06;
  std::array<double, kPostureJoints.size()> human0_rad{};  // q_H(0), in kPostureJoints order
};

// one reference sample for the whole-body controller (robot frame, m and rad)
struct RobotReference {
  double com_x_m = 0.0, com_y_m = 0.0, com_z_m = 0.0;
  double waist_z_m = 0.0;
  Eigen::Vector3d right_hand_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d left_hand_m = Eigen::Vector3d::Zero();
  std::array<double, kPostureJoints.size()> posture_rad{};  // kPostureJoints order
  double com_offset = 0.5;        // o, in [0, 1]
  double com_orthogonal = 0.0;    // u, in [-1, 1]
};

// a fresh state: the next retarget_step takes its pose as sample 0
RetargetState make_retarget_state();

// records the operator's calibration pose as the "0" of S2 (the pose matched to the robot's home): teleoperation
// starts in it, and a recording made later in the session is retargeted from it rather than from its own first
// sample
void calibrate(const RetargetModel& model, RetargetState& state, const BodyPose& pose);

// retargets one body pose; the first call on a state that was not calibrated records its pose as sample 0. No heap
// allocation.
RobotReference retarget_step(const RetargetModel& model, RetargetState& state, const BodyPose& pose);

// the columns of a retargeted trajectory: com_x, com_y, com_z, waist_z, right_hand_x/y/z, left_hand_x/y/z [m],
// then kPostureJoints [rad]
const std::vector<std::string>& reference_signal_names();

// [out] row (reference_signal_names().size()): one reference in the column order of reference_signal_names()
void write_reference(const RobotReference& reference, std::span<double> row);

// retargets a segment trajectory (io::read_xsens_segments columns) sample by sample; same time stamps
core::Trajectory retarget_trajectory(const RetargetModel& model, const core::Trajectory& segments);

// retargets one Xsens segment export (a pN.csv sampled at rate_hz): io::read_xsens_segments, then
// retarget_trajectory (what `prescient retarget` does per recording); throws core::InputError naming the file
core::Trajectory retarget_recording(const RetargetModel& model, const std::filesystem::path& segments_csv,
                                    double rate_hz);

// the motions of a dataset of Xsens recordings (io::load_dataset: a task folder, a folder of them or an index),
// each replaced by its retargeted segment export; task and id kept. options.rate_hz 0 means 60 Hz. Throws
// core::InputError naming the folder when a motion is not an Xsens segment export.
std::vector<core::Motion> load_retargeted_dataset(const RetargetModel& model, const std::filesystem::path& path,
                                                  const io::LoadOptions& options = {});

// S2 for one joint: q0_robot + (qi_human - q0_human), the difference wrapped to (-pi, pi]
double joint_offset(double q0_robot_rad, double qi_human_rad, double q0_human_rad);

// the paper's normalised CoM offset o (unclamped) of a ground point on the line from the left to the right foot
double com_line_offset(const Eigen::Vector2d& com_m, const Eigen::Vector2d& l_foot_m, const Eigen::Vector2d& r_foot_m);

// unit ground normal of the feet line pointing forward: the right-to-left direction (l - r) turned by -90 deg
Eigen::Vector2d feet_forward(const Eigen::Vector2d& l_foot_m, const Eigen::Vector2d& r_foot_m);

// the signed distance of the CoM in front of the feet line, normalised by forward_m (in front) or backward_m
// (behind), clamped to [-1, 1]
double com_orthogonal_offset(const Eigen::Vector2d& com_m, const Eigen::Vector2d& l_foot_m,
                             const Eigen::Vector2d& r_foot_m, double forward_m, double backward_m);

// the robot's CoM ground point for the offsets o (on the soles' line) and u (orthogonal, in [-1, 1])
Eigen::Vector2d robot_com_ground(const RobotHome& robot, double offset, double orthogonal);

}  // namespace prescient::retarget
