// compensate/compensate_test_util.hpp: shared helpers of the compensator tests — a synthetic task library of
// minimum-jerk reaches (both hands, waist, CoM and an elbow joint, 100 Hz), operator scripts built from it, command
// packets sent through a link, and a harness that ticks a Compensator and keeps what every tick returned.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "prescient/compensate/compensator.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::compensate::testing {

// a measured number: in the XML report and on stdout
inline void report(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::printf("[ measured ] %s = %.4g\n", key.c_str(), value);
}

inline constexpr double kTick = 0.01;
inline constexpr int kSignals = 9;
inline const std::vector<std::string>& signal_names() {
  static const std::vector<std::string> names = {"right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x",
                                                 "left_hand_y",  "left_hand_z",  "waist_z",      "com_x",
                                                 "r_elbow"};
  return names;
}
inline const std::vector<std::string>& signal_units() {
  static const std::vector<std::string> units = {"m", "m", "m", "m", "m", "m", "m", "m", "rad"};
  return units;
}

// minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1]
inline double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

// a task: the right hand goes start -> via -> goal (minimum-jerk segments, via reached at via_time); the left hand
// mirrors half of the right hand's displacement, the waist dips, the CoM follows, the elbow bends
struct TaskShape {
  std::string name;
  Eigen::Vector3d start, via, goal;
  double via_time = 0.5;
};

inline const Eigen::Vector3d& home() {
  static const Eigen::Vector3d h(0.30, -0.20, 0.90);
  return h;
}

// four tasks: three reaches from home in different directions and the return from the first one's goal
inline std::vector<TaskShape> task_shapes() {
  const Eigen::Vector3d up_goal(0.45, -0.10, 1.25);
  return {
      {"reach_down", home(), Eigen::Vector3d(0.30, -0.35, 0.70), Eigen::Vector3d(0.20, -0.40, 0.50), 0.5},
      {"reach_forward", home(), Eigen::Vector3d(0.55, -0.20, 0.95), Eigen::Vector3d(0.75, -0.20, 0.95), 0.4},
      {"reach_up", home(), Eigen::Vector3d(0.35, -0.20, 1.20), up_goal, 0.5},
      {"retract_up", up_goal, Eigen::Vector3d(0.35, -0.20, 1.15), home(), 0.5},
  };
}
inline TaskShape shape_named(const std::string& name) {
  for (const TaskShape& s : task_shapes())
    if (s.name == name) return s;
  ADD_FAILURE() << "no task shape " << name;
  return task_shapes().front();
}

// one realisation of a task: start, via and goal offsets
struct Variant {
  Eigen::Vector3d start_offset = Eigen::Vector3d::Zero(), via_offset = Eigen::Vector3d::Zero(),
                  goal_offset = Eigen::Vector3d::Zero();
  double duration_s = 2.5;
};
inline Variant random_variant(std::mt19937& rng, double offset_std = 0.01) {
  std::normal_distribution<double> offset(0.0, offset_std);
  std::uniform_real_distribution<double> duration(2.0, 3.0);
  Variant v;
  v.start_offset = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  v.via_offset = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  v.goal_offset = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  v.duration_s = duration(rng);
  return v;
}

// the right hand at normalised time tau in [0, 1]
inline Eigen::Vector3d right_hand_at(const TaskShape& s, const Variant& v, double tau) {
  const Eigen::Vector3d start = s.start + v.start_offset, via = s.via + v.via_offset, goal = s.goal + v.goal_offset;
  if (tau <= s.via_time) return start + (via - start) * min_jerk(tau / s.via_time);
  return via + (goal - via) * min_jerk((tau - s.via_time) / (1.0 - s.via_time));
}

// every signal, from the right hand's position
inline Eigen::VectorXd pose_from_right_hand(const Eigen::Vector3d& right) {
  const Eigen::Vector3d d = right - home();
  Eigen::VectorXd y(kSignals);
  y.head<3>() = right;
  y.segment<3>(3) = Eigen::Vector3d(0.30 + 0.5 * d.x(), 0.20 - 0.5 * d.y(), 0.90 + 0.5 * d.z());
  y(6) = 1.00 + 0.1 * d.z();         // waist_z
  y(7) = 0.02 + 0.2 * d.x();         // com_x
  y(8) = 0.5 + 1.5 * d.norm();       // r_elbow [rad]
  return y;
}

