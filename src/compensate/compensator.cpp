// compensate/compensator.cpp: the prescient engine's tick — packets, delay, recognition, anticipation, blending.
#include "prescient/compensate/compensator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace prescient::compensate {
namespace {

constexpr int kSeenSize = 4096;

// moves observation rows [from, from + count) to [0, count) in place (from > 0), without a temporary
void shift_rows_to_front(CompensatorState& s, int from, int count) {
  for (int i = 0; i < count; ++i) {
    s.obs_stamp_s(i) = s.obs_stamp_s(from + i);
    s.obs_t_rel_s(i) = s.obs_t_rel_s(from + i);
    s.obs_values.row(i) = s.obs_values.row(from + i);
  }
}

double median_of(std::vector<double>& scratch, const std::vector<double>& ring, int count) {
  std::copy(ring.begin(), ring.begin() + count, scratch.begin());
  auto mid = scratch.begin() + count / 2;
  std::nth_element(scratch.begin(), mid, scratch.begin() + count);
  return *mid;
}

}  // namespace

const char* mode_name(Mode mode) {
  switch (mode) {
    case Mode::kDelayed: return "delayed";
    case Mode::kRecognising: return "recognising";
    case Mode::kTransition: return "transition";
    case Mode::kCompensated: return "compensated";
    case Mode::kFallback: return "fallback";
  }
  return "?";
}

bool Compensator::set_backward_delay(CompensatorState& state, double tau_b_s) const {
  if (!std::isfinite(tau_b_s) || tau_b_s < 0.0 || tau_b_s > config_.max_delay_s) return false;
  state.tau_b_s = tau_b_s;
  return true;
}

double blend_weight(double i, double n) {
  // S28: beta = 1 / (1 + exp(-12 (i / Delta y - 1/2)))
  if (n <= 0.0) return 1.0;
  return 1.0 / (1.0 + std::exp(-12.0 * (i / n - 0.5)));
}

Compensator::Compensator(const promp::TaskLibrary& library, CompensatorConfig config)
    : library_(library), config_(std::move(config)) {
  if (library_.tasks.empty()) throw std::invalid_argument("compensator: empty task library");
  n_signals_ = library_.n_signals();
  if (n_signals_ > kMaxSignals) throw std::invalid_argument("compensator: more than 64 signals");
  if (!(config_.tick_s > 0.0) || config_.backward_delay_s < 0.0 || config_.jitter_buffer_s < 0.0 ||
      !std::isfinite(config_.backward_total_s()) || config_.backward_total_s() > config_.max_delay_s)
    throw std::invalid_argument("compensator: tick must be > 0 and the backward delay finite, >= 0 and < max_delay_s");
  if (config_.delay_window < 1 || config_.future_samples < 1 || config_.capacity < 16)
    throw std::invalid_argument("compensator: delay_window, future_samples >= 1 and capacity >= 16 required");
  layout_ = promp::signal_layout(library_);
  // the onset, the speed search and the divergence test (S29) all watch the hands: a library without one would
  // leave the compensator delayed forever
  layout_.require_a_hand("the compensator");
  blend_scale_.resize(n_signals_);
  for (int s = 0; s < n_signals_; ++s) {
    const std::string& u = layout_[s].unit;
    // S28: Delta y in mm for Cartesian signals, in deg x 10^-1 (tenths of a degree) for postures
    blend_scale_(s) = u == "rad" ? 1800.0 / 3.14159265358979323846 : u == "deg" ? 10.0 : 1000.0;
  }
  if (config_.recognition.alpha_columns.empty()) config_.recognition.alpha_columns = promp::default_alpha_columns(library_);
}

