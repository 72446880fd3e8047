// wbc/simulate.hpp: playing a robot-reference trajectory through the whole-body controller and the MuJoCo plant.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"

namespace prescient::wbc {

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

// which columns of a reference trajectory feed which controller reference. Two layouts are read, by column name:
// `prescient retarget`'s (com_x, com_y, com_z, waist_z, right_hand_x/y/z, left_hand_x/y/z, then the posture joints)
// and the paper's robot layout as io::load_dataset names it (waist_z, right_hand_*, left_hand_*, com_x/y/z, the
// 32 joints). com_x, com_y, waist_z and the six hand columns are required; a joint column (a sim::kJointNames name)
// sets that joint's posture reference, the others stay at home. com_z is not a controller task (S1 has none).
struct ReferenceColumns {
  int com_x = -1, com_y = -1, waist_z = -1;
  std::array<int, 3> right_hand{-1, -1, -1};
  std::array<int, 3> left_hand{-1, -1, -1};
  std::array<int, sim::kJointCount> joint{};  // column of each joint, -1 when absent
};

// finds the columns; throws core::InputError naming the trajectory's source and the missing column
ReferenceColumns reference_columns(const core::Trajectory& reference);

// the controller reference of one row (values) and its rate of change (rates, the same columns), joints without a
// column at home_rad
void reference_from_row(const ReferenceColumns& columns, const Eigen::Ref<const Eigen::RowVectorXd>& values,
                        const Eigen::Ref<const Eigen::RowVectorXd>& rates, const sim::JointVector& home_rad,
                        ControlReference& out);

// how a reference is played
struct SimulationOptions {
  double settle_s = 0.3;   // the controller holds home first, the robot settles on its feet
  double lead_in_s = 1.0;  // then the reference moves smoothly from home to the reference's first sample
  double hold_s = 0.5;     // after the last sample the reference holds it
  int rate_window_ticks = 1;  // the feed-forward rates: central differences over +-this many 10 ms ticks
  bool feed_forward = true;   // false: no rate is fed forward, as the live robot does (runtime::RobotNode: the
                              // stream it receives is a staircase)
  bool gravity_compensation = true;  // UpperBodyGravityCompensation on the plant
  double frame_rate_hz = 30.0;  // how often on_frame is called (simulated time)
  // called after every controller tick with its problem and result (e.g. to dump the QPs)
  std::function<void(const QpProblem&, const QpResult&, ControlStatus)> on_tick;
  // called at frame_rate_hz with the plant (e.g. to render the cameras)
  std::function<void(sim::Plant&)> on_frame;
  // called about once per simulated second: simulated time and total
  std::function<void(double, double)> on_progress;
};

// what happened
struct SimulationReport {
  core::Trajectory actual;    // at the reference's time stamps (resampled to 100 Hz): the reference's columns as the
                              // robot did them, the joints the reference lacks, then com_margin_m (CoM projection's
                              // distance inside the support polygon), l_foot_slide_m, r_foot_slide_m
  core::Trajectory reference;  // the reference as played (100 Hz, same time stamps)
  double right_hand_rms_m = 0.0;  // RMS of |robot hand - reference hand| over the reference's samples
  double left_hand_rms_m = 0.0;
  double right_hand_max_m = 0.0;
  double left_hand_max_m = 0.0;
  double min_com_margin_m = 0.0;  // smallest CoM-in-polygon margin over every physics step (< 0: outside)
  double min_cop_margin_m = 0.0;  // smallest margin of the measured ZMP (both feet's centre of pressure) over the
                                  // control ticks of the lead-in, the motion and the hold (0: on an edge)
  double max_foot_slide_m = 0.0;  // largest horizontal displacement of a sole frame since the start of the lead-in
  double max_foot_lift_m = 0.0;   // largest vertical one
  bool fell = false;              // the CoM left the polygon or the pelvis dropped below 0.35 m
  int plant_unstable_steps = 0;   // physics steps MuJoCo flagged
  ControllerCounters counters;
  std::int64_t control_ticks = 0;
  double simulated_s = 0.0;
  double wall_s = 0.0;
};

// plays reference (any rate; resampled to the controller's 100 Hz) through a controller on the plant. Resets both to
// the plant's home. [in,out] plant, controller. Throws core::InputError when columns are missing or the reference
// is not finite (before anything is simulated).
SimulationReport simulate(const core::Trajectory& reference, sim::Plant& plant, WholeBodyController& controller,
                          const SimulationOptions& options = {});

}  // namespace prescient::wbc
