// compensate/compensator.hpp: the prescient engine — from delayed command packets to the reference the robot
// executes now, so that the operator, seeing the robot through the backward delay, sees it in sync (§III,
// Supplementary IV-F, IV-G: S8, S23–S29).
//
//            packets (late, reordered, duplicated, lost)             robot clock t
//                 |                                                      |
//   +-------------v------------------------------------------------------v-----------+
//   | step():  S8 tau_f = t - stamp   -> DelayEstimate (running median, outliers out) |
//   |          reorder by stamp, drop duplicates, flag stamps from the future        |
//   |          onset (hand speed) -> recognise task + alpha (S17, S18 + continuous)  |
//   |          condition on every via-point at its true phase (S20-S23)              |
//   |          anticipate: posterior mean at t + tau_b - t0 (S26), future samples    |
//   |          blend delayed -> predicted (S27, S28) / fallback (S29) when diverging |
//   +--------------------------------------------------------------------------------+
//                 |  reference (N), future buffer (H x N), mode, task, alpha, tau_f, phase
//
// A Compensator is const after construction (the task library and the configuration); everything a run
// changes lives in CompensatorState, preallocated by make_state(): step() allocates nothing.
// Deadline: step() is meant to run inside a 100 Hz control tick; its cost is O(new packets * N * K^2) plus, once
// per motion and every refine period, a speed re-estimate (docs/speed.md has the measured figures).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::compensate {

// the largest number of signals in a command packet
inline constexpr int kMaxSignals = 64;

// one command as the operator sent it
struct CommandPacket {
  double stamp_s = 0.0;                       // operator clock when the command was captured
  std::uint64_t sequence = 0;                 // increasing per command
  int n_signals = 0;
  std::array<double, kMaxSignals> reference{};  // retargeted reference, in the library's signal order
};

// the blend from delayed to predicted references (S27, S28)
enum class BlendMode {
  kPaper,    // S28 literally: i advances by one per tick up to Delta y (mm, or deg x 0.1): 20 cm take 2 s
  kBounded,  // the same sigmoid over min(Delta y ticks, blend_max_s): never longer than blend_max_s
};

// the fixed configuration of a compensator
struct CompensatorConfig {
  double tick_s = 0.01;                 // controller period
  double backward_delay_s = 0.0;        // tau_b,D: deterministic robot-to-operator delay
  double jitter_buffer_s = 0.0;         // d: the operator's fixed jitter buffer; tau_b = tau_b,D + d
  double clock_offset_s = 0.0;          // operator clock - robot clock (0 with synchronised clocks)
  double recognition_window_s = 0.8;    // motion observed after onset before recognising (from the back-dated
                                        // onset of the displacement rule, which adds the motion's slow start:
                                        // 0.8 s chosen by leave-one-out on the generated train split, where 0.5
                                        // recognised 7 of 54 motions wrongly at first, 0.8 2)
  double early_recognition_s = 0.1;     // recognise already after this much motion when the recognition is
                                        // confident (margin to the runner-up >= early_confidence; always true
                                        // with a one-task library)
  double early_confidence = 0.5;
  double refine_period_s = 0.25;        // period of the speed re-estimate while a motion is compensated
  double refine_range = 0.25;           // relative range of each re-estimate around the current alpha
  double divergence_margin_m = 0.05;    // fallback when a hand leaves the learned band: |y - mean| >
  double divergence_sigmas = 2.0;       //   divergence_sigmas * sigma + divergence_margin_m (S29; the paper: 1 sigma)
  double divergence_time_s = 0.2;       // ... for this long without interruption
  double divergence_phase_window = 0.1; // ... at every phase within this of the estimated one (a speed error alone
                                        // must not look like a divergence)
  double rest_speed = 0.05;             // hand speed [m/s] below which the operator is at rest
  double rest_time_s = 0.3;             // rest this long after phase 1 ends the motion
  double motion_end_rest_s = 2.0;       // rest this long ends it before phase 1 too (0: only after phase 1)
  double max_future_s = 0.05;           // a stamp later than the robot clock by more than this is a clock error
  double max_delay_s = 30.0;            // packets older than this are dropped as absurd
  int delay_window = 64;                // packets in the running median of tau_f
  int future_samples = 50;              // samples of the future buffer (S26), one per tick
  int capacity = 6000;                  // observations kept per motion (60 s at 100 Hz)
  BlendMode blend = BlendMode::kBounded;
  double blend_max_s = 0.3;             // bound of BlendMode::kBounded
  bool anchor_to_observation = true;    // predicted = y_d + mean(target) - mean(phase of y_d): the posterior's
                                        // predicted change added to the newest observation (beyond the paper;
                                        // false: the posterior mean itself, S26)
  double obs_noise_scale = 9.0;         // conditioning noise variance, times the model's (trust the prior more
                                        // than eval prediction does: the phase of early observations is uncertain)
  double recognition_period_s = 0.05;   // while recognising, attempts are this far apart (each costs ~ms)
  bool rerecognise_after_fallback = true;  // after a fallback (S29), once its blend ended and while the operator
                                        // still moves, recognise the motion again (every recognition_period_s);
                                        // a task that did not diverge in this motion starts a new transition
                                        // (beyond the paper: its fallback stays delayed until the next rest)
  // recognition and speed search; the speed search scores every third observation of the hands
  promp::RecognitionOptions recognition = [] {
    promp::RecognitionOptions r;
    r.alpha_stride = 3;
    return r;
  }();