CompensatorState Compensator::make_state(const Eigen::VectorXd& initial) const {
  if (initial.size() != n_signals_) throw std::invalid_argument("compensator: initial reference has the wrong size");
  CompensatorState s;
  s.tau_b_s = config_.backward_total_s();
  s.delay_ring.assign(static_cast<std::size_t>(config_.delay_window), 0.0);
  s.delay_scratch.assign(static_cast<std::size_t>(config_.delay_window), 0.0);
  s.seen.assign(kSeenSize, 0);
  s.newest.n_signals = n_signals_;
  for (int i = 0; i < n_signals_; ++i) s.newest.reference[static_cast<std::size_t>(i)] = initial(i);
  s.obs_stamp_s.resize(config_.capacity);
  s.obs_t_rel_s.resize(config_.capacity);
  s.obs_values.resize(config_.capacity, n_signals_);
  std::size_t largest = 0;
  for (std::size_t k = 0; k < library_.tasks.size(); ++k)
    if (library_.tasks[k].promps.front().basis.n_basis > library_.tasks[largest].promps.front().basis.n_basis) largest = k;
  s.posterior = promp::make_task_posterior(library_.tasks[largest]);
  s.workspace = promp::make_workspace(library_);
  s.recognition.task_costs.resize(library_.tasks.size());
  s.blend_ticks = Eigen::VectorXd::Zero(n_signals_);
  s.diverged.assign(library_.tasks.size(), 0);
  s.last_prediction = initial;
  s.reference = initial;
  s.anchor = initial;
  return s;
}

TickOutput Compensator::make_output() const {
  TickOutput out;
  out.reference.resize(n_signals_);
  out.future.resize(config_.future_samples, n_signals_);
  out.delayed.resize(n_signals_);
  out.predicted.resize(n_signals_);
  return out;
}

void Compensator::receive(CompensatorState& s, const CommandPacket& p, double operator_now_s) const {
  ++s.stats.received;
  bool finite = std::isfinite(p.stamp_s) && p.n_signals == n_signals_;
  for (int i = 0; finite && i < n_signals_; ++i) finite = std::isfinite(p.reference[static_cast<std::size_t>(i)]);
  if (!finite) {
    ++s.stats.malformed;
    return;
  }
  std::uint64_t& slot = s.seen[static_cast<std::size_t>(p.sequence % kSeenSize)];
  if (slot == p.sequence + 1) {
    ++s.stats.duplicates;
    return;
  }
  double stamp = p.stamp_s;
  double tau_f = operator_now_s - stamp;  // S8
  if (tau_f > config_.max_delay_s) {
    ++s.stats.too_old;
    return;
  }
  slot = p.sequence + 1;
  ++s.stats.accepted;
  if (tau_f < -config_.max_future_s) {
    // a stamp from the future is a clock error: flagged, clamped to now - tau_f (so that it cannot pose as the
    // newest command for seconds), and kept out of the delay estimate
    ++s.stats.from_future;
    stamp = operator_now_s - s.tau_f_s;  // the best guess of when it was sent: now minus the estimated delay
    tau_f = s.tau_f_s;
  } else {
    s.last_tau_f_s = tau_f;
    s.delay_ring[static_cast<std::size_t>(s.delay_next)] = tau_f;
    s.delay_next = (s.delay_next + 1) % config_.delay_window;
    s.delay_count = std::min(s.delay_count + 1, config_.delay_window);
    s.tau_f_s = median_of(s.delay_scratch, s.delay_ring, s.delay_count);
  }
  if (!s.have_command || stamp >= s.newest.stamp_s) {
    s.newest = p;
    s.newest.stamp_s = stamp;
    s.have_command = true;
  } else {
    ++s.stats.reordered;
  }
  // keep the observation, sorted by stamp (a late packet goes to its place)
  if (s.n_obs == config_.capacity) {
    if (s.mode != Mode::kDelayed) {
      ++s.stats.overflow;
      return;
    }
    // no motion in progress: keep the recent half
    const int keep = config_.capacity / 2;
    const int drop = s.n_obs - keep;
    shift_rows_to_front(s, drop, keep);
    s.n_obs = keep;
  }
  int at = s.n_obs;
  while (at > 0 && s.obs_stamp_s(at - 1) > stamp) --at;
  for (int i = s.n_obs; i > at; --i) {
    s.obs_stamp_s(i) = s.obs_stamp_s(i - 1);
    s.obs_t_rel_s(i) = s.obs_t_rel_s(i - 1);
    s.obs_values.row(i) = s.obs_values.row(i - 1);
  }
  s.obs_stamp_s(at) = stamp;
  for (int c = 0; c < n_signals_; ++c) s.obs_values(at, c) = p.reference[static_cast<std::size_t>(c)];
  ++s.n_obs;
  // an active posterior takes the via-point at its true phase, whenever it arrives (S23)
  if ((s.mode == Mode::kTransition || s.mode == Mode::kCompensated) && stamp >= s.t0_s) {
    const promp::TaskModel& task = library_.tasks[static_cast<std::size_t>(s.task)];
    s.obs_t_rel_s(at) = stamp - s.t0_s;
    promp::Observation o;
    o.phase = promp::phase_of(task, s.alpha, stamp - s.t0_s);
    for (int c = 0; c < n_signals_; ++c) {
      o.value = s.obs_values(at, c);
      o.noise_var = config_.obs_noise_scale * task.promps[static_cast<std::size_t>(c)].obs_noise_var;
      promp::condition(task.promps[static_cast<std::size_t>(c)], s.posterior.signals[static_cast<std::size_t>(c)], o);
    }
  }
}

