// generate/skeleton.cpp: Winter's proportions, forward kinematics of the trunk and two-link IK of arms and legs.
#include "prescient/generate/skeleton.hpp"

#include <algorithm>
#include <cmath>

namespace prescient::generate {

namespace {

using retarget::BodyPose;

Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

// stores segment s with its anatomical rotation and origin
void set_segment(BodyPose& pose, int s, const Eigen::Matrix3d& anatomical, const Eigen::Vector3d& origin) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(anatomical * retarget::anatomical_offset(s).transpose()));
  pose.orientation_wxyz.col(s) = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  pose.position_m.col(s) = origin;
}

// a frame from its y and z axes (y is made orthogonal to z)
Eigen::Matrix3d frame_yz(const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d r;
  const Eigen::Vector3d zn = z.normalized();
  const Eigen::Vector3d yn = (y - y.dot(zn) * zn).normalized();
  r.col(0) = yn.cross(zn);
  r.col(1) = yn;
  r.col(2) = zn;
  return r;
}

// two-link IK: the middle joint of a chain from `root` towards `tip`, bending towards `bend` (a direction roughly
// perpendicular to root->tip); `tip` is moved onto the reachable sphere if needed
Eigen::Vector3d middle_joint(const Eigen::Vector3d& root, Eigen::Vector3d& tip, double l1, double l2,
                             const Eigen::Vector3d& bend, double max_reach_share) {
  Eigen::Vector3d u = tip - root;
  double d = u.norm();
  const double d_max = max_reach_share * (l1 + l2);
  const double d_min = std::abs(l1 - l2) + 1e-3;
  u /= std::max(d, 1e-9);
  if (d > d_max || d < d_min) {
    d = std::clamp(d, d_min, d_max);
    tip = root + d * u;
  }
  const double a = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
  const double h = std::sqrt(std::max(0.0, l1 * l1 - a * a));
  const Eigen::Vector3d v = (bend - bend.dot(u) * u).normalized();
  return root + a * u + h * v;
}

}  // namespace

Skeleton make_skeleton(double stature_m) {
  const double h = stature_m;
  Skeleton s;
  s.stature_m = h;
  s.upper_arm_m = 0.186 * h;
  s.forearm_m = 0.146 * h;
  s.thigh_m = 0.245 * h;
  s.shank_m = 0.246 * h;
  s.ankle_height_m = 0.039 * h;
  const double foot = 0.152 * h;
  s.ball_forward_m = (0.72 - 0.25) * foot;
  s.hip_half_width_m = 0.05 * h;
  s.shoulder_half_width_m = 0.259 * h / 2.0 - 0.05;
  const double hip_z = 0.530 * h;
  const double shoulder_z = 0.818 * h - 0.03;
  const double cervicale_z = shoulder_z + 0.03 * h;
  const double spine = cervicale_z - hip_z;
  s.spine_m = {0.19 * spine, 0.20 * spine, 0.18 * spine, 0.18 * spine, 0.25 * spine};
  s.neck_m = 0.05 * h;
  // the clavicle starts beside the sternum, 0.08 m above T8 (as in data/putaside_box)
  const double t8_z = hip_z + 0.75 * spine;
  s.clavicle_in_t8_m = Eigen::Vector3d(0.0, -0.025, 0.08);
  s.shoulder_below_clavicle_m = t8_z + 0.08 - shoulder_z;
  return s;
}

double standing_pelvis_height_m(const Skeleton& skeleton, double ankle_half_width_m, double knee_rad) {
  const double l1 = skeleton.thigh_m, l2 = skeleton.shank_m;
  const double d = std::sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(knee_rad));
  const double lateral = ankle_half_width_m - skeleton.hip_half_width_m;
  return skeleton.ankle_height_m + std::sqrt(std::max(0.0, d * d - lateral * lateral));
}

