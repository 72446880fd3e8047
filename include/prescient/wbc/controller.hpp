// wbc/controller.hpp: the whole-body controller of the paper's eq. S1 (Supplementary I-B): one QP per 100 Hz tick.
//
// Variables: the 38 generalised velocities of the model in MuJoCo's dof order (the floating base's linear velocity
// in the world frame and angular velocity in the pelvis frame, then the 32 joints). Per tick, with e = reference -
// current and the feedback rate k = config.task_gain_per_s, every task asks for v* = v_ref + k e:
//   cost     Σ w_i |J_i q̇ - v*_i|² + Σ w_j (q̇_j - q̇*_j)² + ε |q̇|²
//            hands (w = 1), waist height (S1: 0.65; ours 1.3, see w_waist_height), head posture (neck, 1), torso posture (0.72), elbow and wrist
//            postures (shoulder yaw, elbow, the three wrist joints, 0.11) as S1; ours: the pelvis orientation (a
//            small weight, so the legs squat under an upright pelvis rather than tilt it)
//   equality the CoM ground projection's velocity (S1's CoM x position; ours: the y too, its reference clamped
//            into the support polygon shrunk by support_margin_m) and both sole frames' 6-D velocities (the feet
//            poses kept at their reset poses). The CoM y is an equality because we need it for balance: as a cost
//            term the hands (w = 1) reaching sideways pulled the CoM 9 cm out, to the polygon's edge, where the
//            position-controlled robot tipped over its foot's edge (box_place_container/1)
//   bounds   joint velocities within ±config.velocity_limit_rad_s and the joint limits over the next tick (the
//            knees' kept config.knee_min_flexion_rad away from straight, the legs' singularity)
//   rows     the ZMP inside the support polygon (the rectangle spanned by the two foot contact boxes), in its
//            quasi-static form: the CoM ground projection after the tick, c + dt J_c q̇. (The linear inverted
//            pendulum's p = c - (z_c/g) c̈ with c̈ from one 10 ms tick makes every CoM speed change of 1 cm/s a
//            6 cm ZMP jump: against the CoM equalities it made the QP infeasible at once.) With the CoM targets
//            clamped into the polygon shrunk by support_margin_m these rows are a guard that does not bind in the
//            shipped motions (none of the 48 binds); `prescient sim` measures the real ZMP, the centre of pressure
//            of both feet's contact forces, against the polygon.
// Kinematics (site, body and CoM Jacobians) come from MuJoCo on the controller's own mjData of the plant's model,
// holding the commanded configuration: the IK integrates its own commanded joints and floating base
// (q ← q ⊕ q̇ dt, mj_integratePos) and sends the joints to the position-controlled robot, as velocity-level IK on a
// position-controlled robot usually runs, so the measured state never feeds back into the QP and the feet
// constraints hold exactly in the model.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>

#include "prescient/sim/plant.hpp"
#include "prescient/wbc/qp.hpp"