void Compensator::recognise_and_condition(CompensatorState& s) const {
  // times relative to phase 0: the onset minus the library's mean onset delay, then the recognised task's
  double mean_onset = 0.0;
  for (const promp::TaskModel& t : library_.tasks) mean_onset += t.onset_delay_s;
  mean_onset /= static_cast<double>(library_.tasks.size());
  int first = 0;
  while (first < s.n_obs && s.obs_stamp_s(first) < s.onset_stamp_s - mean_onset) ++first;
  if (first > 0) {  // drop what came before the motion
    const int n = s.n_obs - first;
    shift_rows_to_front(s, first, n);
    s.n_obs = n;
  }
  s.t0_s = s.onset_stamp_s - mean_onset;
  s.obs_t_rel_s.head(s.n_obs) = s.obs_stamp_s.head(s.n_obs).array() - s.t0_s;
  promp::recognise(library_, s.obs_t_rel_s, s.obs_values, s.n_obs, config_.recognition, s.workspace, s.recognition);
  s.task = s.recognition.task;
  s.alpha = s.recognition.alpha;
  const promp::TaskModel& task = library_.tasks[static_cast<std::size_t>(s.task)];
  s.t0_s = s.onset_stamp_s - task.onset_delay_s;
  s.obs_t_rel_s.head(s.n_obs) = s.obs_stamp_s.head(s.n_obs).array() - s.t0_s;
  promp::reset(task, s.posterior);
  promp::condition_rows(task, s.posterior, s.alpha, s.obs_t_rel_s, s.obs_values, 0, s.n_obs,
                          config_.obs_noise_scale);
}

double Compensator::target_phase(const CompensatorState& s, double operator_time_s) const {
  return promp::phase_of(library_.tasks[static_cast<std::size_t>(s.task)], s.alpha, operator_time_s - s.t0_s);
}

void Compensator::predict_at(const CompensatorState& s, double phase, Eigen::Ref<Eigen::VectorXd> out,
                             Eigen::Ref<Eigen::VectorXd> phi) const {
  const promp::TaskModel& task = library_.tasks[static_cast<std::size_t>(s.task)];
  task.promps.front().basis.evaluate(phase, phi);
  for (int c = 0; c < n_signals_; ++c) out(c) = phi.dot(s.posterior.signals[static_cast<std::size_t>(c)].mean_w);
}

bool Compensator::diverging(CompensatorState& s) const {
  // S29 trigger: the newest observed hand position is outside the learned band (prior mean +- sigma + margin, on
  // any axis of a hand) at the estimated phase and at every phase of a window around it
  const promp::TaskModel& task = library_.tasks[static_cast<std::size_t>(s.task)];
  const double v = promp::phase_of(task, s.alpha, s.newest.stamp_s - s.t0_s);
  Eigen::VectorXd& phi = s.posterior.scratch;
  auto outside_at = [&](double phase) {
    task.promps.front().basis.evaluate(phase, phi);
    for (int c0 : layout_.hand_groups())
      for (int k = 0; k < 3; ++k) {
        const promp::ProMP& prior = task.promps[static_cast<std::size_t>(c0 + k)];
        promp::Posterior& p = s.posterior.signals[static_cast<std::size_t>(c0 + k)];
        p.f.noalias() = prior.cov_sqrt.transpose() * phi;
        const double band = config_.divergence_sigmas * p.f.norm() + config_.divergence_margin_m;
        if (std::abs(s.newest.reference[static_cast<std::size_t>(c0 + k)] - phi.dot(prior.mean_w)) > band) return true;
      }
    return false;
  };
  if (!outside_at(v)) return false;
  constexpr int kSteps = 8;
  for (int i = 0; i <= kSteps; ++i) {
    const double phase = std::clamp(v - config_.divergence_phase_window +
                                        2.0 * config_.divergence_phase_window * i / kSteps, 0.0, 1.0);
    if (!outside_at(phase)) return false;
  }
  return true;
}