namespace {

Eigen::Matrix3d pelvis_rotation(const BodyCommand& c) {
  return rot_z(c.pelvis_yaw_rad) * retarget::rotation_yxz(c.pelvis_pitch_rad, c.pelvis_roll_rad, 0.0);
}

// the rotation of T8 (spine joints composed)
Eigen::Matrix3d t8_rotation(const Skeleton& s, const BodyCommand& c, std::array<Eigen::Matrix3d, 5>* chain) {
  Eigen::Matrix3d r = pelvis_rotation(c);
  if (chain) (*chain)[0] = r;
  for (int k = 0; k < 4; ++k) {
    const double share = s.spine_share[static_cast<std::size_t>(k)];
    r = r * retarget::rotation_yxz(share * c.spine_flexion_rad, share * c.spine_lateral_rad, share * c.spine_axial_rad);
    if (chain) (*chain)[static_cast<std::size_t>(k) + 1] = r;
  }
  return r;
}

Eigen::Vector3d t8_origin(const Skeleton& s, const BodyCommand& c, const std::array<Eigen::Matrix3d, 5>& chain) {
  Eigen::Vector3d p = c.pelvis_m;
  for (int k = 0; k < 4; ++k) {
    p += chain[static_cast<std::size_t>(k)] * Eigen::Vector3d(0, 0, s.spine_m[static_cast<std::size_t>(k)]);
  }
  return p;
}

}  // namespace

Eigen::Vector3d shoulder_m(const Skeleton& s, const BodyCommand& c, bool right) {
  std::array<Eigen::Matrix3d, 5> chain;
  const Eigen::Matrix3d t8 = t8_rotation(s, c, &chain);
  const double side = right ? -1.0 : 1.0;
  const Eigen::Vector3d clavicle(s.clavicle_in_t8_m.x(), side * std::abs(s.clavicle_in_t8_m.y()), s.clavicle_in_t8_m.z());
  const Eigen::Vector3d origin = t8_origin(s, c, chain) + t8 * clavicle;
  const double out = s.shoulder_half_width_m - std::abs(s.clavicle_in_t8_m.y());
  return origin + t8 * Eigen::Vector3d(0.0, side * out, -s.shoulder_below_clavicle_m);
}

void trunk_frame(const Skeleton& s, const BodyCommand& c, Eigen::Matrix3d& rotation_t8, Eigen::Vector3d& origin_t8_m) {
  std::array<Eigen::Matrix3d, 5> chain;
  rotation_t8 = t8_rotation(s, c, &chain);
  origin_t8_m = t8_origin(s, c, chain);
}

