// wbc/tick.hpp: the robot's 100 Hz tick — the one function that the robot process (`prescient robot`), `prescient
// sim` and the offline evaluation on the robot (`eval compensation --on-robot`) all run:
//
//   desired (N), delayed (N)
//     -> reference: the balance signals from the delayed command (unless anticipate_balance)
//     -> SafetySupervisor: engage / hold / return ramps, non-finite refused, clamped into the layout's bounds,
//        slew-limited at the layout's rates
//     -> mapping: the layout's signals -> ControlReference (joints without a signal at home; no rate fed forward)
//     -> WholeBodyController: the QP of eq. S1
//     -> plant: steps_per_tick x 1 ms of physics, the upper body's gravity compensation
//     -> probe: the robot's own value of every signal
//     -> health: CoM margin (every physics step), pelvis height, foot slide; a fall resets the robot to home
//
// RobotModel is const after construction: what the robot is and allows (the layout with each signal's bounds,
// rate cap, balance flag and joint, the safety configuration, the fall rule) — as MuJoCo's mjModel. RobotData is
// one run's state: the plant and the controller it drives, the supervisor, the health figures — as mjData. tick()
// allocates nothing, takes no lock and does no I/O (logs leave through the caller's queue).
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "prescient/core/signal_layout.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/safety.hpp"
#include "prescient/wbc/signal_probe.hpp"

namespace prescient::wbc {

// the fall rule (one for the live robot and the offline ones): the pelvis below this, or the CoM ground projection
// this far outside the support polygon
inline constexpr double kFallPelvisZ_m = 0.35;
inline constexpr double kFallComOutside_m = 0.02;

// the gravity compensation of iCub's low-level joint controllers, for the upper body: the MuJoCo position actuators
// are pure P (plus joint damping), under which the arms would sag by about 2 cm; this adds, on the torso, neck and
// arm joints, the bias force (gravity and Coriolis, qfrc_bias of the last step) as qfrc_applied. The legs get none:
// they carry the body through the floor contacts, which a fixed-base bias force would get wrong. (Tried and dropped
// on the legs: an integral term winds up against the closed chain of the two feet on the floor, the robot fell;
// a D term on the velocity error made the worst foot slide 27 mm instead of 2.7 mm.)
class UpperBodyGravityCompensation {
 public:
  explicit UpperBodyGravityCompensation(const mjModel& model);
  // [in,out] data: qfrc_applied of the upper-body dofs set from its qfrc_bias; call before each mj_step
  void apply(mjData& data) const;

 private:
  std::array<int, 20> dofs_{};  // the 20 upper-body joints' dof addresses
};

// which signals of a layout feed which controller reference: com_x, com_y, waist_z and the six hand signals are
// required; a posture signal that names a joint (sim::kJointNames) sets that joint's posture reference, the other
// joints stay at home. com_z is not a controller task (S1 has none).
struct ReferenceColumns {
  int com_x = -1, com_y = -1, waist_z = -1;
  std::array<int, 3> right_hand{-1, -1, -1};
  std::array<int, 3> left_hand{-1, -1, -1};
  std::array<int, sim::kJointCount> joint{};  // column of each joint, -1 when absent
};
// finds the columns; throws core::InputError naming the layout's source and the first missing signal
ReferenceColumns reference_columns(const core::SignalLayout& layout);
// the controller reference of one row (values) and its rate of change (rates, the same columns), joints without a
// column at home_rad
void reference_from_row(const ReferenceColumns& columns, const Eigen::Ref<const Eigen::RowVectorXd>& values,
                        const Eigen::Ref<const Eigen::RowVectorXd>& rates, const sim::JointVector& home_rad,
                        ControlReference& out);

// a layout with the robot's properties filled in, once for every component (RobotModel, the probe, the packets):
//   bounds   the CoM ground projection inside the support polygon shrunk by the controller's margin, CoM height
//            0.2-1 m, the waist from the fall line (kFallPelvisZ_m) to 5 cm above home, the hands in a box around the
//            robot (x -0.3..0.7, y -0.7..0.7, z 0..1.3 m, world frame of the home pose; the robot is 1.04 m tall),
//            the joints within their limits
//   rate     the fastest the reference may change (the SafetySupervisor's slew limit): the controller's own caps
//            (hands, CoM ground projection, waist: ControllerConfig) applied to the reference itself, so that every
//            task moves together, and 1.5 rad/s for the posture joints. Measured on two falls of the live robot
//            under compensated references (tests/data/ref_fall.csv and the demo's box_pick_low squat): with the
//            controller's caps alone it fell; with the references slew-limited it stands.
//   balance  the signals that carry the robot's balance: the CoM, the waist height and the leg joints. On our
//            simulated robot the predicted whole-body references of a misrecognised squat (a bottle reach taken for
//            box_pick_low) tipped it over its heels in the live demo although each signal stayed in range; by
//            default these follow the operator's delayed command (demonstrated, consistent, always balanceable)
//            and the hands, arms, head and torso are anticipated (TickConfig::anticipate_balance). The torso is not
//            one of them: with it delayed the hands reached for predicted places from a delayed posture (`prescient
//            eval compensation --on-robot`, the 41 generated test motions: right hand after the transition 2.95 /
//            7.72 cm = 0.38 with the torso delayed, 2.38 / 7.72 = 0.31 anticipated, no fall); the waist
//            anticipated too made two of them fall
//   joint    the sim::kJointNames index of each posture signal
// The plant at home (the waist's bound is from there). Throws core::InputError naming the layout's source for a
// posture signal that is no joint of the robot.
core::SignalLayout robot_layout(const sim::Plant& plant, const WholeBodyController& controller,
                                core::SignalLayout layout);

struct TickConfig {
  bool anticipate_balance = false;  // the balance signals (CoM, waist, legs) from the prediction too; false: from
                                    // the delayed command (see RobotModel's comment on balance)
  double engage_s = 1.5, hold_after_s = 0.25, return_after_s = 3.0, return_s = 4.0;  // SafetyConfig
  bool gravity_compensation = true;  // UpperBodyGravityCompensation
};

// what the robot is and allows, for one signal layout
class RobotModel {
 public:
  // the references' signals as a layout (robot_layout fills in the robot's properties). Throws core::InputError
  // naming the layout's source when a signal the controller needs (com_x, com_y, waist_z, both hands) is missing
  // or a posture signal is no joint of the robot.
  // The plant is reset to home: the supervisor's safe posture is the signals measured there.
  RobotModel(sim::Plant& plant, const WholeBodyController& controller, core::SignalLayout layout,
             TickConfig config = {});

