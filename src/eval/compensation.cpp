// eval/compensation.cpp: offline replays of the delay experiments (Table S2, Fig. 6, Fig. 7).
#include "prescient/eval/compensation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "prescient/core/error.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/eval/signals.hpp"

namespace prescient::eval {
namespace {

using core::kNaN;

std::vector<core::Motion> resampled(const std::vector<core::Motion>& motions, double rate_hz) {
  std::vector<core::Motion> out;
  for (const core::Motion& m : motions) {
    core::Motion r = m;
    r.trajectory = core::resample_uniform(m.trajectory, rate_hz);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

ReplayLog replay(const compensate::Compensator& compensator, const core::Trajectory& motion,
                 const ReplayOptions& options) {
  const compensate::CompensatorConfig& config = compensator.config();
  const double dt = config.tick_s;
  const int n = compensator.n_signals();
  if (motion.n_signals() != n) throw core::InputError(motion.source, "its signals differ from the model's");
  const double duration = motion.duration_s();
  const double tau_b = config.backward_total_s();
  const double lead = std::max(options.lead_s, tau_b + 0.5);
  const double t_first = -lead, t_last = duration + options.tail_s + tau_b;
  const int n_ticks = static_cast<int>(std::floor((t_last - t_first) / dt)) + 1;

  // the operator's commands, every tick from -lead (holding the first pose) to the end (holding the last)
  auto command_at = [&](double s, Eigen::Ref<Eigen::VectorXd> y) {
    const double t = motion.time_s(0) + std::clamp(s, 0.0, duration);
    for (int c = 0; c < n; ++c) y(c) = core::interpolate(motion, c, t);
  };
  std::vector<double> send(static_cast<std::size_t>(n_ticks));
  std::vector<compensate::CommandPacket> packets(static_cast<std::size_t>(n_ticks));
  Eigen::VectorXd y(n);
  for (int k = 0; k < n_ticks; ++k) {
    send[static_cast<std::size_t>(k)] = t_first + k * dt;
    compensate::CommandPacket& p = packets[static_cast<std::size_t>(k)];
    p.stamp_s = send[static_cast<std::size_t>(k)];
    p.sequence = static_cast<std::uint64_t>(k);
    p.n_signals = n;
    command_at(p.stamp_s, y);
    for (int c = 0; c < n; ++c) p.reference[static_cast<std::size_t>(c)] = y(c);
  }
  const std::vector<compensate::Delivery> deliveries = compensate::simulate_link(options.link, send);

  ReplayLog log;
  log.signals = compensator.library().tasks.front().signals;
  log.units = compensator.library().tasks.front().units;
  log.time_s.resize(n_ticks);
  log.ideal.resize(n_ticks, n);
  log.delayed.resize(n_ticks, n);
  log.compensated.resize(n_ticks, n);
  log.tau_f_s.resize(n_ticks);
  log.mode.resize(static_cast<std::size_t>(n_ticks));
  log.motion_duration_s = duration;
  log.backward_delay_s = tau_b;
  log.packet_delay_s.assign(static_cast<std::size_t>(n_ticks), kNaN);
  for (const compensate::Delivery& d : deliveries)
    log.packet_delay_s[static_cast<std::size_t>(d.index)] = d.arrival_s - send[static_cast<std::size_t>(d.index)];

  command_at(t_first, y);
  compensate::CompensatorState state = compensator.make_state(y);
  compensate::TickOutput out = compensator.make_output();
  std::vector<compensate::CommandPacket> arrived;
  arrived.reserve(64);
  std::size_t next = 0;
  for (int j = 0; j < n_ticks; ++j) {
    const double t = t_first + j * dt;
    arrived.clear();
    while (next < deliveries.size() && deliveries[next].arrival_s <= t + 1e-9)
      arrived.push_back(packets[static_cast<std::size_t>(deliveries[next++].index)]);
    compensator.step(state, arrived, t, out);
    log.time_s(j) = t;
    command_at(t, y);
    log.ideal.row(j) = y.transpose();
    log.delayed.row(j) = out.delayed.transpose();
    log.compensated.row(j) = out.reference.transpose();
    log.mode[static_cast<std::size_t>(j)] = out.mode;
    log.tau_f_s(j) = out.tau_f_s;
    if (out.mode == compensate::Mode::kCompensated && log.compensated_from_s < 0.0) log.compensated_from_s = t;
    if (out.mode != compensate::Mode::kDelayed && log.onset_s < 0.0) log.onset_s = t;
    if (out.mode == compensate::Mode::kFallback) ++log.fallback_ticks;
    if (out.task >= 0) {
      log.task = compensator.library().tasks[static_cast<std::size_t>(out.task)].name;
      log.alpha = out.alpha;
    }
  }
  log.stats = state.stats;
  return log;
}

ReplayErrors replay_errors(const ReplayLog& log) {
  core::Trajectory example;
  example.names = log.signals;
  example.units = log.units;
  const std::vector<ErrorSignal> signals = error_signals(example);
  ReplayErrors e;
  const double dt = log.time_s(1) - log.time_s(0);
  const double tau_b = log.backward_delay_s;
  std::vector<double> sc(signals.size(), 0.0), sd(signals.size(), 0.0), sca(signals.size(), 0.0),
      sda(signals.size(), 0.0);
  for (int j = 0; j < log.time_s.size(); ++j) {
    const double s = log.time_s(j);
    if (s < -1e-9 || s > log.motion_duration_s + 1e-9) continue;
    // what the operator sees at s: the robot tick at s - tau_b
    const int seen = static_cast<int>(std::lround((s - tau_b - log.time_s(0)) / dt));
    if (seen < 0) continue;
    const bool after = log.compensated_from_s >= 0.0 && log.time_s(seen) >= log.compensated_from_s - 1e-9;
    ++e.ticks;
    if (after) ++e.ticks_after;
    for (std::size_t k = 0; k < signals.size(); ++k) {
      const double ec = signal_error(signals[k], log.ideal.row(j), log.compensated.row(seen));
      const double ed = signal_error(signals[k], log.ideal.row(j), log.delayed.row(seen));
      sc[k] += ec * ec, sd[k] += ed * ed;
      if (after) sca[k] += ec * ec, sda[k] += ed * ed;
    }
  }
  for (std::size_t k = 0; k < signals.size(); ++k) {
    e.signals.push_back(signals[k].name);
    e.units.push_back(signals[k].unit);
    e.compensated.push_back(e.ticks ? std::sqrt(sc[k] / e.ticks) : kNaN);
    e.delayed.push_back(e.ticks ? std::sqrt(sd[k] / e.ticks) : kNaN);
    e.compensated_after.push_back(e.ticks_after ? std::sqrt(sca[k] / e.ticks_after) : kNaN);
    e.delayed_after.push_back(e.ticks_after ? std::sqrt(sda[k] / e.ticks_after) : kNaN);
  }
  return e;
}

namespace {

struct Collected {
  std::vector<double> comp, del;
};

void collect(std::map<std::tuple<std::string, double, bool>, Collected>& acc, std::vector<std::string>& order,
             std::map<std::string, std::string>& units, const ReplayErrors& e, double tau) {
  for (std::size_t k = 0; k < e.signals.size(); ++k) {
    if (std::find(order.begin(), order.end(), e.signals[k]) == order.end()) order.push_back(e.signals[k]);
    units[e.signals[k]] = e.units[k];
    auto& all = acc[{e.signals[k], tau, true}];
    all.comp.push_back(e.compensated[k]);
    all.del.push_back(e.delayed[k]);
    if (e.ticks_after > 0) {
      auto& after = acc[{e.signals[k], tau, false}];
      after.comp.push_back(e.compensated_after[k]);
      after.del.push_back(e.delayed_after[k]);
    }
  }
}

struct Runner {
  const CompensationOptions& options;
  std::map<std::tuple<std::string, double, bool>, Collected> acc;
  std::vector<std::string> order;
  std::map<std::string, std::string> units;
  CompensationReport report;

  void run(const promp::TaskLibrary& library, const core::Motion& motion, std::size_t motion_index) {
    for (std::size_t ti = 0; ti < options.round_trips_s.size(); ++ti) {
      const double tau = options.round_trips_s[ti];
      ReplayOptions r;
      r.config = options.config;
      r.config.backward_delay_s = 0.5 * tau;
      r.link = compensate::LinkModel::for_round_trip(tau, options.seed + 1000 * motion_index + ti);
      if (std::abs(tau - 1.5) < 1e-9) r.link.jitter_std_s = options.table_jitter_std_s;
      r.lead_s = options.lead_s;
      r.tail_s = options.tail_s;
      const compensate::Compensator compensator(library, r.config);
      ReplayLog log = replay(compensator, motion.trajectory, r);
      if (options.on_robot) options.on_robot(log);
      const ReplayErrors e = replay_errors(log);
      collect(acc, order, units, e, tau);
      MotionRecord m;
      m.task = motion.task, m.id = motion.id, m.recognised = log.task, m.round_trip_s = tau, m.alpha = log.alpha;
      m.duration_s = log.motion_duration_s, m.onset_s = log.onset_s, m.compensated_from_s = log.compensated_from_s;
      m.fallback_ticks = log.fallback_ticks;
      for (std::size_t k = 0; k < e.signals.size(); ++k)
        if (e.signals[k] == "right_hand") {
          m.right_all = e.compensated[k], m.right_all_delayed = e.delayed[k];
          m.right_after = e.compensated_after[k], m.right_after_delayed = e.delayed_after[k];
        }
      report.motions.push_back(m);
      if (motion_index == 0) report.example.push_back(std::move(log));
    }
    ++report.n_motions;
  }

  CompensationReport finish(std::string split) {
    report.split = std::move(split);
    for (const std::string& s : order)
      for (double tau : options.round_trips_s)
        for (bool with : {true, false}) {
          auto it = acc.find({s, tau, with});
          CompensationRecord r;
          r.signal = s;
          r.unit = units[s];
          r.round_trip_s = tau;
          r.with_transition = with;
          if (it == acc.end()) {
            r.compensated_error = r.delayed_error = kNaN;
            r.compensated_min = r.compensated_max = r.delayed_min = r.delayed_max = kNaN;
          } else {
            const Collected& c = it->second;
            auto mean = [](const std::vector<double>& v) {
              double x = 0.0;
              for (double a : v) x += a;
              return x / static_cast<double>(v.size());
            };
            r.n_motions = static_cast<int>(c.comp.size());
            r.compensated_error = mean(c.comp);
            r.delayed_error = mean(c.del);
            r.compensated_min = *std::min_element(c.comp.begin(), c.comp.end());
            r.compensated_max = *std::max_element(c.comp.begin(), c.comp.end());
            r.delayed_min = *std::min_element(c.del.begin(), c.del.end());
            r.delayed_max = *std::max_element(c.del.begin(), c.del.end());
          }
          report.records.push_back(r);
        }
    return std::move(report);
  }
};

}  // namespace

CompensationReport evaluate_compensation(const std::vector<core::Motion>& train, const std::vector<core::Motion>& test,
                                         const CompensationOptions& options) {
  if (test.empty()) throw std::invalid_argument("eval compensation: no test motions");
  const promp::TaskLibrary library = promp::train(resampled(train, options.rate_hz), options.train);
  const std::vector<core::Motion> tests = resampled(test, options.rate_hz);
  Runner runner{options, {}, {}, {}, {}};
  for (std::size_t i = 0; i < tests.size(); ++i) runner.run(library, tests[i], i);
  return runner.finish("train/test");
}

CompensationReport evaluate_compensation_loo(const std::vector<core::Motion>& motions,
                                             const CompensationOptions& options) {
  if (motions.size() < 3) throw std::invalid_argument("eval compensation: leave-one-out needs at least 3 motions");
  const std::vector<core::Motion> all = resampled(motions, options.rate_hz);
  Runner runner{options, {}, {}, {}, {}};
  for (std::size_t i = 0; i < all.size(); ++i) {
    std::vector<core::Motion> train;
    for (std::size_t j = 0; j < all.size(); ++j)
      if (j != i) train.push_back(all[j]);
    runner.run(promp::train(train, options.train), all[i], i);
  }
  return runner.finish("leave-one-out");
}

std::string format_table(const CompensationReport& report) {
  std::string out = fmt::format(
      "Compensation ({}, {} motions): RMS error between what the operator does and what the operator sees,\n"
      "compensated / not compensated (mean over motions); 'all' = every tick of the motion, 'after' = only\n"
      "the ticks after the transition, for both errors\n",
      report.split, report.n_motions);
  std::vector<double> taus;
  for (const CompensationRecord& r : report.records)
    if (std::find(taus.begin(), taus.end(), r.round_trip_s) == taus.end()) taus.push_back(r.round_trip_s);
  for (double tau : taus) {
    out += fmt::format("\nround trip {:.2f} s\n{:<16} {:>6} {:>19} {:>19} {:>8}\n", tau, "signal", "unit", "all",
                       "after", "ratio");
    for (const CompensationRecord& all : report.records) {
      if (all.round_trip_s != tau || !all.with_transition) continue;
      const CompensationRecord* after = nullptr;
      for (const CompensationRecord& r : report.records)
        if (r.signal == all.signal && r.round_trip_s == tau && !r.with_transition) after = &r;
      const bool cm = all.unit == "m";
      const double k = cm ? 100.0 : 1.0;
      auto cell = [&](const CompensationRecord* r) {
        return r && r->n_motions > 0 ? fmt::format("{:.3f} / {:.3f}", r->compensated_error * k, r->delayed_error * k)
                                     : std::string("-");
      };
      // no ratio without a delayed error (a zero round trip)
      auto ratio_of = [](double c, double d) { return d > 0.0 ? fmt::format("{:.2f}", c / d) : std::string("-"); };
      std::string ratio = ratio_of(all.compensated_error, all.delayed_error);
      if (after && after->n_motions > 0) ratio += " " + ratio_of(after->compensated_error, after->delayed_error);
      out += fmt::format("{:<16} {:>6} {:>19} {:>19} {:>8}\n", all.signal, cm ? "cm" : all.unit, cell(&all),
                         cell(after), ratio);
    }
  }
  return out;
}

std::string format_motions(const CompensationReport& report) {
  std::string out = fmt::format("{:<20} {:>4} {:>5} {:<20} {:>6} {:>6} {:>6} {:>6} {:>5} {:>15} {:>15}\n", "task", "id", "tau",
                                "recognised", "alpha", "dur", "onset", "comp", "fb", "right all cm", "right after cm");
  for (const MotionRecord& m : report.motions)
    out += fmt::format("{:<20} {:>4} {:>5.2f} {:<20} {:>6.3f} {:>6.2f} {:>6.2f} {:>6.2f} {:>5} {:>7.2f}/{:<7.2f} {:>7.2f}/{:<7.2f}\n",
                       m.task, m.id, m.round_trip_s, m.recognised == m.task ? std::string("=") : m.recognised, m.alpha,
                       m.duration_s, m.onset_s, m.compensated_from_s, m.fallback_ticks, 100 * m.right_all,
                       100 * m.right_all_delayed, 100 * m.right_after, 100 * m.right_after_delayed);
  return out;
}

std::string to_json(const CompensationReport& report) {
  nlohmann::json root;
  root["experiment"] = "compensation";
  root["split"] = report.split;
  root["n_motions"] = report.n_motions;
  nlohmann::json records = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  for (const CompensationRecord& r : report.records)
    records.push_back({{"signal", r.signal},
                       {"unit", r.unit},
                       {"round_trip_s", r.round_trip_s},
                       {"with_transition", r.with_transition},
                       {"compensated_error", num(r.compensated_error)},
                       {"delayed_error", num(r.delayed_error)},
                       {"compensated_min", num(r.compensated_min)},
                       {"compensated_max", num(r.compensated_max)},
                       {"delayed_min", num(r.delayed_min)},
                       {"delayed_max", num(r.delayed_max)},
                       {"n_motions", r.n_motions}});
  root["records"] = records;
  return root.dump(1) + "\n";
}

core::Trajectory to_trajectory(const ReplayLog& log) {
  core::Trajectory t;
  t.time_s = log.time_s;
  const auto n = static_cast<Eigen::Index>(log.signals.size());
  t.values.resize(log.time_s.size(), 3 * n + 1);
  for (Eigen::Index c = 0; c < n; ++c) {
    const std::string& s = log.signals[static_cast<std::size_t>(c)];
    const std::string& u = log.units[static_cast<std::size_t>(c)];
    t.values.col(c) = log.ideal.col(c);
    t.values.col(n + c) = log.delayed.col(c);
    t.values.col(2 * n + c) = log.compensated.col(c);
    t.names.push_back("ideal_" + s), t.units.push_back(u);
  }
  for (Eigen::Index c = 0; c < n; ++c)
    t.names.push_back("delayed_" + log.signals[static_cast<std::size_t>(c)]), t.units.push_back(log.units[static_cast<std::size_t>(c)]);
  for (Eigen::Index c = 0; c < n; ++c)
    t.names.push_back("compensated_" + log.signals[static_cast<std::size_t>(c)]), t.units.push_back(log.units[static_cast<std::size_t>(c)]);
  for (Eigen::Index j = 0; j < log.time_s.size(); ++j)
    t.values(j, 3 * n) = static_cast<double>(static_cast<int>(log.mode[static_cast<std::size_t>(j)]));
  t.names.push_back("mode"), t.units.push_back("0 delayed 1 recognising 2 transition 3 compensated 4 fallback");
  return t;
}

namespace {

constexpr const char* kCompensationScript = R"PY(
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
d = json.load(open(sys.argv[1]))
sweep, ex = d["sweep"], d.get("example")
ncols = 3 if ex else 1
fig, axes = plt.subplots(1, ncols, figsize=(5.4 * ncols, 4.0), squeeze=False)
ax = axes[0][0]
x = np.array(sweep["round_trip_s"], dtype=float)
for key, label, color in [("delayed", "not compensated", "#7f7f7f"), ("with", "compensated, with transition", "#1f77b4"),
                          ("after", "compensated, after transition", "#2ca02c")]:
    m = np.array(sweep[key]["mean"], dtype=float); lo = np.array(sweep[key]["min"], dtype=float); hi = np.array(sweep[key]["max"], dtype=float)
    ax.plot(x, m, "-o", color=color, lw=2, ms=4, label=label)
    ax.fill_between(x, lo, hi, color=color, alpha=0.15, lw=0)
ax.set_xlabel("mean round-trip delay [s]"); ax.set_ylabel("right-hand RMS error [cm]")
ax.set_title("Fig. 7a: error vs delay (%d motions)" % d["n_motions"]); ax.grid(alpha=0.3); ax.legend(fontsize=8)
ax.set_ylim(bottom=0)
if ex:
    t = np.array(ex["time_s"]); tb = ex["tau_b"]
    ax = axes[0][1]
    ax.plot(t, ex["ideal"], color="k", lw=1.5, label="non-delayed (operator)")
    ax.plot(t, ex["delayed"], color="#7f7f7f", lw=1.5, label="delayed")
    ax.plot(t, ex["compensated"], color="#1f77b4", lw=1.5, label="compensated")
    if ex["compensated_from_s"] >= 0: ax.axvline(ex["compensated_from_s"], color="#2ca02c", ls=":", lw=1)
    ax.set_title("Fig. 6: %s, round trip %.2f s" % (ex["signal"], ex["round_trip_s"])); ax.set_xlabel("robot time [s]")
    ax.set_ylabel("%s [%s]" % (ex["signal"], ex["unit"])); ax.grid(alpha=0.3); ax.legend(fontsize=8)
    ax = axes[0][2]
    ax.plot(t, ex["ideal"], color="k", lw=1.5, label="what the operator does")
    ax.plot(t + tb, ex["delayed"], color="#7f7f7f", lw=1.5, label="what the operator sees, delayed")
    ax.plot(t + tb, ex["compensated"], color="#1f77b4", lw=1.5, label="what the operator sees, compensated")
    ax.set_xlim(-0.5, ex["duration_s"] + 0.5)
    ax.set_title("overlay on the operator's clock"); ax.set_xlabel("operator time [s]"); ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
)PY";

}  // namespace

void plot_compensation(const CompensationReport& report, const std::string& path) {
  nlohmann::json sweep;
  auto series = [&](bool with, bool delayed) {
    nlohmann::json m = nlohmann::json::array(), lo = nlohmann::json::array(), hi = nlohmann::json::array();
    for (const CompensationRecord& r : report.records) {
      if (r.signal != "right_hand" || r.with_transition != with) continue;
      auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(100.0 * v) : nlohmann::json(nullptr); };
      m.push_back(num(delayed ? r.delayed_error : r.compensated_error));
      lo.push_back(num(delayed ? r.delayed_min : r.compensated_min));
      hi.push_back(num(delayed ? r.delayed_max : r.compensated_max));
    }
    return nlohmann::json{{"mean", m}, {"min", lo}, {"max", hi}};
  };
  nlohmann::json taus = nlohmann::json::array();
  for (const CompensationRecord& r : report.records)
    if (r.signal == "right_hand" && r.with_transition) taus.push_back(r.round_trip_s);
  if (taus.empty()) throw std::runtime_error("plot: no right_hand signal to draw");
  sweep["round_trip_s"] = taus;
  sweep["delayed"] = series(true, true);
  sweep["with"] = series(true, false);
  sweep["after"] = series(false, false);
  nlohmann::json data = {{"sweep", sweep}, {"n_motions", report.n_motions}};
  // Fig. 6: the example replay closest to 1.5 s, right hand z (the pick-up's main axis)
  const ReplayLog* ex = nullptr;
  for (const ReplayLog& log : report.example)
    if (!ex || std::abs(2 * log.backward_delay_s - 1.5) < std::abs(2 * ex->backward_delay_s - 1.5)) ex = &log;
  if (ex) {
    int c = 0;
    for (std::size_t k = 0; k < ex->signals.size(); ++k)
      if (ex->signals[k] == "right_hand_z") c = static_cast<int>(k);
    auto col = [&](const Eigen::MatrixXd& m) { return std::vector<double>(m.col(c).data(), m.col(c).data() + m.rows()); };
    data["example"] = {{"time_s", std::vector<double>(ex->time_s.data(), ex->time_s.data() + ex->time_s.size())},
                       {"ideal", col(ex->ideal)},
                       {"delayed", col(ex->delayed)},
                       {"compensated", col(ex->compensated)},
                       {"tau_b", ex->backward_delay_s},
                       {"round_trip_s", 2 * ex->backward_delay_s},
                       {"duration_s", ex->motion_duration_s},
                       {"compensated_from_s", ex->compensated_from_s},
                       {"signal", ex->signals[static_cast<std::size_t>(c)]},
                       {"unit", ex->units[static_cast<std::size_t>(c)]}};
  }
  run_plot_script(kCompensationScript, data.dump(), path);
}

}  // namespace prescient::eval