BodyPose pose_body(const Skeleton& s, const BodyCommand& c) {
  using namespace retarget;
  BodyPose pose;
  // pelvis and spine
  std::array<Eigen::Matrix3d, 5> chain;
  const Eigen::Matrix3d t8 = t8_rotation(s, c, &chain);
  const int spine_segments[5] = {kPelvis, kL5, kL3, kT12, kT8};
  Eigen::Vector3d p = c.pelvis_m;
  for (int k = 0; k < 5; ++k) {
    set_segment(pose, spine_segments[k], chain[static_cast<std::size_t>(k)], p);
    p += chain[static_cast<std::size_t>(k)] * Eigen::Vector3d(0, 0, s.spine_m[static_cast<std::size_t>(k)]);
  }
  const Eigen::Vector3d t8_p = pose.position_m.col(kT8);
  // neck and head
  const Eigen::Matrix3d neck = t8 * rotation_yxz(s.neck_share * c.neck_flexion_rad, 0.0, s.neck_share * c.neck_axial_rad);
  set_segment(pose, kNeck, neck, p);
  const Eigen::Matrix3d head =
      neck * rotation_yxz((1.0 - s.neck_share) * c.neck_flexion_rad, 0.0, (1.0 - s.neck_share) * c.neck_axial_rad);
  set_segment(pose, kHead, head, p + neck * Eigen::Vector3d(0, 0, s.neck_m));
  // arms
  for (const bool right : {true, false}) {
    const double side = right ? -1.0 : 1.0;
    const int clavicle = right ? kRightShoulder : kLeftShoulder;
    const Eigen::Vector3d clavicle_p =
        t8_p + t8 * Eigen::Vector3d(s.clavicle_in_t8_m.x(), side * std::abs(s.clavicle_in_t8_m.y()), s.clavicle_in_t8_m.z());
    set_segment(pose, clavicle, t8, clavicle_p);
    const Eigen::Vector3d shoulder = shoulder_m(s, c, right);
    Eigen::Vector3d wrist = right ? c.r_wrist_m : c.l_wrist_m;
    // the elbow points down and back in the trunk's frame, turned outward about the shoulder-wrist line by swivel
    const Eigen::Vector3d u = (wrist - shoulder).normalized();
    const Eigen::Vector3d down = t8 * Eigen::Vector3d(-0.4, 0.0, -1.0).normalized();
    Eigen::Vector3d v0 = down - down.dot(u) * u;
    if (v0.norm() < 1e-6) {
      v0 = t8 * Eigen::Vector3d(-1.0, 0.0, 0.0);  // wrist straight along `down`: the elbow goes back
      v0 -= v0.dot(u) * u;
    }
    v0.normalize();
    const Eigen::Vector3d outward = (right ? -1.0 : 1.0) * u.cross(v0);
    const double swivel = right ? c.r_swivel_rad : c.l_swivel_rad;
    const Eigen::Vector3d bend = std::cos(swivel) * v0 + std::sin(swivel) * outward;
    const Eigen::Vector3d elbow = middle_joint(shoulder, wrist, s.upper_arm_m, s.forearm_m, bend, 0.98);
    // the hinge axis is normal to the arm's plane; anatomical y points to the operator's left for both arms
    const Eigen::Vector3d along = (wrist - shoulder).normalized();
    const Eigen::Vector3d off = ((elbow - shoulder) - (elbow - shoulder).dot(along) * along).normalized();
    const Eigen::Vector3d hinge = along.cross(off);
    const Eigen::Matrix3d upper = frame_yz(hinge, shoulder - elbow);
    const double pronation = right ? c.r_pronation_rad : -c.l_pronation_rad;
    const Eigen::Matrix3d fore = frame_yz(hinge, elbow - wrist) * Eigen::AngleAxisd(pronation, Eigen::Vector3d::UnitZ());
    const double wrist_flexion = right ? c.r_wrist_flexion_rad : c.l_wrist_flexion_rad;
    const Eigen::Matrix3d hand = fore * Eigen::AngleAxisd(-wrist_flexion, Eigen::Vector3d::UnitY());
    set_segment(pose, right ? kRightUpperArm : kLeftUpperArm, upper, shoulder);
    set_segment(pose, right ? kRightForeArm : kLeftForeArm, fore, elbow);
    set_segment(pose, right ? kRightHand : kLeftHand, hand, wrist);
  }
  // legs: hip -> knee -> ankle, knee forward over the foot
  const Eigen::Matrix3d pelvis = chain[0];
  for (const bool right : {true, false}) {
    const double side = right ? -1.0 : 1.0;
    const Eigen::Vector3d hip = c.pelvis_m + pelvis * Eigen::Vector3d(0.0, side * s.hip_half_width_m, 0.0);
    Eigen::Vector3d ankle = right ? c.r_ankle_m : c.l_ankle_m;
    const double foot_yaw = right ? c.r_foot_yaw_rad : c.l_foot_yaw_rad;
    const Eigen::Matrix3d foot = rot_z(foot_yaw);
    const Eigen::Vector3d forward = foot.col(0);
    // the leg keeps its length: if the hip were too high, the ankle would leave the floor; hold it at 0.995
    Eigen::Vector3d target = ankle;
    const Eigen::Vector3d knee = middle_joint(hip, target, s.thigh_m, s.shank_m, forward, 0.995);
    const Eigen::Vector3d down = (target - hip).normalized();
    const Eigen::Vector3d off = ((knee - hip) - (knee - hip).dot(down) * down).normalized();
    const Eigen::Vector3d hinge = off.cross(down);
    set_segment(pose, right ? kRightUpperLeg : kLeftUpperLeg, frame_yz(hinge, hip - knee), hip);
    set_segment(pose, right ? kRightLowerLeg : kLeftLowerLeg, frame_yz(hinge, knee - target), knee);
    set_segment(pose, right ? kRightFoot : kLeftFoot, foot, target);
    const Eigen::Vector3d ball =
        target + foot * Eigen::Vector3d(s.ball_forward_m, 0.0, s.ball_height_m - s.ankle_height_m);
    set_segment(pose, right ? kRightToe : kLeftToe, foot, ball);
  }
  return pose;
}

}  // namespace prescient::generate