void Compensator::start_blend_back(CompensatorState& s) const {
  // S29: from the reference sent last back to the delayed command, over Delta y ticks (bounded like S28's blend)
  s.last_prediction = s.reference;
  for (int c = 0; c < n_signals_; ++c) {
    const double dy = std::abs(s.last_prediction(c) - s.newest.reference[static_cast<std::size_t>(c)]) * blend_scale_(c);
    s.blend_ticks(c) = config_.blend == BlendMode::kPaper ? dy : std::min(dy, config_.blend_max_s / config_.tick_s);
  }
  s.blend_tick = 0;
  s.mode = Mode::kFallback;
}

void Compensator::start_transition(CompensatorState& s, double operator_now_s) const {
  s.phase = 0.0;
  s.next_refine_s = operator_now_s + config_.refine_period_s;
  // blend set-up (S28): Delta y between the delayed command and the first prediction
  predict_at(s, target_phase(s, operator_now_s + s.tau_b_s), s.last_prediction, s.posterior.scratch);
  if (config_.anchor_to_observation) {
    predict_at(s, target_phase(s, s.newest.stamp_s), s.anchor, s.posterior.scratch);
    for (int c = 0; c < n_signals_; ++c) s.last_prediction(c) += s.newest.reference[static_cast<std::size_t>(c)] - s.anchor(c);
  }
  for (int c = 0; c < n_signals_; ++c) {
    const double dy = std::abs(s.last_prediction(c) - s.newest.reference[static_cast<std::size_t>(c)]) * blend_scale_(c);
    s.blend_ticks(c) = config_.blend == BlendMode::kPaper ? dy : std::min(dy, config_.blend_max_s / config_.tick_s);
  }
  s.blend_tick = 0;
  s.diverging_since_s = -1.0;
  s.mode = Mode::kTransition;
}