// a task's pose at normalised time tau
inline Eigen::VectorXd pose_at(const TaskShape& s, const Variant& v, double tau) {
  return pose_from_right_hand(right_hand_at(s, v, tau));
}

// one demonstration at 100 Hz: hold 0.2 s, move for duration_s, hold 0.2 s
inline core::Motion make_demo(const TaskShape& shape, const Variant& v, const std::string& id) {
  const double hold = 0.2, total = hold + v.duration_s + hold;
  const int n = static_cast<int>(std::floor(total / kTick)) + 1;
  core::Motion m;
  m.task = shape.name;
  m.id = id;
  core::Trajectory& t = m.trajectory;
  t.source = shape.name + "/" + id + ".csv";
  t.names = signal_names();
  t.units = signal_units();
  t.time_s.resize(n);
  t.values.resize(n, kSignals);
  for (int i = 0; i < n; ++i) {
    t.time_s(i) = kTick * i;
    t.values.row(i) = pose_at(shape, v, (t.time_s(i) - hold) / v.duration_s).transpose();
  }
  return m;
}

// n_demos demonstrations of each task
inline std::vector<core::Motion> make_demos(int n_demos, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<core::Motion> motions;
  for (const TaskShape& s : task_shapes())
    for (int d = 0; d < n_demos; ++d) motions.push_back(make_demo(s, random_variant(rng), std::to_string(d + 1)));
  return motions;
}

// the library every compensator test uses: 8 demonstrations of each of the four tasks
inline const promp::TaskLibrary& library() {
  static const promp::TaskLibrary lib = promp::train(make_demos(8, 11), promp::TrainOptions{});
  return lib;
}

// what the operator commands over time, sampled every tick from time 0
class Script {
 public:
  explicit Script(const Eigen::VectorXd& initial) { samples_.push_back(initial); }
  double duration_s() const { return kTick * static_cast<double>(samples_.size() - 1); }
  const Eigen::VectorXd& last() const { return samples_.back(); }
  // hold the last pose
  Script& hold(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / kTick));
    for (int i = 0; i < n; ++i) samples_.push_back(samples_.back());
    return *this;
  }
  // one motion of a task (it starts where the task starts); returns the operator time it started
  double motion(const TaskShape& shape, const Variant& v) {
    const double t0 = duration_s();
    const int n = static_cast<int>(std::lround(v.duration_s / kTick));
    for (int i = 1; i <= n; ++i) samples_.push_back(pose_at(shape, v, static_cast<double>(i) / n));
    return t0;
  }
  // a minimum-jerk move of every signal to a pose
  Script& move_to(const Eigen::VectorXd& pose, double seconds) {
    const Eigen::VectorXd from = samples_.back();
    const int n = static_cast<int>(std::lround(seconds / kTick));
    for (int i = 1; i <= n; ++i) samples_.push_back(from + (pose - from) * min_jerk(static_cast<double>(i) / n));
    return *this;
  }
  // replace the samples from operator time t on by a function of (time, nominal sample)
  template <class Fn>
  void modify_from(double t, Fn&& fn) {
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      const double s = kTick * static_cast<double>(i);
      if (s >= t - 1e-9) samples_[i] = fn(s, samples_[i]);
    }
  }
  int n_samples() const { return static_cast<int>(samples_.size()); }
  const Eigen::VectorXd& sample(int i) const { return samples_[static_cast<std::size_t>(i)]; }
  // the command at operator time s (linear interpolation, held at both ends)
  Eigen::VectorXd at(double s) const {
    const double x = std::clamp(s / kTick, 0.0, static_cast<double>(samples_.size() - 1));
    const auto i = static_cast<std::size_t>(std::floor(x));
    if (i + 1 >= samples_.size()) return samples_.back();
    const double f = x - static_cast<double>(i);
    return (1.0 - f) * samples_[i] + f * samples_[i + 1];
  }

 private:
  std::vector<Eigen::VectorXd> samples_;
};

// the packet of script sample i (stamp i * tick, sequence i)
inline CommandPacket packet_of(const Script& script, int i) {
  CommandPacket p;
  p.stamp_s = kTick * i;
  p.sequence = static_cast<std::uint64_t>(i);
  p.n_signals = kSignals;
  const Eigen::VectorXd& y = script.sample(i);
  for (int c = 0; c < kSignals; ++c) p.reference[static_cast<std::size_t>(c)] = y(c);
  return p;
}

