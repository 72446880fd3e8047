// generate/motion.cpp: rest, carrying and goal postures (reach, lean, squat, balance, gaze), and their timing.
#include "prescient/generate/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "prescient/retarget/human_body.hpp"

namespace prescient::generate {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kReachShare = 0.86;     // comfortable reach: shoulder-wrist distance / arm length
constexpr double kLeanFirst_rad = 40 * kDeg;
constexpr double kLeanMax_rad = 65 * kDeg;
constexpr double kSquatMax_m = 0.35;
constexpr double kHipShareOfLean = 0.45;
constexpr double kComForwardShare = 0.35;
constexpr double kBoxHalfWidth_m = 0.165;  // the wrists hold the sides of a 0.3 m box

// the whole-body posture that tracks move between (operator frame)
struct Posture {
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();
  double pelvis_pitch = 0.0, pelvis_yaw = 0.0;
  double spine_flexion = 0.0, spine_lateral = 0.0, spine_axial = 0.0;
  double head_pitch = 0.0, head_yaw = 0.0;  // in the operator frame: pitch positive looking down, yaw to the left
  Eigen::Vector3d r_wrist = Eigen::Vector3d::Zero(), l_wrist = Eigen::Vector3d::Zero();
  double r_pronation = 0.0, l_pronation = 0.0, r_swivel = 0.3, l_swivel = 0.3;
};

// the neck's share of a head orientation over the trunk's, within the neck's range
double neck_flexion(double head_pitch, double trunk_pitch) { return std::clamp(head_pitch - trunk_pitch, -0.6, 1.0); }
double neck_axial(double head_yaw, double trunk_yaw) { return std::clamp(head_yaw - trunk_yaw, -1.2, 1.2); }

// where the feet stand (they do not move during a demonstration)
struct Feet {
  Eigen::Vector3d r_ankle, l_ankle;
  double r_yaw, l_yaw;
};

// the "style" of one demonstration, shared by all its postures (a person holding the elbows high does so
// throughout): offsets of the elbow swivel and forearm pronation [rad], and of the trunk's turn, lateral bend and
// sideways shift at a goal [rad, m]
struct Style {
  double r_swivel = 0.0, l_swivel = 0.0, r_pronation = 0.0, l_pronation = 0.0;
  double trunk_axial = 0.0, pelvis_yaw = 0.0, lateral_bend = 0.0, lateral_shift_m = 0.0;
};

// an arm angle of a posture: its nominal value, the demonstration's style offset and a small per-posture part
double arm_angle(double nominal, double style, const Variability& v, Random& rng) {
  return nominal + style + rng.normal(0.0, 0.3 * v.angle_std_rad);
}

BodyCommand command_of(const Posture& p, const Feet& f) {
  BodyCommand c;
  c.pelvis_m = p.pelvis;
  c.pelvis_pitch_rad = p.pelvis_pitch;
  c.pelvis_yaw_rad = p.pelvis_yaw;
  c.spine_flexion_rad = p.spine_flexion;
  c.spine_lateral_rad = p.spine_lateral;
  c.spine_axial_rad = p.spine_axial;
  c.neck_flexion_rad = neck_flexion(p.head_pitch, p.pelvis_pitch + p.spine_flexion);
  c.neck_axial_rad = neck_axial(p.head_yaw, p.pelvis_yaw + p.spine_axial);
  c.r_wrist_m = p.r_wrist;
  c.l_wrist_m = p.l_wrist;
  c.r_pronation_rad = p.r_pronation;
  c.l_pronation_rad = p.l_pronation;
  c.r_swivel_rad = p.r_swivel;
  c.l_swivel_rad = p.l_swivel;
  c.r_ankle_m = f.r_ankle;
  c.l_ankle_m = f.l_ankle;
  c.r_foot_yaw_rad = f.r_yaw;
  c.l_foot_yaw_rad = f.l_yaw;
  return c;
}

Eigen::Vector3d jitter(Random& rng, double std_xy, double std_z) {
  const double x = rng.normal(0.0, std_xy);
  const double y = rng.normal(0.0, std_xy);
  return {x, y, rng.normal(0.0, std_z)};
}

double scale_of(const Skeleton& s) { return s.stature_m / 1.75; }

// standing at rest with the hands forward and the elbows bent (the pose teleoperation starts and calibrates in,
// like the robot's home); nominal: without this demonstration's variability (the session's calibration pose)
Posture rest_posture(const Skeleton& s, const Feet& f, const Style& style, const Variability& v, Random& rng,
                     bool nominal = false) {
  const double k = scale_of(s);
  auto normal = [&](double mean, double std) { return nominal ? mean : rng.normal(mean, std); };
  Posture p;
  const double ankle_half = 0.5 * (f.l_ankle.y() - f.r_ankle.y());
  p.pelvis = Eigen::Vector3d(-0.01 * k, 0.0, standing_pelvis_height_m(s, ankle_half, 6 * kDeg));
  p.pelvis_pitch = normal(0.05, 0.02);
  p.spine_flexion = normal(0.03, 0.02);
  p.head_pitch = normal(0.33, 0.05);
  p.r_wrist = Eigen::Vector3d(0.28 * k, -0.22 * k, 1.02 * k);
  p.l_wrist = Eigen::Vector3d(0.28 * k, 0.22 * k, 1.02 * k);
  if (!nominal) {
    p.r_wrist += jitter(rng, v.rest_std_m, v.rest_std_m);
    p.l_wrist += jitter(rng, v.rest_std_m, v.rest_std_m);
  }
  p.r_pronation = nominal ? 0.5 : arm_angle(0.5, style.r_pronation, v, rng);
  p.l_pronation = nominal ? 0.5 : arm_angle(0.5, style.l_pronation, v, rng);
  p.r_swivel = nominal ? 0.35 : arm_angle(0.35, style.r_swivel, v, rng);
  p.l_swivel = nominal ? 0.35 : arm_angle(0.35, style.l_swivel, v, rng);
  return p;
}

// the wrists on the sides of a box centred at `centre` with heading yaw
void box_wrists(const Eigen::Vector3d& centre, double yaw, Eigen::Vector3d& r_wrist, Eigen::Vector3d& l_wrist) {
  const Eigen::Vector3d lateral(-std::sin(yaw), std::cos(yaw), 0.0);
  r_wrist = centre - kBoxHalfWidth_m * lateral;
  l_wrist = centre + kBoxHalfWidth_m * lateral;
}

// holding the box in front of the chest
Posture carry_posture(const Skeleton& s, const Posture& rest, const Style& style, const Variability& v, Random& rng) {
  const double k = scale_of(s);
  Posture p = rest;
  const Eigen::Vector3d centre = Eigen::Vector3d(0.36 * k, 0.0, 1.08 * k) + jitter(rng, v.rest_std_m, v.rest_std_m);
  box_wrists(centre, rng.normal(0.0, 0.03), p.r_wrist, p.l_wrist);
  p.r_pronation = arm_angle(0.15, style.r_pronation, v, rng);
  p.l_pronation = arm_angle(0.15, style.l_pronation, v, rng);
  p.r_swivel = arm_angle(0.55, style.r_swivel, v, rng);
  p.l_swivel = arm_angle(0.55, style.l_swivel, v, rng);
  p.head_pitch = rng.normal(0.45, 0.05);
  return p;
}

// the pelvis moved back so that the CoM moves forward only kComForwardShare as far as with the pelvis where it is
void balance(const Skeleton& s, const Feet& f, double com_rest_x, Posture& p) {
  auto com_x = [&] { return retarget::estimate_com_m(pose_body(s, command_of(p, f))).x(); };
  const double wanted = com_rest_x + kComForwardShare * (com_x() - com_rest_x);
  for (int iteration = 0; iteration < 3; ++iteration) {
    // moving the pelvis moves the trunk, head and arms (about 85 % of the mass) with it
    p.pelvis.x() -= (com_x() - wanted) / 0.85;
  }
}

// the farthest active wrist goal from its shoulder, as a share of the arm's length
double reach_demand(const Skeleton& s, const Feet& f, const Posture& p, bool right, bool left) {
  const BodyCommand c = command_of(p, f);
  const double arm = s.upper_arm_m + s.forearm_m;
  double worst = 0.0;
  if (right) worst = std::max(worst, (p.r_wrist - shoulder_m(s, c, true)).norm() / arm);
  if (left) worst = std::max(worst, (p.l_wrist - shoulder_m(s, c, false)).norm() / arm);
  return worst;
}

// leans and squats from `base` (wrists already at their goals) until the active wrists are reachable; returns the
// lean [rad] and the drop [m] found
void lean_and_squat(const Skeleton& s, const Feet& f, const Posture& base, bool right, bool left, double com_rest_x,
                    double& lean, double& drop) {
  lean = 0.0;
  drop = 0.0;
  for (int step = 0; step < 200; ++step) {
    Posture p = base;
    p.pelvis_pitch = base.pelvis_pitch + kHipShareOfLean * lean;
    p.spine_flexion = base.spine_flexion + (1.0 - kHipShareOfLean) * lean;
    p.pelvis.z() = base.pelvis.z() - drop;
    balance(s, f, com_rest_x, p);
    if (reach_demand(s, f, p, right, left) <= kReachShare) {
      return;
    }
    if (lean < kLeanFirst_rad) {
      lean += 1 * kDeg;
    } else if (drop < kSquatMax_m) {
      drop += 0.01;
      lean = std::min(lean + 0.5 * kDeg, kLeanMax_rad);
    } else {
      return;
    }
  }
}

// the eyes' position in a posture (0.09 m ahead of and 0.08 m above the atlas, in the head's frame)
Eigen::Vector3d eyes(const Skeleton& s, const Feet& f, const Posture& p) {
  const retarget::BodyPose pose = pose_body(s, command_of(p, f));
  return pose.position_m.col(retarget::kHead) +
         retarget::anatomical_rotation(pose, retarget::kHead) * Eigen::Vector3d(0.09, 0.0, 0.08);
}

// neck angles that turn the head 75 % (pitch) and 70 % (yaw) of the way to look at target
void look_at(const Skeleton& s, const Feet& f, const Eigen::Vector3d& target, double gain, Posture& p) {
  Posture straight = p;
  straight.head_pitch = p.pelvis_pitch + p.spine_flexion;
  straight.head_yaw = p.pelvis_yaw + p.spine_axial;
  const Eigen::Vector3d eye = eyes(s, f, straight);
  const Eigen::Vector3d d = target - eye;
  const double elevation_down = std::atan2(-d.z(), d.head<2>().norm());
  // the azimuth of a target almost below the eyes is ill-defined: it fades in over the first 0.3 m
  const double azimuth = std::atan2(d.y(), d.x()) * std::min(1.0, d.head<2>().norm() / 0.3);
  p.head_pitch = 0.75 * gain * elevation_down;
  p.head_yaw = 0.70 * gain * azimuth;
}

// the posture at the goal of a movement: wrists at their goals, trunk leaning / squatting as needed, the head
// looking at `gaze`
Posture goal_posture(const Skeleton& s, const Feet& f, const Posture& from, const Eigen::Vector3d& r_goal,
                     const Eigen::Vector3d& l_goal, bool right, bool left, const Eigen::Vector3d& gaze,
                     double com_rest_x, const Style& style, const Variability& v, Random& rng) {
  Posture p = from;
  p.r_wrist = r_goal;
  p.l_wrist = l_goal;
  // the trunk turns towards the goal's azimuth from the middle of the shoulders
  const BodyCommand c = command_of(from, f);
  const Eigen::Vector3d mid_shoulder = 0.5 * (shoulder_m(s, c, true) + shoulder_m(s, c, false));
  const Eigen::Vector3d goal = right && left ? Eigen::Vector3d(0.5 * (r_goal + l_goal)) : (right ? r_goal : l_goal);
  const double azimuth = std::atan2(goal.y() - mid_shoulder.y(), goal.x() - mid_shoulder.x());
  const bool one_handed = right != left;
  p.spine_axial = (one_handed ? 0.2 * azimuth + 0.10 : 0.3 * azimuth) + style.trunk_axial;
  p.pelvis_yaw = 0.1 * azimuth + style.pelvis_yaw;
  p.pelvis.y() = from.pelvis.y() + (one_handed ? -0.02 : 0.03 * std::sin(azimuth)) + style.lateral_shift_m;
  double lean = 0.0, drop = 0.0;
  Posture base = p;
  base.pelvis_pitch = from.pelvis_pitch;
  base.spine_flexion = from.spine_flexion;
  lean_and_squat(s, f, base, right, left, com_rest_x, lean, drop);
  lean *= 1.0 + rng.normal(0.0, v.amplitude_std);
  drop = std::max(0.0, drop * (1.0 + rng.normal(0.0, v.amplitude_std)));
  p.pelvis_pitch = from.pelvis_pitch + kHipShareOfLean * lean;
  p.spine_flexion = from.spine_flexion + (1.0 - kHipShareOfLean) * lean;
  p.spine_lateral = (one_handed ? 0.25 * lean : -0.4 * std::sin(azimuth) * lean) + style.lateral_bend;
  p.pelvis.z() = from.pelvis.z() - drop;
  balance(s, f, com_rest_x, p);
  // a smaller lean than needed leaves the goal out of reach: lean on until it is comfortable again
  for (int step = 0; step < 40 && reach_demand(s, f, p, right, left) > kReachShare + 0.03; ++step) {
    lean += 1 * kDeg;
    p.pelvis_pitch = from.pelvis_pitch + kHipShareOfLean * lean;
    p.spine_flexion = from.spine_flexion + (1.0 - kHipShareOfLean) * lean;
    balance(s, f, com_rest_x, p);
  }
  look_at(s, f, gaze, 1.0 + rng.normal(0.0, v.head_gain_std), p);
  return p;
}

// moves every channel of `plan` from its current value to posture `to`: the head first and fast, the hands over
// [start, start + duration], the trunk slightly after them; the right wrist only when move_right_wrist
void move_body(MotionPlan& plan, const Posture& to, double start, double duration, double d_total, Random& rng,
               const Variability& v, bool move_right_wrist) {
  const double head_start = start - 0.03 * d_total + rng.normal(0.0, 0.3 * v.onset_std_s);
  const double head_duration = 0.14 * d_total * (1.0 + rng.normal(0.0, v.duration_std));
  const double trunk_start = start + 0.01 * d_total + rng.normal(0.0, 0.3 * v.onset_std_s);
  const double trunk_duration = duration * (1.0 + rng.normal(0.0, v.duration_std));
  move_to(plan.head_pitch, to.head_pitch, head_start, head_duration);
  move_to(plan.head_yaw, to.head_yaw, head_start, head_duration);
  plan.pelvis.move_to(to.pelvis, trunk_start, trunk_duration);
  move_to(plan.pelvis_pitch, to.pelvis_pitch, trunk_start, trunk_duration);
  move_to(plan.pelvis_yaw, to.pelvis_yaw, trunk_start, trunk_duration);
  move_to(plan.spine_flexion, to.spine_flexion, trunk_start, trunk_duration);
  move_to(plan.spine_lateral, to.spine_lateral, trunk_start, trunk_duration);
  move_to(plan.spine_axial, to.spine_axial, trunk_start, trunk_duration);
  if (move_right_wrist) {
    plan.r_wrist.move_to(to.r_wrist, start, duration);
  }
  if (!plan.l_wrist_in_trunk) {
    plan.l_wrist.move_to(to.l_wrist, start + rng.normal(0.0, 0.02), duration * (1.0 + rng.normal(0.0, 0.02)));
  }
  move_to(plan.r_pronation, to.r_pronation, start, duration);
  move_to(plan.l_pronation, to.l_pronation, start, duration);
  move_to(plan.r_swivel, to.r_swivel, start, duration);
  move_to(plan.l_swivel, to.l_swivel, start, duration);
}

void init_tracks(MotionPlan& plan, const Posture& p) {
  plan.pelvis.initial = p.pelvis;
  plan.pelvis_pitch = scalar_track(p.pelvis_pitch);
  plan.pelvis_yaw = scalar_track(p.pelvis_yaw);
  plan.spine_flexion = scalar_track(p.spine_flexion);
  plan.spine_lateral = scalar_track(p.spine_lateral);
  plan.spine_axial = scalar_track(p.spine_axial);
  plan.head_pitch = scalar_track(p.head_pitch);
  plan.head_yaw = scalar_track(p.head_yaw);
  plan.r_wrist.initial = p.r_wrist;
  plan.l_wrist.initial = p.l_wrist;
  plan.r_pronation = scalar_track(p.r_pronation);
  plan.l_pronation = scalar_track(p.l_pronation);
  plan.r_swivel = scalar_track(p.r_swivel);
  plan.l_swivel = scalar_track(p.l_swivel);
}

double phase(double fraction, double d_total, const Variability& v, Random& rng) {
  return fraction * d_total * (1.0 + rng.normal(0.0, v.duration_std));
}

}  // namespace