void Compensator::update_motion(CompensatorState& s, double operator_now_s) const {
  // hand speed of the newest pair of observations
  double speed = 0.0;
  if (s.n_obs >= 2) {
    const double dt = s.obs_stamp_s(s.n_obs - 1) - s.obs_stamp_s(s.n_obs - 2);
    if (dt > 0.0)
      for (int c : layout_.hand_groups())
        speed = std::max(speed, (s.obs_values.row(s.n_obs - 1).segment(c, 3) -
                                 s.obs_values.row(s.n_obs - 2).segment(c, 3)).norm() / dt);
  }
  const bool at_rest = speed < config_.rest_speed;
  if (at_rest) {
    if (s.rest_since_s < 0.0) s.rest_since_s = s.newest.stamp_s;
  } else {
    s.rest_since_s = -1.0;
  }
  switch (s.mode) {
    case Mode::kDelayed:
      if (s.n_obs >= 2 && library_.options.onset_displacement > 0.0) {
        // S17 by displacement (promp::detect_onset_displacement, the rule the onset delays were learned with): the
        // newest observation against the one onset_window_s earlier (not before the last motion ended), the
        // onset back-dated to where the motion began; O(log n) per tick, O(window) once per motion
        const double from = std::max(s.newest.stamp_s - library_.options.onset_window_s - 1e-9, s.onset_from_s);
        const int reference = static_cast<int>(
            std::lower_bound(s.obs_stamp_s.data(), s.obs_stamp_s.data() + s.n_obs, from) - s.obs_stamp_s.data());
        const int newest = s.n_obs - 1;
        const std::vector<int>& hands = layout_.hand_groups();
        if (reference < newest &&
            promp::displaced(s.obs_values, reference, newest, hands, library_.options.onset_displacement)) {
          s.mode = Mode::kRecognising;
          s.onset_stamp_s =
              s.obs_stamp_s(promp::backdate_onset(s.obs_stamp_s, s.obs_values, reference, newest, hands, library_.options));
          ++s.motions;
        }
      } else if (speed > library_.options.onset_speed && s.n_obs >= 2) {
        s.mode = Mode::kRecognising;
        s.onset_stamp_s = s.obs_stamp_s(s.n_obs - 2);
        ++s.motions;
      }
      break;
    case Mode::kRecognising: {
      const double observed = s.newest.stamp_s - s.onset_stamp_s;
      bool ready = observed >= config_.recognition_window_s;
      if (!ready && observed >= config_.early_recognition_s && operator_now_s >= s.next_recognition_s) {
        s.next_recognition_s = operator_now_s + config_.recognition_period_s;
        recognise_and_condition(s);
        ready = s.recognition.confidence >= config_.early_confidence;
      } else if (ready) {
        recognise_and_condition(s);
      }
      if (ready) {
        std::fill(s.diverged.begin(), s.diverged.end(), 0);
        if (diverging(s)) {
          // the operator is already outside the recognised task's band (S29's test, before any blend): a movement
          // the library does not know, e.g. the repositioning from one recording's end pose to the next one's
          // start, taken for a task's start (live demo: PutasideBox's stand-up from the bent end of recording 6,
          // predicted as the bend down to the floor, tipped the robot). No transition: the delayed command goes
          // on, through the fallback's (empty) blend, which re-recognises and returns to kDelayed at rest
          s.diverged[static_cast<std::size_t>(s.task)] = 1;
          start_blend_back(s);
          s.next_recognition_s = operator_now_s + config_.recognition_period_s;
          ++s.rejected_starts;
        } else {
          start_transition(s, operator_now_s);
        }
      }
      break;
    }
    case Mode::kTransition:
    case Mode::kCompensated: {
      const promp::TaskModel& task = library_.tasks[static_cast<std::size_t>(s.task)];
      if (operator_now_s >= s.next_refine_s) {
        // refine the speed with everything observed so far; recondition when it moved
        s.next_refine_s = operator_now_s + config_.refine_period_s;
        const double a = promp::refine_alpha(task, s.obs_t_rel_s, s.obs_values, s.n_obs, s.alpha, config_.refine_range, 14,
                                             config_.recognition, s.workspace);
        if (std::abs(a - s.alpha) > 2e-3 * s.alpha) {
          s.alpha = a;
          promp::reset(task, s.posterior);
          promp::condition_rows(task, s.posterior, s.alpha, s.obs_t_rel_s, s.obs_values, 0, s.n_obs,
                          config_.obs_noise_scale);
        }
      }
      const double v_obs = promp::phase_of(task, s.alpha, s.newest.stamp_s - s.t0_s);
      if (v_obs < 1.0 && diverging(s)) {
        if (s.diverging_since_s < 0.0) s.diverging_since_s = s.newest.stamp_s;
      } else {
        s.diverging_since_s = -1.0;
      }
      if (s.diverging_since_s >= 0.0 && s.newest.stamp_s - s.diverging_since_s >= config_.divergence_time_s) {
        start_blend_back(s);
        s.diverged[static_cast<std::size_t>(s.task)] = 1;
        s.next_recognition_s = operator_now_s;
        ++s.fallbacks;
      } else if (v_obs >= 1.0 && s.rest_since_s >= 0.0 && s.newest.stamp_s - s.rest_since_s >= config_.rest_time_s) {
        s.mode = Mode::kDelayed;  // the motion ended: the delayed command has caught up with the prediction
        s.onset_from_s = s.newest.stamp_s;
      } else if (config_.motion_end_rest_s > 0.0 && s.rest_since_s >= 0.0 &&
                 s.newest.stamp_s - s.rest_since_s >= config_.motion_end_rest_s) {
        // the operator has rested this long before the task's phase 1: whatever the model says, the motion is over
        // (a short movement taken for a long task, e.g. a repositioning between tasks); back to the delayed command
        // through the fallback's blend, so that the next onset starts a new recognition
        start_blend_back(s);
      }
      break;
    }
    case Mode::kFallback:
      if (config_.rerecognise_after_fallback && s.blend_tick >= s.blend_ticks.maxCoeff() && !at_rest &&
          operator_now_s >= s.next_recognition_s) {
        // a second chance: the motion observed so far (longer than at the first recognition) recognised again;
        // a task other than those that diverged in this motion is taken up with a new transition from the delayed
        // command (where the fallback's blend ended)
        s.next_recognition_s = operator_now_s + config_.recognition_period_s;
        const int failed = s.task;
        recognise_and_condition(s);
        if (!s.diverged[static_cast<std::size_t>(s.task)] && !diverging(s)) {
          ++s.rerecognitions;
          start_transition(s, operator_now_s);
          break;
        }
        s.task = failed;  // the fallback goes on (its blend reads no posterior)
      }
      if (s.blend_tick >= s.blend_ticks.maxCoeff() && at_rest && s.rest_since_s >= 0.0 &&
          s.newest.stamp_s - s.rest_since_s >= config_.rest_time_s) {
        s.mode = Mode::kDelayed;  // back to delayed teleoperation; a new onset starts a new recognition
        s.onset_from_s = s.newest.stamp_s;
      }
      break;
  }
}

