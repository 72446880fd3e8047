// retarget/human_body.hpp: what retargeting measures on the operator's Xsens body — anatomical segment frames, the
// MVN joint angles computed from segment orientations, the whole-body centre of mass and the facing direction.
//
// Frames. MVN segment frames are aligned with the global frame (x forward, y left, z up) in the calibration T-pose:
// arms horizontal, palms down, so an arm segment's long axis is its -y (right arm) or +y (left arm); this was
// checked on data/putaside_box, where (RightForeArm - RightUpperArm) is (0, -0.315, 0) in the upper arm's frame at
// every sample. An *anatomical* frame is aligned with the global frame in the N-pose instead (arms hanging, thumbs
// forward, every long axis along z): R_anat = R_segment * C, with C = R_x(-90 deg) for RightUpperArm, RightForeArm,
// RightHand, C = R_x(+90 deg) for the left ones and C = I for every other segment (trunk, head, clavicles and legs
// do not move between the two poses).
//
// Joint angles. The rotation of a child's anatomical frame in its parent's, R = R_p^T R_c, is split into intrinsic
// Euler angles R = R_y(a) R_x(b) R_z(c): a about the lateral axis (flexion/extension), then b about the forward
// axis (abduction, lateral bending), then c about the child's long axis (axial rotation). This is the order of
// iCub's torso (pitch, roll, yaw), neck and shoulder (pitch, roll, yaw) joints, and the ISB/MVN Z-X-Y order written
// in these axes. It is singular at b = +-90 deg (c is then set to 0). MVN's three angles per joint are reported as
//   x = s_x b,  y = s_y c,  z = s_z a
// with z positive in anatomical flexion (forward bending of spine and neck, forward raise of the shoulder and hip,
// elbow and knee bending, ankle dorsiflexion: s_z = +1 for the spine, neck, head and knees, -1 for the other joints),
// x positive in abduction (s_x = -1 on the right, +1 on the left; lateral bending to the right is positive on the
// centre line, s_x = +1) and y positive in internal rotation / pronation (s_y = +1 on the right, -1 on the left;
// rotation to the left on the centre line). On data/putaside_box the elbow flexion computed this way equals the
// exported jRightElbow z within 1 deg; MVN's pronation angle has a 90 deg offset (its forearm reference is
// supinated), which the offsets of S2 cancel.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "prescient/core/trajectory.hpp"