MotionPlan plan_motion(const Skeleton& s, const TrialSpec& trial, const Variability& v, Random& rng) {
  const double k = scale_of(s);
  MotionPlan plan;
  // stance: ankles 0.26 m apart (+-2 cm), toes out 8 deg (+-3 deg)
  Feet f;
  const double half = rng.normal(0.13 * k, 0.01);
  const double forward = rng.normal(0.0, 0.01);
  f.r_ankle = Eigen::Vector3d(-forward, -half, s.ankle_height_m);
  f.l_ankle = Eigen::Vector3d(forward, half, s.ankle_height_m);
  f.r_yaw = -rng.normal(8.0, 3.0) * kDeg;
  f.l_yaw = rng.normal(8.0, 3.0) * kDeg;
  plan.r_ankle_m = f.r_ankle;
  plan.l_ankle_m = f.l_ankle;
  plan.r_foot_yaw_rad = f.r_yaw;
  plan.l_foot_yaw_rad = f.l_yaw;

  // the phases below add up to 0.96-1.01 of d_total (reach: 0.96 direct, 1.01 with a detour; pick and place 0.97):
  // scaled so that the task's demonstrations last trial.duration_s on average
  const double phases_sum = trial.kind == TaskKind::kReach ? 0.985 : 0.97;
  const double d_total = trial.duration_s / phases_sum * (1.0 + rng.normal(0.0, v.duration_std));
  Style style;
  style.r_swivel = rng.normal(0.0, v.angle_std_rad);
  style.l_swivel = rng.normal(0.0, v.angle_std_rad);
  style.r_pronation = rng.normal(0.0, v.angle_std_rad);
  style.l_pronation = rng.normal(0.0, v.angle_std_rad);
  style.trunk_axial = rng.normal(0.0, 0.03);
  style.pelvis_yaw = rng.normal(0.0, 0.02);
  style.lateral_bend = rng.normal(0.0, 0.02);
  style.lateral_shift_m = rng.normal(0.0, 0.005);
  const Posture rest = rest_posture(s, f, style, v, rng);
  plan.calibration = command_of(rest_posture(s, f, style, v, rng, true), f);
  const double com_rest_x = retarget::estimate_com_m(pose_body(s, command_of(rest, f))).x();
  const Eigen::Vector3d goal = trial.goal_m + jitter(rng, v.goal_std_m, 0.5 * v.goal_std_m);
  const double t_on = std::max(0.15, 0.05 * d_total + rng.normal(0.0, v.onset_std_s));
  double end = 0.0;

  switch (trial.kind) {
    case TaskKind::kReach: {
      init_tracks(plan, rest);
      // the free left arm keeps its place in the trunk's frame
      {
        Eigen::Matrix3d r_t8;
        Eigen::Vector3d p_t8;
        trunk_frame(s, command_of(rest, f), r_t8, p_t8);
        plan.l_wrist_in_trunk = true;
        plan.l_wrist.initial = r_t8.transpose() * (rest.l_wrist - p_t8);
      }
      Posture at_goal = goal_posture(s, f, rest, goal, rest.l_wrist, true, false, goal, com_rest_x, style, v, rng);
      at_goal.r_pronation = arm_angle(0.05, style.r_pronation, v, rng);
      at_goal.r_swivel = arm_angle(0.45, style.r_swivel, v, rng);
      // the hand: directly, or through the detour's via-points with overlapping submovements
      double reach_end = 0.0;
      if (trial.via_m.empty()) {
        const double d = phase(0.37, d_total, v, rng);
        plan.r_wrist.move_to(goal, t_on, d);
        reach_end = t_on + d;
      } else {
        double start = t_on;
        const double n = static_cast<double>(trial.via_m.size());
        const double d_via = phase(0.25 / std::sqrt(n), d_total, v, rng);
        for (const Eigen::Vector3d& via : trial.via_m) {
          plan.r_wrist.move_to(via + jitter(rng, v.via_std_m, v.via_std_m), start, d_via);
          start += 0.6 * d_via;
        }
        const double d_goal = phase(0.27, d_total, v, rng);
        plan.r_wrist.move_to(goal, start, d_goal);
        reach_end = start + d_goal;
      }
      move_body(plan, at_goal, t_on, reach_end - t_on, d_total, rng, v, false);
      plan.l_wrist.move_to(plan.l_wrist.initial + jitter(rng, 0.01, 0.01), t_on, reach_end - t_on);
      // grasp, then bring the bottle back near the body, a little higher than the hand started
      const double t_back = reach_end + phase(0.09, d_total, v, rng);
      Posture back = rest;
      back.r_wrist = rest.r_wrist + Eigen::Vector3d(0.04 * k, -0.02 * k, 0.08 * k) + jitter(rng, 0.5 * v.rest_std_m, 0.5 * v.rest_std_m);
      back.r_pronation = arm_angle(0.05, style.r_pronation, v, rng);
      back.r_swivel = arm_angle(0.4, style.r_swivel, v, rng);
      back.head_pitch = rng.normal(rest.head_pitch + 0.1, 0.04);  // looking back at the scene
      const double d_back = phase(0.34, d_total, v, rng);
      plan.r_wrist.move_to(back.r_wrist, t_back, d_back);
      move_body(plan, back, t_back, d_back, d_total, rng, v, false);
      plan.l_wrist.move_to(plan.l_wrist.initial, t_back, d_back);
      end = t_back + d_back;
      break;
    }
    case TaskKind::kPick: {
      init_tracks(plan, rest);
      Eigen::Vector3d r_goal, l_goal;
      box_wrists(goal, trial.box_yaw_rad + rng.normal(0.0, 0.05), r_goal, l_goal);
      Posture at_box = goal_posture(s, f, rest, r_goal, l_goal, true, true, goal, com_rest_x, style, v, rng);
      at_box.r_pronation = arm_angle(0.15, style.r_pronation, v, rng);
      at_box.l_pronation = arm_angle(0.15, style.l_pronation, v, rng);
      at_box.r_swivel = arm_angle(0.5, style.r_swivel, v, rng);
      at_box.l_swivel = arm_angle(0.5, style.l_swivel, v, rng);
      const double d_reach = phase(0.36, d_total, v, rng);
      move_body(plan, at_box, t_on, d_reach, d_total, rng, v, true);
      const double t_lift = t_on + d_reach + phase(0.07, d_total, v, rng);
      const Posture carry = carry_posture(s, rest, style, v, rng);
      const double d_lift = phase(0.38, d_total, v, rng);
      move_body(plan, carry, t_lift, d_lift, d_total, rng, v, true);
      end = t_lift + d_lift;
      break;
    }
    case TaskKind::kPlace: {
      const Posture carry = carry_posture(s, rest, style, v, rng);
      init_tracks(plan, carry);
      Eigen::Vector3d r_goal, l_goal;
      const double yaw = trial.box_yaw_rad + rng.normal(0.0, 0.05);
      box_wrists(goal, yaw, r_goal, l_goal);
      Posture at_place = goal_posture(s, f, carry, r_goal, l_goal, true, true, goal, com_rest_x, style, v, rng);
      const double d_move = phase(0.36, d_total, v, rng);
      move_body(plan, at_place, t_on, d_move, d_total, rng, v, true);
      // release: the hands open sideways and up
      const double t_release = t_on + d_move + phase(0.02, d_total, v, rng);
      const double d_release = phase(0.07, d_total, v, rng);
      const Eigen::Vector3d lateral(-std::sin(yaw), std::cos(yaw), 0.0);
      plan.r_wrist.move_to(r_goal - 0.04 * lateral + Eigen::Vector3d(0, 0, 0.02), t_release, d_release);
      plan.l_wrist.move_to(l_goal + 0.04 * lateral + Eigen::Vector3d(0, 0, 0.02), t_release, d_release);
      const double t_back = t_release + d_release;
      Posture after = rest;
      after.head_pitch = rng.normal(0.3, 0.04);
      const double d_back = phase(0.36, d_total, v, rng);
      move_body(plan, after, t_back, d_back, d_total, rng, v, true);
      end = t_back + d_back;
      break;
    }
  }
  double last = end;
  for (const Track* t : {&plan.pelvis, &plan.head_pitch, &plan.spine_flexion, &plan.r_wrist, &plan.l_wrist}) {
    last = std::max(last, t->end_s());
  }
  // the recording ends after a still moment proportional to the motion (recordings are trimmed at rest)
  plan.plan_duration_s = last + phase(0.10, d_total, v, rng);
  plan.alpha = rng.log_uniform(v.alpha_min, v.alpha_max);
  plan.duration_s = plan.plan_duration_s / plan.alpha;
  plan.warp.a1 = rng.uniform(-v.warp_max, v.warp_max);
  plan.warp.a2 = rng.uniform(-v.warp_max, v.warp_max);
  for (int i = 0; i < 2; ++i) {
    plan.sway_amplitude_m(i) = rng.uniform(0.6, 1.3) * v.sway_m;
    plan.sway_frequency_hz(i) = rng.uniform(0.15, 0.45);
    plan.sway_phase_rad(i) = rng.uniform(0.0, 2.0 * std::numbers::pi);
  }
  return plan;
}

