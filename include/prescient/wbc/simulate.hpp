// wbc/simulate.hpp: playing a robot-reference trajectory through the whole-body controller and the MuJoCo plant.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/tick.hpp"

namespace prescient::wbc {

// how a reference is played: through the robot's own tick (wbc/tick.hpp), as the robot process plays the
// references it computes: the supervisor's engage ramp from home, its bounds and slew limits, no rate fed forward
struct SimulationOptions {
  double settle_s = 0.3;   // no command first: the supervisor holds home, the robot settles on its feet
  double hold_s = 0.5;     // after the last sample the reference holds it
  TickConfig tick;         // engage_s: the supervisor's ramp from home to the reference's first sample, which is
                           // held meanwhile (the lead-in); anticipate_balance: see delayed
  const core::Trajectory* delayed = nullptr;  // the delayed command beside the reference (same signals, any time
                           // stamps: resampled on the reference's grid): the balance signals follow it unless
                           // tick.anticipate_balance (the offline evaluation on the robot); nullptr: the reference
  double frame_rate_hz = 30.0;  // how often on_frame is called (simulated time, after the tick that reaches it)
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
  bool fell = false;              // the tick's fall rule (kFallPelvisZ_m, kFallComOutside_m); the robot is reset
  int falls = 0;                  //   to home and the reference goes on
  SafetyCounters safety;          // what the supervisor did (clamps, slew-limited ticks)
  int plant_unstable_steps = 0;   // physics steps MuJoCo flagged
  ControllerCounters counters;
  std::int64_t control_ticks = 0;
  double simulated_s = 0.0;
  double wall_s = 0.0;
};

// plays reference (any rate; resampled to the controller's 100 Hz) through the robot's tick on the plant. Resets both
// to the plant's home. [in,out] plant, controller. Throws core::InputError when a signal the controller needs is
// missing, a signal is no joint of the robot, or the reference is not finite (before anything is simulated).
SimulationReport simulate(const core::Trajectory& reference, sim::Plant& plant, WholeBodyController& controller,
                          const SimulationOptions& options = {});

}  // namespace prescient::wbc