namespace prescient::wbc {

// the fixed parameters of the controller
struct ControllerConfig {
  double period_s = 0.01;  // the control period: 100 Hz (paper, Supplementary I-B)
  // the weights of S1 (Supplementary I-B)
  double w_hands = 1.0;
  double w_waist_height = 1.3;  // S1's 0.65, doubled: see below
  double w_head = 1.0;
  double w_torso = 0.72;
  double w_arms = 0.11;
  // The waist at 0.65 let the hands (w = 1) drag the pelvis: a compensated pick predicted for a motion that was not
  // one (both hands 17 cm down and back up within 0.8 s while the waist reference, the delayed command, stayed up)
  // pulled the pelvis 7 cm down and up again in 0.6 s and the robot fell over its heels (a live quick demo,
  // tests/data/ref_hand_dip2.csv). At 1.3 it stands; the 41 generated motions' right-hand RMS is unchanged
  // (1.12 -> 1.10 cm with the hand acceleration cap), PutasideBox's 2.86 -> 3.05 cm (`prescient sim --all`)
  // ours (not in the paper's list): the pelvis orientation
  double w_waist_orientation = 0.1;
  double regularisation = 1e-4;  // ε, makes H positive definite (the C q̇ of S1 is zero)
  double task_gain_per_s = 20.0;  // k: share of a Cartesian task error corrected per second
  double max_hand_speed_m_s = 0.8;  // caps |v*| of the hands: a reference jump moves them at this speed (the
                                    // retargeted hands peak near 0.55 m/s; at 1.5 m/s a 10 cm step shakes the
                                    // robot enough to slide its feet by 4 mm)
  // caps the CoM x/y velocity targets (keeps the CoM equalities inside the joint speeds and the ZMP rows). Was 0.15:
  // the compensator's references of tests/data/ref_fall.csv (a deep squat, waist 0.47 m, torso pitch 0.58 rad,
  // the ankles at their 35 deg dorsiflexion limit, while the CoM x reference comes back from 0.057 to 0.009 m in
  // 0.4 s) made the CoM equality swing the whole body (the commanded pelvis 0.52 -> 0.38 m against a 0.47 m
  // reference): the robot rocked onto its toes, then fell over its heels. Measured on that file: it falls at 0.15,
  // 0.10 and 0.08 m/s and stands at 0.06 and 0.05; the 48 shipped motions are unchanged at 0.06 (no fall, the
  // worst foot slide 0.47 -> 0.51 mm, the same hand RMS)
  double max_com_speed_m_s = 0.06;
  double max_waist_speed_m_s = 0.3;
  double support_margin_m = 0.02;   // the support polygon shrunk by this much on every side
  // caps the change of the CoM x/y velocity targets [m/s²] (0: off): the ZMP rows are quasi-static, blind to the
  // body's accelerations (the linear inverted pendulum puts the ZMP (z_c/g) c̈ behind the CoM, 1 cm per 0.2 m/s² at
  // z_c = 0.5 m). The feedback is shaped to stop within the cap, |v| <= sqrt(2 a |e|), and the target slew-limited by
  // a dt per tick. Alone it does not keep ref_fall.csv standing (fell at 0.3, 0.5 and 1.0 with the 0.15 m/s cap);
  // with the 0.06 m/s cap it halves the rocking (worst foot slide 2.1 -> 1.7 mm there)
  double max_com_acceleration_m_s2 = 0.5;
  // caps the change of the hands' velocity targets [m/s²] the same way (0: off). A compensated reference whose
  // prediction is dropped (a misrecognised pick: both hands 17 cm down and back up in 0.8 s) dipped the body so fast
  // that the position-servoed legs fell behind and the robot tipped over its toes (tests/data/ref_hand_dip.csv, with
  // S1's waist weight: falls without the cap, stands at 1, 2 and 4 m/s²). With the waist at 1.3 the cap keeps the
  // feet from creeping: 220 s of the full demo's delayed references (its log's ref_* columns, `prescient sim
  // --no-feed-forward`) slide a foot 8.5 mm without it, 1.9 mm with it. It costs right-hand RMS on the shipped
  // motions (`prescient sim --all`): generated 1.09 -> 1.10 cm, PutasideBox 2.76 -> 3.05 cm
  double max_hand_acceleration_m_s2 = 4.0;
  double joint_limit_margin_rad = 0.005;
  // the knees stay bent at least this much (knee flexion is negative: the knees' upper bound becomes -this). A
  // stretched knee is the legs' singularity: there the pelvis height barely depends on the knee, so the IK drives
  // the knees at several rad/s for centimetres of waist. Reaching up (the hands' w = 1 against the waist's 0.65)
  // stretched both knees to their +4 deg limit: box_pick_table/2 hopped off the floor for 10 ms as the robot
  // stood up through the singularity, and with a 0.1 rad bound box_place_container/1 bent its knees from -0.1 to
  // -0.6 rad in 0.1 s when its waist reference went down and rocked 55 mrad onto its toes. 0.2 rad (11 deg,
  // home is 20 deg) shortens the leg by 1.7 mm: the pelvis still reaches 0.628 m, above every shipped waist
  // reference (at most 0.626 m).
  double knee_min_flexion_rad = 0.2;
  // joint speed limits [rad/s]: the legs from the iCub model (hip pitch 5.10, others 7.64); torso, neck and arms
  // have placeholder values there (50000), so ours: 3 rad/s
  sim::JointVector velocity_limit_rad_s = default_velocity_limits();
  QpOptions qp = default_qp_options();