namespace prescient::retarget {

// the MVN body: 23 segments, 22 joints
inline constexpr int kSegmentCount = 23;
inline constexpr int kJointCount = 22;

// MVN segment indices (io::kXsensSegments order)
enum Segment : int {
  kPelvis = 0, kL5, kL3, kT12, kT8, kNeck, kHead,
  kRightShoulder, kRightUpperArm, kRightForeArm, kRightHand,
  kLeftShoulder, kLeftUpperArm, kLeftForeArm, kLeftHand,
  kRightUpperLeg, kRightLowerLeg, kRightFoot, kRightToe,
  kLeftUpperLeg, kLeftLowerLeg, kLeftFoot, kLeftToe,
};

// one sample of the operator's body, in the MVN global frame (z up, arbitrary heading and origin)
struct BodyPose {
  // (3 x 23) column s: origin of segment s [m] (its proximal joint: Pelvis between the hips, Hand at the wrist,
  // Foot at the ankle, Toe at the ball of the foot)
  Eigen::Matrix<double, 3, kSegmentCount> position_m = Eigen::Matrix<double, 3, kSegmentCount>::Zero();
  // (4 x 23) column s: orientation of segment s, unit quaternion (w, x, y, z), segment to global
  Eigen::Matrix<double, 4, kSegmentCount> orientation_wxyz = Eigen::Matrix<double, 4, kSegmentCount>::Zero();
};

// the column of every segment's "_x" and "_qw" in a segment trajectory (io::read_xsens_segments names)
struct SegmentColumns {
  int position[kSegmentCount] = {};
  int orientation[kSegmentCount] = {};
};
// finds the columns; throws core::InputError naming the trajectory's source when one is missing
SegmentColumns segment_columns(const core::Trajectory& segments);
// [out] pose: row `row` of a segment trajectory
void read_pose(const core::Trajectory& segments, const SegmentColumns& columns, int row, BodyPose& pose);

// rotation matrix of segment s (segment to global)
Eigen::Matrix3d segment_rotation(const BodyPose& pose, int s);
// the constant C of segment s: anatomical frame = segment frame * C (see the file comment)
Eigen::Matrix3d anatomical_offset(int s);
// rotation of segment s's anatomical frame (anatomical to global)
Eigen::Matrix3d anatomical_rotation(const BodyPose& pose, int s);

// intrinsic Euler angles (a, b, c) [rad] with r = R_y(a) R_x(b) R_z(c); a, c in (-pi, pi], b in [-pi/2, pi/2]
Eigen::Vector3d euler_yxz(const Eigen::Matrix3d& r);
// R_y(a) R_x(b) R_z(c)
Eigen::Matrix3d rotation_yxz(double a_rad, double b_rad, double c_rad);

// an MVN joint: parent and child segment, side (+1 left, -1 right, 0 centre line) and flexion sign s_z
struct MvnJoint {
  int parent = 0;
  int child = 0;
  int side = 0;
  int flexion_sign = 1;
};
// the 22 MVN joints in io::kXsensJoints order
const MvnJoint& mvn_joint(int j);

// (3 x 22) column j: MVN joint j's angles (x, y, z) [rad] with the signs of the file comment
Eigen::Matrix<double, 3, kJointCount> joint_angles_rad(const BodyPose& pose);

// the human angles that iCub's retargeted joints follow [rad], signs as MVN's (file comment)
struct HumanPosture {
  double torso_flexion_rad = 0.0;    // T8 in Pelvis: a (the four spine joints together)
  double torso_lateral_rad = 0.0;    // b, positive bending to the right
  double torso_axial_rad = 0.0;      // c, positive turning left
  double neck_flexion_rad = 0.0;     // Head in T8: a (jT1C7 and jC1Head together), positive looking down
  double neck_axial_rad = 0.0;       // c, positive turning left
  double r_shoulder_rotation_rad = 0.0;  // RightUpperArm in T8: +c, internal rotation
  double l_shoulder_rotation_rad = 0.0;  // LeftUpperArm in T8: -c, internal rotation
  double r_elbow_flexion_rad = 0.0;  // RightForeArm in RightUpperArm: -a
  double l_elbow_flexion_rad = 0.0;
  double r_pronation_rad = 0.0;      // axial rotation of jRightElbow plus jRightWrist: +c + c
  double l_pronation_rad = 0.0;      // the left's: -(c + c)
};
// measures the posture
HumanPosture human_posture(const BodyPose& pose);

// segment mass shares and centre-of-mass locations of de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's
// segment inertia parameters", J. Biomech. 29(9):1223-1230, Table 4, males (shares of body mass; CoM as a share of
// the segment from its first endpoint). The sum of the shares is 1.
struct SegmentMassShare {
  double head = 0.0694;       // CERV -> VERT 0.5002 (de Leva gives it from VERT: the midpoint either way)
  double trunk = 0.4346;      // CERV -> MIDH 0.5138
  double upper_arm = 0.0271;  // SJC -> EJC 0.5772
  double forearm = 0.0162;    // EJC -> WJC 0.4574
  double hand = 0.0061;       // WJC -> MET3 0.7900
  double thigh = 0.1416;      // HJC -> KJC 0.4095
  double shank = 0.0433;      // KJC -> AJC 0.4395
  double foot = 0.0137;       // HEEL -> TTIP 0.4415
};
// landmarks MVN does not give, and how they are placed: the vertex 0.243 m from the cervicale along the head's
// long axis (de Leva's mean male head, vertex-cervicale); the third metacarpale 0.086 m from the wrist along the
// hand's long axis (his mean male hand, wrist-MET3); the foot's CoM midway between the ankle (Foot origin) and the
// ball of the foot (Toe origin), which is where 44 % of heel-to-toe-tip falls on an adult foot
inline constexpr double kHeadLength_m = 0.243;
inline constexpr double kHandLength_m = 0.086;

// the whole-body centre of mass [m], global frame, from segment origins (Neck origin = cervicale, Pelvis's upper
// leg origins = hip joint centres, arm and leg segment origins = their proximal joints) and the de Leva shares
Eigen::Vector3d estimate_com_m(const BodyPose& pose);

// the operator's facing direction: the heading [rad] of the pelvis's anatomical x axis projected on the ground
// (atan2 of its y and x components in the global frame)
double heading_rad(const BodyPose& pose);

}  // namespace prescient::retarget
