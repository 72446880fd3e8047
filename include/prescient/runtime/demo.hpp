// runtime/demo.hpp: `prescient demo` — the whole system on loopback: three processes (operator, relay, robot) per
// session, held-out motions of the shipped data through a real UDP link with a 1.5 s mean round trip, with and
// without compensation, a fault run, and an offline-readable HTML report.
//
//   per dataset (generated Multiple tasks: train/ -> test/; PutasideBox: recordings retargeted, a fixed split):
//     library.json  <- promp::train(train motions)            test/<task>/<id>.csv <- the test motions (robot space)
//     offline       <- eval::evaluate_compensation (the same motions, the same delays: what the live run must match)
//     ideal         <- wbc::simulate of every test motion (no delay: the robot's own tracking error)
//     sessions      <- compensated, delayed: `prescient relay` + `prescient robot [--delayed]` + `prescient operator`
//                      (the operator's log: what it did next to what it saw, per played-out state)
//   fault session   <- compensated, relay with loss, jitter, an outage and forged packets
//   report.html     <- metrics table, Fig. 6 / Fig. 7 style plots, latency per stage, deadline misses, videos
//                      (the template and the plot scripts are shipped files: DemoConfig::data_dir/demo/)
//
// Metrics (docs/system.md, "How the demo measures"): at each state the operator's jitter buffer plays out (operator time s),
// the error is |y_op(s) - y_seen(s)|: the operator's own command now against the robot's measured signal as the
// state that arrived shows it. Per motion, the RMS over the motion's samples ("all") and over those whose state
// was sampled after the compensated run's transition ended ("after"; the same motion-time window for the delayed
// run); per dataset the mean over motions; the ratio compensated / delayed. The same on the reference block of
// the arrived states (what the robot was asked, the offline replay's quantity) is what is compared with
// `prescient eval compensation` on the same motions; the difference between the two is the robot's own tracking.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace prescient::runtime {

struct DemoConfig {
  std::string out_dir = "out/demo";
  std::string executable;              // the prescient binary that runs the three processes (default: this one)
  std::string data_dir;                // the shipped data (default: PRESCIENT_DATA_DIR)
  double round_trip_s = 1.5;           // tau_f,D + tau_b,D + d
  double jitter_buffer_s = 0.1;        // d of the operator's jitter buffer
  double forward_jitter_s = -1.0;      // sigma of tau_f; < 0: 2/15 tau_f,D (S6)
  int max_motions_per_task = 0;        // 0: every test motion
  int max_motions = 0;                 // at most this many test motions per dataset, after the above (0: all)
  std::vector<std::string> generated_motions;  // only these generated test motions ("task/id"; empty: all)
  bool generated = true, putaside = true, fault = true;
  std::vector<std::string> putaside_train = {"1", "2", "3", "4", "5"};  // recording ids (8-10 are never used)
  std::vector<std::string> putaside_test = {"6", "7"};
  std::uint64_t seed = 1;
  bool video = true;                   // the robot renders and streams its cameras, the operator records them
  std::uint16_t base_port = 47100;     // operator, relay operator side, relay robot side, robot: base .. base + 3
};

// what one session measured (from the operator's log), per error signal
struct SessionMetrics {
  std::vector<std::string> signals;      // "right_hand", "left_hand" (3-D norms), then single signals
  std::vector<double> all, after;        // mean over motions of the per-motion RMS [m or rad]; NaN: none
  std::vector<double> per_motion_after;  // right hand, per motion (NaN when the motion had no "after" window)
  std::vector<double> per_motion_all;
  std::vector<double> transition_end_s;  // per motion: motion time from which "after" counts (NaN: never)
  int motions = 0, motions_after = 0;
  std::uint64_t rows = 0;
};

// the errors of an operator log (operator_log.csv). transition_end_s: per motion, the motion time from which the
// "after" window counts; empty: take it from this log (the first played state of the motion whose robot mode was
// kCompensated). Throws core::InputError naming the file and line on a malformed log.
// seen_prefix: "seen_" (the robot's measured signals in the state, the default) or "ref_" (the reference the
// state says the robot was tracking: the quantity `prescient eval compensation` replays offline)
SessionMetrics session_metrics(const std::string& operator_log_csv, const std::vector<double>& transition_end_s = {},
                               const std::string& seen_prefix = "seen_");

// runs everything; progress lines go to progress (one per step and about every 10 s while a session runs).
// Returns the report's summary (also written as out_dir/report.json); the report is out_dir/report.html.
nlohmann::json run_demo(const DemoConfig& config, const std::function<void(const std::string&)>& progress);

}  // namespace prescient::runtime
