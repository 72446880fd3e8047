// eval/bench_compensate.cpp: the compensator's tick timed on a synthetic 10-task, 20-signal library.
#include "prescient/eval/bench_compensate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>

#include "prescient/compensate/compensator.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::eval {
namespace {

constexpr int kSignals = 20;
constexpr int kTasks = 10;
constexpr double kTick = 0.01;

double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

// task k: the right hand reaches from home towards direction k (spread over a half sphere) by 25-40 cm, the left
// hand mirrors half of it, the other 14 signals are smooth functions of the right hand's displacement
struct Task {
  Eigen::Vector3d goal;
};
std::vector<Task> tasks() {
  std::vector<Task> out;
  for (int k = 0; k < kTasks; ++k) {
    const double az = -1.4 + 2.8 * k / (kTasks - 1), el = 0.6 * std::sin(1.7 * k);
    const double r = 0.25 + 0.015 * k;
    out.push_back({Eigen::Vector3d(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), r * std::sin(el))});
  }
  return out;
}

// every signal at normalised time tau of a reach to goal (+ offset)
void pose(const Eigen::Vector3d& goal, double tau, Eigen::Ref<Eigen::VectorXd> y) {
  const Eigen::Vector3d home(0.30, -0.20, 0.90);
  const Eigen::Vector3d d = goal * min_jerk(tau);
  y.segment<3>(0) = home + d;
  y.segment<3>(3) = Eigen::Vector3d(0.30 + 0.5 * d.x(), 0.20 - 0.5 * d.y(), 0.90 + 0.5 * d.z());
  for (int s = 6; s < kSignals; ++s) y(s) = 0.1 * s + 0.4 * std::sin(0.7 * s) * d(s % 3) + 0.2 * d.squaredNorm();
}

// one motion at 100 Hz: hold 0.2 s (lead_s for a replayed one), move for duration_s, hold tail_s
core::Trajectory motion(const Eigen::Vector3d& goal, double duration_s, double lead_s, double tail_s) {
  const int n = static_cast<int>(std::lround((lead_s + duration_s + tail_s) / kTick)) + 1;
  core::Trajectory t;
  static const char* const hands[] = {"right_hand_x", "right_hand_y", "right_hand_z",
                                      "left_hand_x",  "left_hand_y",  "left_hand_z"};
  for (int s = 0; s < kSignals; ++s) {
    t.names.push_back(s < 6 ? std::string(hands[s]) : "s" + std::to_string(s));
    t.units.push_back(s >= 14 ? "rad" : "m");
  }
  t.time_s.resize(n);
  t.values.resize(n, kSignals);
  for (int i = 0; i < n; ++i) {
    t.time_s(i) = kTick * i;
    Eigen::VectorXd y(kSignals);
    pose(goal, (t.time_s(i) - lead_s) / duration_s, y);
    t.values.row(i) = y.transpose();
  }
  return t;
}

promp::TaskLibrary library(std::mt19937& rng) {
  std::normal_distribution<double> offset(0.0, 0.01);
  std::uniform_real_distribution<double> duration(2.0, 3.0);
  std::vector<core::Motion> demos;
  const std::vector<Task> all = tasks();
  for (int k = 0; k < kTasks; ++k)
    for (int d = 0; d < 6; ++d) {
      core::Motion m;
      m.task = "task" + std::to_string(k);
      m.id = std::to_string(d + 1);
      const Eigen::Vector3d goal = all[static_cast<std::size_t>(k)].goal +
                                   Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
      m.trajectory = motion(goal, duration(rng), 0.2, 0.2);
      m.trajectory.source = m.task + "/" + m.id;
      demos.push_back(std::move(m));
    }
  return promp::train(demos, promp::TrainOptions{});
}

core::BenchRecord record(std::string name, std::vector<double>& us, std::string note) {
  core::BenchRecord r;
  r.name = std::move(name);
  r.note = std::move(note);
  r.n = static_cast<int>(us.size());
  if (us.empty()) return r;
  std::sort(us.begin(), us.end());
  r.median_us = us[us.size() / 2];
  r.p99_us = us[std::min(us.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(us.size())))];
  return r;
}

}  // namespace

