// eval/compensation.hpp: the delay experiments replayed offline (Table S2, Fig. 6, Fig. 7) — a motion sent as
// 100 Hz command packets through the link model, compensated tick by tick, compared with what the operator did.
//
// Errors (docs/compensation.md, "How the compensation is measured"): at operator time s the operator's command is y(s) and
// the operator sees the robot as it was tau_b earlier. Compensated error: y(s) - r_comp(s - tau_b), where r_comp is
// the compensator's reference; delayed error: y(s) - r_delayed(s - tau_b), the newest received command a robot
// without compensation executes. Shifting the compensated reference by tau_b is the paper's temporal realignment
// (Fig. 6 "overlay"). Ticks: every s of the motion (with transition), or only those whose robot tick came after the
// transition ended (after transition), for both errors alike.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "prescient/compensate/compensator.hpp"
#include "prescient/compensate/link_model.hpp"
#include "prescient/io/dataset.hpp"

namespace prescient::eval {

// the replay of one motion
struct ReplayOptions {
  compensate::CompensatorConfig config;     // backward delay etc.
  compensate::LinkModel link;
  double lead_s = 1.0;    // the operator holds the first pose this long before the motion (at least tau_b + 0.5)
  double tail_s = 1.5;    // and the last pose this long after
};

// what one replay wrote, per robot tick
struct ReplayLog {
  std::vector<std::string> signals, units;
  Eigen::VectorXd time_s;            // (n_ticks) robot clock (= operator clock); the motion starts at 0
  Eigen::MatrixXd ideal;             // (n_ticks x N) the non-delayed command y(t)
  Eigen::MatrixXd delayed;           // (n_ticks x N) the newest received command
  Eigen::MatrixXd compensated;       // (n_ticks x N) the compensator's reference
  std::vector<compensate::Mode> mode;
  Eigen::VectorXd tau_f_s;           // (n_ticks) running estimate
  std::vector<double> packet_delay_s;  // the forward delay of every delivered packet, in send order
  double motion_duration_s = 0.0;
  double backward_delay_s = 0.0;
  double compensated_from_s = -1.0;  // robot time the transition ended (-1: never)
  std::string task;                  // recognised
  double alpha = 1.0;
  double onset_s = -1.0;             // robot time the compensator first left kDelayed (-1: never)
  int fallback_ticks = 0;            // ticks in kFallback
  compensate::PacketStats stats;
};

// runs one motion (prediction signals sampled at any rate: it is resampled to the tick) through the link and
// the compensator
ReplayLog replay(const compensate::Compensator& compensator, const core::Trajectory& motion,
                 const ReplayOptions& options);

// the errors of one replay over the motion's ticks, per error signal (RMS), with or without the transition
struct ReplayErrors {
  std::vector<std::string> signals, units;
  std::vector<double> compensated, delayed;            // with the transition: every tick of the motion
  std::vector<double> compensated_after, delayed_after; // only after the transition (NaN when none is left)
  int ticks = 0, ticks_after = 0;
};
ReplayErrors replay_errors(const ReplayLog& log);

// the experiment: which round trips, which split
struct CompensationOptions {
  std::vector<double> round_trips_s = {1.5};   // mean round trips tau; tau_f,D = tau/2, sigma = 2/15 tau_f,D,
                                               // tau_b = tau_f,D (Fig. 7); Table S2 is tau = 1.5 (sigma 0.1)
  double table_jitter_std_s = 0.1;             // Table S2's sigma at 1.5 s (the paper's 100 ms)
  double rate_hz = 100.0;                      // motions resampled to the tick
  compensate::CompensatorConfig config;
  promp::TrainOptions train;
  std::uint64_t seed = 1;
  double lead_s = 1.0, tail_s = 1.5;
  // when set, called with every replay before its errors are taken: it may replace the log's compensated and
  // delayed references by what a robot did with them (runtime::robot_in_the_loop plays them through the whole-body
  // controller and the simulated robot), so that the errors are those of the robot the operator sees
  std::function<void(ReplayLog&)> on_robot;
};

// one record: a signal at a round trip, with or without the transition
struct CompensationRecord {
  std::string signal, unit;
  double round_trip_s = 0.0;
  bool with_transition = true;
  double compensated_error = 0.0, delayed_error = 0.0;  // mean over motions of the per-motion RMS
  double compensated_min = 0.0, compensated_max = 0.0, delayed_min = 0.0, delayed_max = 0.0;
  int n_motions = 0;                                     // motions with ticks in this category
};

// one replayed motion (diagnostics: `eval compensation --per-motion`)
struct MotionRecord {
  std::string task, id, recognised;
  double round_trip_s = 0.0, alpha = 1.0, duration_s = 0.0, onset_s = -1.0, compensated_from_s = -1.0;
  int fallback_ticks = 0;
  double right_all = 0.0, right_all_delayed = 0.0, right_after = 0.0, right_after_delayed = 0.0;  // [m]
};

struct CompensationReport {
  std::vector<CompensationRecord> records;
  std::vector<MotionRecord> motions;
  std::string split;
  std::vector<ReplayLog> example;   // one replay per round trip of the first test motion (for Fig. 6)
  int n_motions = 0;
};

CompensationReport evaluate_compensation(const std::vector<core::Motion>& train, const std::vector<core::Motion>& test,
                                         const CompensationOptions& options);
CompensationReport evaluate_compensation_loo(const std::vector<core::Motion>& motions,
                                             const CompensationOptions& options);

std::string format_table(const CompensationReport& report);
std::string format_motions(const CompensationReport& report);
std::string to_json(const CompensationReport& report);
// Fig. 7a (error vs round trip, right hand) and Fig. 6 (one motion: delays, trajectories, overlay)
void plot_compensation(const CompensationReport& report, const std::string& path);

// the log of one replay as a trajectory (t, ideal, delayed, compensated per signal, mode) for `prescient replay`
core::Trajectory to_trajectory(const ReplayLog& log);

}  // namespace prescient::eval