  double backward_total_s() const { return backward_delay_s + jitter_buffer_s; }
};

// what the compensator is doing
enum class Mode {
  kDelayed,      // no motion in progress: the delayed command
  kRecognising,  // a motion started: observing it, still the delayed command
  kTransition,   // blending from the delayed command to the prediction (S27)
  kCompensated,  // the prediction, anticipating tau_f + tau_b (S26)
  kFallback,     // the operator left the learned band: blending back to the delayed command (S29)
};
const char* mode_name(Mode mode);

// counters of what arrived
struct PacketStats {
  std::uint64_t received = 0, accepted = 0, duplicates = 0, malformed = 0, from_future = 0, too_old = 0,
                reordered = 0, overflow = 0;
};

// the running state of one compensator (make_state)
struct CompensatorState {
  // packets and delay
  double tau_b_s = 0.0;               // the backward delay anticipated (S26): config's tau_b,D + d at make_state,
                                      // then what set_backward_delay last took (the link's own figure)
  std::vector<double> delay_ring;     // (delay_window) last tau_f values
  std::vector<double> delay_scratch;  // (delay_window)
  int delay_count = 0, delay_next = 0;
  double tau_f_s = 0.0;               // robust running estimate (median)
  double last_tau_f_s = 0.0;          // tau_f of the newest packet (S8)
  std::vector<std::uint64_t> seen;    // (4096) recent sequence numbers, for duplicates
  PacketStats stats;
  bool have_command = false;
  CommandPacket newest;               // the newest command by stamp (the delayed reference)
  // the observations of the current motion, sorted by stamp
  int n_obs = 0;
  Eigen::VectorXd obs_stamp_s;        // (capacity)
  Eigen::VectorXd obs_t_rel_s;        // (capacity) stamp - t0, filled before recognising
  Eigen::MatrixXd obs_values;         // (capacity x N)
  // the motion
  Mode mode = Mode::kDelayed;
  double onset_stamp_s = 0.0;         // operator time of the motion's onset
  double t0_s = 0.0;                  // operator time of phase 0
  int task = -1;
  double alpha = 1.0;
  double phase = 0.0;                 // phase of the reference sent (monotone within a motion)
  double next_refine_s = 0.0;
  double next_recognition_s = 0.0;
  double rest_since_s = -1.0;
  double onset_from_s = -1e300;       // operator time the last motion ended: the onset's reference is not older
  double diverging_since_s = -1.0;
  promp::TaskPosterior posterior;     // of the current task
  promp::RecognitionWorkspace workspace;
  promp::Recognition recognition;
  // blending
  Eigen::VectorXd blend_ticks;        // (N) duration of each signal's blend, in ticks
  int blend_tick = 0;
  Eigen::VectorXd last_prediction;    // (N) Y_p of S29
  Eigen::VectorXd reference;          // (N) what step() returned last
  Eigen::VectorXd anchor;             // (N) posterior mean at the newest observation's phase
  std::vector<char> diverged;         // (n_tasks) tasks that fell back in the current motion
  std::uint64_t fallbacks = 0, motions = 0, rerecognitions = 0;
  std::uint64_t rejected_starts = 0;  // recognitions not taken up: the operator already outside the task's band
};