std::vector<core::BenchRecord> run_compensator_benchmarks(bool quick) {
  std::mt19937 rng(31);
  const promp::TaskLibrary lib = library(rng);
  compensate::CompensatorConfig config;
  config.tick_s = kTick;
  config.backward_delay_s = 0.25;
  const double forward_delay = 0.25;
  const compensate::Compensator compensator(lib, config);
  const std::vector<Task> all = tasks();

  const int wanted = quick ? 200 : 5000;  // compensated ticks without a refine (about 250 per motion)
  std::vector<double> tick_us, refine_us, recognise_us;
  tick_us.reserve(static_cast<std::size_t>(wanted) + 1000);
  std::normal_distribution<double> offset(0.0, 0.01);
  std::uniform_real_distribution<double> duration(2.0, 3.0);
  compensate::TickOutput out = compensator.make_output();
  std::vector<compensate::CommandPacket> packets;
  double sink = 0.0;
  for (int m = 0; static_cast<int>(tick_us.size()) < wanted && m < 1000; ++m) {
    // one motion of task m % 10, sent every tick and received forward_delay later: one packet per tick
    const Eigen::Vector3d goal = all[static_cast<std::size_t>(m % kTasks)].goal +
                                 Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
    const core::Trajectory t = motion(goal, duration(rng), 1.0, 1.5);
    packets.assign(static_cast<std::size_t>(t.n_samples()), {});
    for (int i = 0; i < t.n_samples(); ++i) {
      compensate::CommandPacket& p = packets[static_cast<std::size_t>(i)];
      p.stamp_s = t.time_s(i);
      p.sequence = static_cast<std::uint64_t>(i);
      p.n_signals = kSignals;
      for (int c = 0; c < kSignals; ++c) p.reference[static_cast<std::size_t>(c)] = t.values(i, c);
    }
    compensate::CompensatorState state = compensator.make_state(t.values.row(0).transpose());
    const int delay_ticks = static_cast<int>(std::lround(forward_delay / kTick));
    for (int j = 0; j < t.n_samples() + delay_ticks; ++j) {
      const int i = j - delay_ticks;
      const std::span<const compensate::CommandPacket> arrived =
          i >= 0 && i < t.n_samples() ? std::span<const compensate::CommandPacket>(&packets[static_cast<std::size_t>(i)], 1)
                                      : std::span<const compensate::CommandPacket>();
      const compensate::Mode before = state.mode;
      const double refine_before = state.next_refine_s;
      const auto t0 = std::chrono::steady_clock::now();
      compensator.step(state, arrived, kTick * j, out);
      const auto t1 = std::chrono::steady_clock::now();
      const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
      sink += out.reference(0);
      if (m == 0) continue;  // the first motion warms the caches up
      if (before == compensate::Mode::kRecognising &&
          state.newest.stamp_s - state.onset_stamp_s >= config.early_recognition_s) {
        recognise_us.push_back(us);  // a recognition ran (repeated every tick until it is confident)
      } else if (before == compensate::Mode::kCompensated && out.mode == compensate::Mode::kCompensated &&
                 !arrived.empty()) {
        (state.next_refine_s != refine_before ? refine_us : tick_us).push_back(us);
      }
    }
  }
  std::vector<core::BenchRecord> records;
  const std::string what = "20 signals, 10-task library (K = 20), one packet per tick, future buffer of " +
                           std::to_string(config.future_samples) + " ticks";
  records.push_back(record("compensator_tick_20x10", tick_us,
                           "a compensated tick: " + what + " (target: median <= 50 us)"));
  records.push_back(record("compensator_tick_refine_20x10", refine_us,
                           "a compensated tick with the speed refine (every " +
                               std::to_string(static_cast<int>(std::lround(config.refine_period_s * 1000))) +
                               " ms): " + what));
  records.push_back(record("compensator_tick_recognise_20x10", recognise_us,
                           "a recognising tick (10 tasks, alpha, conditioning; every tick from early_recognition_s "
                           "until confident): " + what));
  if (!std::isfinite(sink)) records.front().note += " (non-finite reference!)";
  return records;
}

}  // namespace prescient::eval