BodyCommand command_at(const Skeleton& s, const MotionPlan& plan, double t_s) {
  const double tau = plan.plan_duration_s * plan.warp(t_s / plan.duration_s);
  BodyCommand c;
  c.pelvis_m = plan.pelvis.at(tau);
  for (int i = 0; i < 2; ++i) {
    c.pelvis_m(i) += plan.sway_amplitude_m(i) *
                     std::sin(2.0 * std::numbers::pi * plan.sway_frequency_hz(i) * t_s + plan.sway_phase_rad(i));
  }
  c.pelvis_pitch_rad = plan.pelvis_pitch.at(tau).x();
  c.pelvis_yaw_rad = plan.pelvis_yaw.at(tau).x();
  c.spine_flexion_rad = plan.spine_flexion.at(tau).x();
  c.spine_lateral_rad = plan.spine_lateral.at(tau).x();
  c.spine_axial_rad = plan.spine_axial.at(tau).x();
  c.neck_flexion_rad = neck_flexion(plan.head_pitch.at(tau).x(), c.pelvis_pitch_rad + c.spine_flexion_rad);
  c.neck_axial_rad = neck_axial(plan.head_yaw.at(tau).x(), c.pelvis_yaw_rad + c.spine_axial_rad);
  c.r_wrist_m = plan.r_wrist.at(tau);
  c.r_pronation_rad = plan.r_pronation.at(tau).x();
  c.l_pronation_rad = plan.l_pronation.at(tau).x();
  c.r_swivel_rad = plan.r_swivel.at(tau).x();
  c.l_swivel_rad = plan.l_swivel.at(tau).x();
  c.r_ankle_m = plan.r_ankle_m;
  c.l_ankle_m = plan.l_ankle_m;
  c.r_foot_yaw_rad = plan.r_foot_yaw_rad;
  c.l_foot_yaw_rad = plan.l_foot_yaw_rad;
  if (plan.l_wrist_in_trunk) {
    Eigen::Matrix3d r_t8;
    Eigen::Vector3d p_t8;
    trunk_frame(s, c, r_t8, p_t8);
    c.l_wrist_m = p_t8 + r_t8 * plan.l_wrist.at(tau);
  } else {
    c.l_wrist_m = plan.l_wrist.at(tau);
  }
  return c;
}

}  // namespace prescient::generate