// the packets that arrive at each robot tick j (robot time j * tick, robot clock = operator clock): packet i is
// sent at i * tick and arrives delay[i] later (NaN: lost); within a tick, in arrival order
using Batches = std::vector<std::vector<CommandPacket>>;
inline Batches batches(const Script& script, const std::vector<double>& delay_s, int n_ticks) {
  Batches out(static_cast<std::size_t>(n_ticks));
  std::vector<std::pair<double, int>> arrivals;
  for (int i = 0; i < script.n_samples(); ++i) {
    const double d = delay_s[static_cast<std::size_t>(i)];
    if (std::isfinite(d)) arrivals.emplace_back(kTick * i + d, i);
  }
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [arrival, i] : arrivals) {
    const int tick = static_cast<int>(std::ceil(arrival / kTick - 1e-9));
    if (tick >= 0 && tick < n_ticks) out[static_cast<std::size_t>(tick)].push_back(packet_of(script, i));
  }
  return out;
}

// a constant delay, or a Gaussian one (clamped at 0)
inline std::vector<double> constant_delays(const Script& script, double delay_s) {
  return std::vector<double>(static_cast<std::size_t>(script.n_samples()), delay_s);
}
inline std::vector<double> gaussian_delays(const Script& script, double mean_s, double std_s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(mean_s, std_s);
  std::vector<double> d(static_cast<std::size_t>(script.n_samples()));
  for (double& x : d) x = std::max(0.0, n(rng));
  return d;
}

// what the ticks of one run returned
struct TickLog {
  Eigen::VectorXd time_s;                      // (n_ticks) robot clock
  Eigen::MatrixXd reference, delayed, predicted;  // (n_ticks x N)
  std::vector<Mode> mode;
  std::vector<int> task;
  Eigen::VectorXd phase, tau_f_s, alpha;
  std::vector<Eigen::MatrixXd> future;         // only for the ticks asked for
  CompensatorState state;                      // after the last tick

  int n_ticks() const { return static_cast<int>(time_s.size()); }
  int first_tick(Mode m, int from = 0) const {
    for (int j = from; j < n_ticks(); ++j)
      if (mode[static_cast<std::size_t>(j)] == m) return j;
    return -1;
  }
  int count(Mode m) const { return static_cast<int>(std::count(mode.begin(), mode.end(), m)); }
};

// ticks a compensator through the batches; keep_future(j) says which ticks' future buffers to keep
template <class KeepFuture>
TickLog run(const Compensator& compensator, const Batches& batches, const Eigen::VectorXd& initial,
        KeepFuture&& keep_future) {
  const int n_ticks = static_cast<int>(batches.size());
  const int n = compensator.n_signals();
  TickLog r;
  r.time_s.resize(n_ticks);
  r.reference.resize(n_ticks, n);
  r.delayed.resize(n_ticks, n);
  r.predicted.resize(n_ticks, n);
  r.phase.resize(n_ticks);
  r.tau_f_s.resize(n_ticks);
  r.alpha.resize(n_ticks);
  r.state = compensator.make_state(initial);
  TickOutput out = compensator.make_output();
  for (int j = 0; j < n_ticks; ++j) {
    const double t = kTick * j;
    compensator.step(r.state, batches[static_cast<std::size_t>(j)], t, out);
    r.time_s(j) = t;
    r.reference.row(j) = out.reference.transpose();
    r.delayed.row(j) = out.delayed.transpose();
    r.predicted.row(j) = out.predicted.transpose();
    r.mode.push_back(out.mode);
    r.task.push_back(out.task);
    r.phase(j) = out.phase;
    r.tau_f_s(j) = out.tau_f_s;
    r.alpha(j) = out.alpha;
    if (keep_future(j)) r.future.push_back(out.future);
  }
  return r;
}
inline TickLog run(const Compensator& compensator, const Batches& batches, const Eigen::VectorXd& initial) {
  return run(compensator, batches, initial, [](int) { return false; });
}

// the default configuration of the tests: a backward delay, the rest as shipped
inline CompensatorConfig config_with(double backward_delay_s) {
  CompensatorConfig c;
  c.tick_s = kTick;
  c.backward_delay_s = backward_delay_s;
  return c;
}

// the ticks of a run as a robot-time-indexed number of ticks
inline int tick_of(double t_s) { return static_cast<int>(std::lround(t_s / kTick)); }

}  // namespace prescient::compensate::testing