void Compensator::step(CompensatorState& s, std::span<const CommandPacket> arrived, double robot_time_s,
                       TickOutput& out) const {
  const double now = robot_time_s + config_.clock_offset_s;  // operator clock
  for (const CommandPacket& p : arrived) receive(s, p, now);
  update_motion(s, now);

  for (int c = 0; c < n_signals_; ++c) out.delayed(c) = s.newest.reference[static_cast<std::size_t>(c)];
  const bool predicting = s.mode == Mode::kTransition || s.mode == Mode::kCompensated;
  Eigen::VectorXd& phi = s.posterior.scratch;
  const double tau_b = s.tau_b_s;
  if (predicting) {
    // S26: the sample at t* + tau_f + tau_b = (now - t0) + tau_b, never running backwards within a motion
    s.phase = std::max(s.phase, target_phase(s, now + tau_b));
    predict_at(s, s.phase, out.predicted, phi);
    if (config_.anchor_to_observation) {
      predict_at(s, target_phase(s, s.newest.stamp_s), s.anchor, phi);
      s.anchor = out.delayed - s.anchor;  // the offset of the posterior mean from the newest observation
      out.predicted += s.anchor;
    }
  } else {
    out.predicted = out.delayed;
  }
  switch (s.mode) {
    case Mode::kDelayed:
    case Mode::kRecognising:
      out.reference = out.delayed;
      break;
    case Mode::kTransition: {
      for (int c = 0; c < n_signals_; ++c) {
        const double beta = blend_weight(s.blend_tick, s.blend_ticks(c));  // S27
        out.reference(c) = (1.0 - beta) * out.delayed(c) + beta * out.predicted(c);
      }
      if (++s.blend_tick >= s.blend_ticks.maxCoeff()) s.mode = Mode::kCompensated;
      break;
    }
    case Mode::kCompensated:
      out.reference = out.predicted;
      break;
    case Mode::kFallback:
      for (int c = 0; c < n_signals_; ++c) {
        const double beta = blend_weight(s.blend_tick, s.blend_ticks(c));  // S29
        out.reference(c) = (1.0 - beta) * s.last_prediction(c) + beta * out.delayed(c);
      }
      ++s.blend_tick;
      break;
  }
  // the future buffer: the next ticks' references (the prediction, or the held delayed command)
  for (int k = 0; k < config_.future_samples; ++k) {
    if (predicting) {
      predict_at(s, std::max(s.phase, target_phase(s, now + tau_b + (k + 1) * config_.tick_s)),
                 out.future.row(k).transpose(), phi);
      if (config_.anchor_to_observation) out.future.row(k) += s.anchor.transpose();
    } else {
      out.future.row(k) = out.reference.transpose();
    }
  }
  s.reference = out.reference;
  out.mode = s.mode;
  out.task = s.task;
  out.alpha = s.alpha;
  out.tau_f_s = s.tau_f_s;
  out.phase = predicting ? s.phase : 0.0;
  out.valid = s.have_command;
}

}  // namespace prescient::compensate