  const core::SignalLayout& layout() const { return layout_; }
  int n_signals() const { return layout_.size(); }
  const TickConfig& config() const { return config_; }
  const SafetyConfig& safety() const { return safety_; }
  const ReferenceColumns& columns() const { return columns_; }
  const SignalProbe& probe() const { return probe_; }
  const sim::JointVector& home() const { return home_; }
  const UpperBodyGravityCompensation& gravity() const { return gravity_; }
  const Eigen::RowVectorXd& zero_rates() const { return zero_rates_; }  // (N): no rate is fed forward
  int steps_per_tick() const { return steps_per_tick_; }
  double period_s() const { return period_s_; }

 private:
  core::SignalLayout layout_;
  TickConfig config_;
  ReferenceColumns columns_;
  SignalProbe probe_;
  SafetyConfig safety_;
  sim::JointVector home_;
  UpperBodyGravityCompensation gravity_;
  Eigen::RowVectorXd zero_rates_;
  int steps_per_tick_ = 10;
  double period_s_ = 0.01;
};

// one run's state: the plant and controller it drives (borrowed: they outlive it), the supervisor, the health
struct RobotData {
  // resets the plant and the controller to home and starts the supervisor waiting
  RobotData(const RobotModel& model, sim::Plant& plant, WholeBodyController& controller);

  sim::Plant& plant;
  WholeBodyController& controller;
  SafetySupervisor safety;
  SafetyCounters carried;              // the counters of the supervisors that falls replaced
  ControlReference target;             // the controller reference of the last tick
  Eigen::VectorXd desired;             // (N) scratch
  std::array<Eigen::Vector3d, 2> foot_start;  // sole positions since the start or the last fall (left, right)
  // health since the start
  std::uint64_t ticks = 0, falls = 0, controller_failures = 0, plant_unstable_steps = 0;
  double min_com_margin_m = 0.0, min_pelvis_z_m = 0.0, max_foot_slide_m = 0.0, max_foot_lift_m = 0.0;

  // the supervisor's counters over the whole run (falls included)
  SafetyCounters safety_counters() const;
};

struct TickInput {
  double now_s = 0.0;                  // the tick's time (any clock, monotone)
  bool commands_alive = false;         // a command arrived within hold_after_s
  double since_last_command_s = 1e9;
  const Eigen::VectorXd* desired = nullptr;  // (N) the reference wanted now (compensated, or the delayed command);
                                             // missing or of another size: no command (the supervisor holds)
  const Eigen::VectorXd* delayed = nullptr;  // (N) the newest command; nullptr: desired
  std::int64_t (*clock_ns)() = nullptr;      // when given, the tick stamps its stages with it (the robot process's
                                             // per-stage latency); the tick's result does not depend on it
};

struct TickOutput {
  Eigen::VectorXd reference;           // (N) what the controller was asked (after the supervisor)
  Eigen::VectorXd actual;              // (N) the robot's own value of every signal after the physics
  SafetyState safety = SafetyState::kWaiting;
  ControlStatus status = ControlStatus::kOk;
  double com_margin_m = 0.0;           // smallest CoM-in-polygon margin over the tick's physics steps
  double pelvis_z_m = 0.0;
  bool fell = false;                   // the robot fell in this tick: counted, and reset to home
  std::int64_t controller_end_ns = 0, physics_end_ns = 0;  // stage stamps (TickInput::clock_ns; 0 without)
};

// an output sized for a model
TickOutput make_tick_output(const RobotModel& model);

// one 100 Hz tick (the picture above); allocates nothing but when the robot falls (its reset)
void tick(const RobotModel& model, RobotData& data, const TickInput& in, TickOutput& out);

}  // namespace prescient::wbc