// what one tick returns
struct TickOutput {
  Eigen::VectorXd reference;   // (N) for the controller
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> future;  // (future_samples x N) S26:
                               // the references of the next ticks, for when packets are lost or late
  Eigen::VectorXd delayed;     // (N) the newest received command (y_d)
  Eigen::VectorXd predicted;   // (N) the anticipated prediction (y_p), the delayed command before recognition
  Mode mode = Mode::kDelayed;
  int task = -1;
  double alpha = 1.0;
  double tau_f_s = 0.0;        // robust forward delay estimate
  double phase = 0.0;
  bool valid = false;          // false until a first command arrived (reference then holds the initial value)
};

// the engine: a task library and a configuration, both fixed
class Compensator {
 public:
  // throws core::InputError when the library has no hand (right_hand_x/y/z or left_hand_x/y/z: the onset, the
  // speed search and the fallback watch them) or an invalid signal layout, std::invalid_argument on a bad config
  Compensator(const promp::TaskLibrary& library, CompensatorConfig config);

  const promp::TaskLibrary& library() const { return library_; }
  // what each signal of a command packet is (the library's layout)
  const core::SignalLayout& layout() const { return layout_; }
  const CompensatorConfig& config() const { return config_; }
  int n_signals() const { return n_signals_; }

  // a state sized for this compensator; initial: the reference the robot holds before any command (N)
  CompensatorState make_state(const Eigen::VectorXd& initial) const;
  // an output sized for this compensator
  TickOutput make_output() const;

  // the backward delay tau_b = tau_b,D + d to anticipate from now on, as the operator's link reports measure it
  // (Appendix III-C); false, and the old value kept, when it is not finite, negative or over max_delay_s
  bool set_backward_delay(CompensatorState& state, double tau_b_s) const;
  // one tick at robot clock robot_time_s with the packets that arrived since the last tick (any order)
  void step(CompensatorState& state, std::span<const CommandPacket> arrived, double robot_time_s,
            TickOutput& out) const;

 private:
  void receive(CompensatorState& s, const CommandPacket& p, double operator_now_s) const;
  void update_motion(CompensatorState& s, double operator_now_s) const;
  void recognise_and_condition(CompensatorState& s) const;
  void start_transition(CompensatorState& s, double operator_now_s) const;
  void start_blend_back(CompensatorState& s) const;  // S29's blend to the delayed command (kFallback)
  double target_phase(const CompensatorState& s, double operator_time_s) const;
  void predict_at(const CompensatorState& s, double phase, Eigen::Ref<Eigen::VectorXd> out,
                  Eigen::Ref<Eigen::VectorXd> phi) const;
  bool diverging(CompensatorState& s) const;

  promp::TaskLibrary library_;
  core::SignalLayout layout_;         // the library's signals
  CompensatorConfig config_;
  int n_signals_ = 0;
  Eigen::VectorXd blend_scale_;       // (N) Delta y units per signal unit: 1000 for m (mm), 1800/pi for rad
};

// the sigmoid weight of S28 after i of n ticks
double blend_weight(double i, double n);

}  // namespace prescient::compensate
