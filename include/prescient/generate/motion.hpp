// generate/motion.hpp: planning one human-like whole-body demonstration — minimum-jerk hand movements through
// task via-points, coordinated trunk lean, squat, CoM shift and head turn, trial-to-trial variability, speed and
// time warp — and evaluating it as a body command at any time.
//
// Whole-body coordination rules (the plan's "goal posture" for each movement):
//   - reach: the shoulders must come within 0.86 of the arm's length of the wrist goals; the trunk leans (45 % at
//     the hips, 55 % in the spine) up to 40 deg first, then the operator squats (pelvis down by 0.35 m at most)
//     while leaning up to 65 deg, in small steps until the goals are reachable;
//   - balance: the hips move back so that the CoM (de Leva shares) moves forward only 35 % as far as it would with
//     the pelvis kept above the ankles, and sideways 2-3 cm towards a one-handed or lateral target; the trunk bends
//     sideways towards one-handed (0.25 x lean) and lateral two-handed (0.4 x lean x sin azimuth) goals;
//   - the trunk turns towards the goal's azimuth (spine 30 %, pelvis 10 %); the head points the eyes at the goal in
//     the room (head rotation = 75 % of the gaze's elevation, 70 % of its azimuth, the eyes doing the rest), first
//     (3 % of the motion before the hand) and fast (14 % of the motion), and keeps looking there while the trunk,
//     moving with the hands, leans under it: the neck angles are the head's orientation less the trunk's;
//   - the free arm (the left in one-handed reaches) keeps its posture in the trunk's frame.
// Variability per demonstration (normal unless said): object goal 2 cm in x and y (1 cm in z), via-points 3 cm,
// rest hand positions 1 cm, lean and squat amplitudes 10 %, the head's share of the gaze 4 %; a "style" shared
// by all postures of a demonstration: elbow swivel and pronation 0.08 rad (plus 0.024 rad per posture), trunk turn
// 0.03 rad, pelvis turn 0.02 rad, lateral bend 0.02 rad, sideways shift 5 mm. Timing: the speed factor alpha is
// log-uniform in [0.8, 1.25] (duration = plan / alpha), the plan time is warped by a TimeWarp with a1, a2 uniform
// in [-0.03, 0.03] (the local speed varies by up to 6 %), the plan's length and every phase vary by 1.5 %, onsets
// by 0.02 s; a recording ends with a still moment of 10 % of the plan (recordings trimmed at rest). Postural sway:
// two slow sinusoids (0.15-0.45 Hz) of 2-4 mm on the pelvis.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "prescient/generate/min_jerk.hpp"
#include "prescient/generate/random.hpp"
#include "prescient/generate/skeleton.hpp"

namespace prescient::generate {

// the kinds of demonstration of the paper's datasets
enum class TaskKind {
  kReach,  // right hand to an object (bottle), grasp, bring it back near the body
  kPick,   // both hands to the sides of a box, lift it to the carrying pose
  kPlace,  // from the carrying pose, put the box down, release it and return to rest
};

// what one demonstration is asked to do (operator frame: x forward, y left, z up, origin between the ankles)
struct TrialSpec {
  std::string task;                    // the task label (its folder name)
  TaskKind kind = TaskKind::kReach;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();  // reach: right wrist at the grasp; pick/place: box centre
  double box_yaw_rad = 0.0;            // pick/place: heading of the box (the wrists hold its sides)
  std::vector<Eigen::Vector3d> via_m;  // reach: right-wrist via-points of an obstacle detour, in order
  double duration_s = 6.0;             // the task's mean demonstration duration (Table I / Appendix II)
};

// how much demonstrations differ (see the file comment)
struct Variability {
  double goal_std_m = 0.02;
  double via_std_m = 0.03;
  double rest_std_m = 0.01;
  double onset_std_s = 0.02;
  double duration_std = 0.015;
  double amplitude_std = 0.10;
  double head_gain_std = 0.04;
  double angle_std_rad = 0.08;
  double alpha_min = 0.8;
  double alpha_max = 1.25;
  double warp_max = 0.03;
  double sway_m = 0.003;
};

// a planned demonstration: tracks over plan time, then the mapping of recording time onto plan time
struct MotionPlan {
  Track pelvis;         // (x, y, z) [m]
  Track pelvis_pitch, pelvis_yaw, spine_flexion, spine_lateral, spine_axial;  // x [rad]
  Track head_pitch, head_yaw;  // x [rad], the head's orientation in the operator frame (the neck takes the rest)
  Track r_wrist;        // [m], operator frame
  Track l_wrist;        // [m], operator frame, or T8's frame when l_wrist_in_trunk
  bool l_wrist_in_trunk = false;
  Track r_pronation, l_pronation, r_swivel, l_swivel;  // x [rad]
  Eigen::Vector3d r_ankle_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d l_ankle_m = Eigen::Vector3d::Zero();
  double r_foot_yaw_rad = 0.0;
  double l_foot_yaw_rad = 0.0;
  BodyCommand calibration;       // the session's calibration pose (the rest pose without this demonstration's
                                 // variability): retargeting's "0" of S2
  double plan_duration_s = 0.0;  // the span of plan time
  double alpha = 1.0;            // speed factor: duration_s = plan_duration_s / alpha
  double duration_s = 0.0;       // of the recording
  TimeWarp warp;
  Eigen::Vector2d sway_amplitude_m = Eigen::Vector2d::Zero();  // pelvis x, y
  Eigen::Vector2d sway_frequency_hz = Eigen::Vector2d::Zero();
  Eigen::Vector2d sway_phase_rad = Eigen::Vector2d::Zero();
};

// plans one demonstration of a trial, drawing its variability from rng
MotionPlan plan_motion(const Skeleton& skeleton, const TrialSpec& trial, const Variability& variability, Random& rng);

// the body command at recording time t in [0, plan.duration_s]
BodyCommand command_at(const Skeleton& skeleton, const MotionPlan& plan, double t_s);

}  // namespace prescient::generate
