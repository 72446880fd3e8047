// wbc/safety.cpp: the safety supervisor's state machine.
#include "prescient/wbc/safety.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace prescient::wbc {

namespace {
double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}
}  // namespace

const char* to_string(SafetyState state) {
  switch (state) {
    case SafetyState::kWaiting: return "waiting";
    case SafetyState::kEngaging: return "engaging";
    case SafetyState::kTracking: return "tracking";
    case SafetyState::kHolding: return "holding";
    case SafetyState::kReturning: return "returning";
    case SafetyState::kSafe: return "safe";
  }
  return "unknown";
}

SafetySupervisor::SafetySupervisor(SafetyConfig config) : config_(std::move(config)) {
  const auto n = config_.safe.size();
  if (n == 0 || config_.lower.size() != n || config_.upper.size() != n)
    throw std::invalid_argument("safety: bounds and safe posture must have the same, non-zero size");
  if (!config_.lower.allFinite() || !config_.upper.allFinite() || !config_.safe.allFinite())
    throw std::invalid_argument("safety: bounds and safe posture must be finite");
  if ((config_.lower.array() > config_.upper.array()).any())
    throw std::invalid_argument("safety: a lower bound is above its upper bound");
  if ((config_.safe.array() < config_.lower.array()).any() || (config_.safe.array() > config_.upper.array()).any())
    throw std::invalid_argument("safety: the safe posture lies outside the bounds");
  if (!(config_.engage_s > 0.0) || !(config_.return_s > 0.0) || !(config_.hold_after_s > 0.0) ||
      !(config_.return_after_s >= config_.hold_after_s))
    throw std::invalid_argument("safety: ramps must be > 0 s and return_after_s >= hold_after_s > 0");
  if (config_.max_rate.size() != 0 && (config_.max_rate.size() != n || !(config_.max_rate.array() > 0.0).all() ||
                                       !config_.max_rate.allFinite()))
    throw std::invalid_argument("safety: max_rate must be empty or hold one finite rate > 0 per signal");
  output_ = config_.safe;
  ramp_from_ = config_.safe;
  target_ = config_.safe;
  previous_ = config_.safe;
}

void SafetySupervisor::start_ramp(SafetyState to, double now_s) {
  ramp_from_ = output_;
  ramp_start_s_ = now_s;
  state_ = to;
  if (to == SafetyState::kEngaging) ++counters_.engagements;
  if (to == SafetyState::kReturning) ++counters_.returns;
  if (to == SafetyState::kHolding) ++counters_.holds;
}

SafetyState SafetySupervisor::step(double now_s, bool commands_alive, double since_last_command_s,
                                   const Eigen::VectorXd& desired, Eigen::Ref<Eigen::VectorXd> out) {
  bool usable = commands_alive && desired.size() == output_.size();
  if (usable && !desired.allFinite()) {
    ++counters_.non_finite;
    usable = false;
  }
  if (usable) {
    target_ = desired.cwiseMax(config_.lower).cwiseMin(config_.upper);
    if (target_ != desired) ++counters_.clamped;
  }
  switch (state_) {
    case SafetyState::kWaiting:
    case SafetyState::kSafe:
      if (usable) start_ramp(SafetyState::kEngaging, now_s);
      break;
    case SafetyState::kHolding:
    case SafetyState::kReturning:
      if (usable) start_ramp(SafetyState::kEngaging, now_s);
      break;
    case SafetyState::kEngaging:
    case SafetyState::kTracking:
      if (!usable) start_ramp(SafetyState::kHolding, now_s);
      break;
  }
  if (state_ == SafetyState::kHolding && !usable && since_last_command_s >= config_.return_after_s)
    start_ramp(SafetyState::kReturning, now_s);

  switch (state_) {
    case SafetyState::kWaiting:
    case SafetyState::kSafe:
      output_ = config_.safe;
      break;
    case SafetyState::kEngaging: {
      const double w = smoothstep((now_s - ramp_start_s_) / config_.engage_s);
      output_ = ramp_from_ + w * (target_ - ramp_from_);
      if (w >= 1.0) state_ = SafetyState::kTracking;
      break;
    }
    case SafetyState::kTracking:
      output_ = target_;
      break;
    case SafetyState::kHolding:
      break;  // output_ stays
    case SafetyState::kReturning: {
      const double w = smoothstep((now_s - ramp_start_s_) / config_.return_s);
      output_ = ramp_from_ + w * (config_.safe - ramp_from_);
      if (w >= 1.0) state_ = SafetyState::kSafe;
      break;
    }
  }
  if (config_.max_rate.size() != 0 && have_previous_) {
    const double dt = std::clamp(now_s - previous_s_, 0.0, 0.1);
    bool limited = false;
    for (Eigen::Index c = 0; c < output_.size(); ++c) {
      const double step = config_.max_rate(c) * dt;
      const double d = output_(c) - previous_(c);
      if (d > step || d < -step) {
        output_(c) = previous_(c) + std::clamp(d, -step, step);
        limited = true;
      }
    }
    if (limited) ++counters_.rate_limited;
  }
  previous_ = output_;
  previous_s_ = now_s;
  have_previous_ = true;
  out = output_;
  return state_;
}

}  // namespace prescient::wbc