  static sim::JointVector default_velocity_limits();
  // warm start on, a 2 ms time budget
  static QpOptions default_qp_options();
};

// one reference sample (robot frame = world frame, m and rad), and the rates of change of its values (feed-forward;
// zero holds the values)
struct ControlReference {
  Eigen::Vector2d com_xy_m = Eigen::Vector2d::Zero();     // CoM ground projection
  double waist_z_m = 0.0;                                 // height of the pelvis (root_link origin)
  Eigen::Vector3d right_hand_m = Eigen::Vector3d::Zero();  // palm sites
  Eigen::Vector3d left_hand_m = Eigen::Vector3d::Zero();
  sim::JointVector posture_rad = sim::JointVector::Zero();  // sim::kJointNames order; only the posture joints are read
  Eigen::Vector2d com_xy_m_s = Eigen::Vector2d::Zero();
  double waist_z_m_s = 0.0;
  Eigen::Vector3d right_hand_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d left_hand_m_s = Eigen::Vector3d::Zero();
  sim::JointVector posture_rad_s = sim::JointVector::Zero();

  // every value finite
  bool all_finite() const;
};

// how a tick ended
enum class ControlStatus : std::uint8_t {
  kOk,                 // solved: the command moved by the optimum q̇ · dt
  kRejectedNonFinite,  // the reference held NaN or inf: nothing changed, the last command stays
  kQpFailed,           // the QP did not end optimal (see counters().last_qp_status): the last command stays
  kNonFiniteSolution,  // the optimum or the integrated configuration was not finite: the last command stays
};

// the status as a word
const char* to_string(ControlStatus status);

// what the controller has done since its last reset
struct ControllerCounters {
  std::int64_t ticks = 0;
  std::int64_t ok = 0;
  std::int64_t rejected_references = 0;
  std::int64_t qp_failures = 0;
  std::int64_t non_finite_solutions = 0;
  QpStatus last_qp_failure = QpStatus::kOptimal;  // the status of the last failed solve
};

// an axis-aligned support rectangle in the world frame (the two feet are parallel to x at their reset poses)
struct SupportPolygon {
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_xy_m = Eigen::Vector2d::Zero();
  // signed distance of a ground point to the nearest edge: > 0 inside, < 0 outside
  double margin_m(const Eigen::Vector2d& point_xy_m) const;
};

// the controller: const configuration, its own MuJoCo data (the commanded state) and a preallocated QP.
// step() allocates nothing and never throws. Not copyable (owns an mjData), movable.
class WholeBodyController {
 public:
  // [in] model: the plant's model (must outlive the controller; needs the 32 joints, a free root joint on
  // `root_link`, the sites r_hand_site, l_hand_site, r_sole, l_sole and the geoms l_foot_contact, r_foot_contact).
  // Throws std::invalid_argument naming what is missing. The commanded state starts at the model's home keyframe.
  explicit WholeBodyController(const mjModel& model, ControllerConfig config = {});
  ~WholeBodyController();
  WholeBodyController(const WholeBodyController&) = delete;
  WholeBodyController& operator=(const WholeBodyController&) = delete;
  WholeBodyController(WholeBodyController&&) noexcept;
  WholeBodyController& operator=(WholeBodyController&&) noexcept;

  // restarts from a configuration (a plant's qpos, nq values): the feet targets, the support polygon and the pelvis
  // orientation target are taken there; clears the counters and the QP's warm start
  void reset(const mjData& plant_data);

  // one 100 Hz tick: builds and solves the QP for the reference, integrates q̇ over period_s. On anything but
  // kOk the commanded state and joint command stay as they were.
  ControlStatus step(const ControlReference& reference);

  // the joint position targets for the plant [rad], kJointNames order
  const sim::JointVector& joint_command_rad() const { return q_command_rad_; }
  // a reference that holds the commanded state where it is (hands, waist, CoM there, posture = commanded joints)
  ControlReference hold_reference() const;

  // the last QP built (problem: n = nv, m = rows) and its result (x valid when the last status was kOk)
  const QpProblem& problem() const { return problem_; }
  const QpResult& result() const { return result_; }
  const ControllerCounters& counters() const { return counters_; }
  const ControllerConfig& config() const { return config_; }
  const SupportPolygon& support_polygon() const { return support_; }

  // the commanded state's kinematics (MuJoCo, the controller's data)
  Eigen::Vector3d com_m() const;
  Eigen::Vector3d hand_m(sim::Side side) const;
  double waist_z_m() const;
  sim::Pose sole_pose(sim::Side side) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  ControllerConfig config_;
  QpProblem problem_;
  QpWorkspace workspace_;
  QpResult result_;
  ControllerCounters counters_;
  SupportPolygon support_;
  sim::JointVector q_command_rad_ = sim::JointVector::Zero();
};

}  // namespace prescient::wbc
