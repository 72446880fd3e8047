// wbc/safety.hpp: the robot's safety supervisor — what reference the controller gets, whatever the link does.
//
//   waiting --(commands flow)--> engaging --(ramp done)--> tracking
//      ^                            |   ^                     |
//      |            (no command for hold_after_s)             |
//     safe <--(ramp done)-- returning <--(return_after_s)-- holding <--+
//   and from holding / returning / safe, commands flowing again -> engaging (from where the reference is)
//
// Every change of who drives the robot (operator or predictor -> hold -> safe posture -> operator) is a ramp from
// the reference the robot had (a smoothstep in time), so the first frame and every resumption are jump-free. A
// desired reference that is not finite is refused (the previous output stays); a finite one is clamped into
// per-signal bounds (the robot's workspace and joint limits), and both are counted. Every output then changes at
// most max_rate x dt per tick (a slew-rate limit, all signals at once): a reference that jumps, e.g. the blend
// into a prediction 1.5 s ahead, reaches the robot as a motion it can follow while balancing.
#pragma once

#include <cstdint>

#include <Eigen/Core>


namespace prescient::wbc {

// the safety supervisor's state (sent with every state packet by the robot process)
enum class SafetyState : std::uint8_t {
  kWaiting = 0,    // no command yet: holding the home posture
  kEngaging = 1,   // ramping from where the robot is to the commanded reference
  kTracking = 2,   // executing the (compensated or delayed) reference
  kHolding = 3,    // commands stopped for longer than hold_after_s: holding the last safe reference
  kReturning = 4,  // commands stopped for longer than return_after_s: ramping slowly to the safe posture
  kSafe = 5,       // at the safe posture, waiting for commands (then kEngaging again)
};
inline constexpr int kSafetyStateCount = 6;
const char* to_string(SafetyState state);

struct SafetyConfig {
  double engage_s = 1.5;       // ramp from the current reference to the commanded one
  double hold_after_s = 0.25;  // no new command for this long: hold the last reference
  double return_after_s = 3.0; // ... for this long: return to the safe posture
  double return_s = 4.0;       // the slow ramp to the safe posture
  Eigen::VectorXd lower, upper;  // (N) bounds of every signal
  Eigen::VectorXd safe;          // (N) the safe posture (the robot's home), inside the bounds
  Eigen::VectorXd max_rate;      // (N) the fastest each signal's output may change [unit/s]; empty: no limit
};

struct SafetyCounters {
  std::uint64_t non_finite = 0;   // desired references refused
  std::uint64_t clamped = 0;      // ticks with at least one signal clamped into its bounds
  std::uint64_t engagements = 0;  // ramps to the commanded reference
  std::uint64_t holds = 0;        // times the commands stopped
  std::uint64_t returns = 0;      // times the robot went back towards the safe posture
  std::uint64_t rate_limited = 0; // ticks with at least one signal held to its max_rate
};

class SafetySupervisor {
 public:
  // throws std::invalid_argument when the sizes differ, a bound is not finite, lower > upper or safe lies outside
  explicit SafetySupervisor(SafetyConfig config);
  // one control tick at now_s. commands_alive: a command arrived within hold_after_s (the caller knows the arrival
  // times); desired: the reference the operator side wants now (compensated or delayed), read only when alive.
  // [out] out (N): the reference to execute, always finite and inside the bounds. Allocates nothing.
  SafetyState step(double now_s, bool commands_alive, double since_last_command_s, const Eigen::VectorXd& desired,
                   Eigen::Ref<Eigen::VectorXd> out);
  SafetyState state() const { return state_; }
  const SafetyCounters& counters() const { return counters_; }
  const SafetyConfig& config() const { return config_; }

 private:
  void start_ramp(SafetyState to, double now_s);
  SafetyConfig config_;
  SafetyState state_ = SafetyState::kWaiting;
  Eigen::VectorXd output_, ramp_from_, target_;  // (N)
  double ramp_start_s_ = 0.0;
  Eigen::VectorXd previous_;  // (N) the last output
  double previous_s_ = 0.0;
  bool have_previous_ = false;
  SafetyCounters counters_;
};

}  // namespace prescient::wbc
