// lstm/comparison.cpp: the Figs. S6-S7 experiment — LSTMs per coordinate and seed, the ProMP predictor and the
// delayed trajectory, evaluated at the same times of each test motion.
#include "prescient/lstm/comparison.hpp"

#include <fmt/format.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "prescient/core/error.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::lstm {
namespace {

using Clock = std::chrono::steady_clock;

// the networks of one horizon: index seed * n_signals + signal
struct Networks {
  std::vector<Forecaster> nets;
  double wall_s = 0.0;
  double loss_sum = 0.0;
  int count = 0;
};

int window_of(double horizon_s, double rate_hz) { return static_cast<int>(std::lround(horizon_s * rate_hz)); }

// the motions with only the compared signals, in their order
std::vector<core::Motion> select_signals(const std::vector<core::Motion>& motions, const ComparisonOptions& options) {
  std::vector<core::Motion> out;
  out.reserve(motions.size());
  for (const core::Motion& m : motions) out.push_back({m.task, m.id, core::select(m.trajectory, options.signals)});
  return out;
}

// each motion subsampled to the LSTM's rate (linear interpolation on a grid from its first sample)
std::vector<core::Trajectory> subsample(const std::vector<core::Motion>& motions, double rate_hz) {
  std::vector<core::Trajectory> out;
  out.reserve(motions.size());
  for (const core::Motion& m : motions) out.push_back(core::resample_uniform(m.trajectory, rate_hz));
  return out;
}

// trains seeds x signals networks on `train`, split into `threads` groups trained at once (each group one batched
// graph, torch's intra-op pool at one thread: the tensors are too small to gain from it)
Networks train_networks(const std::vector<core::Trajectory>& train, int window, const ComparisonOptions& options) {
  const int n_signals = static_cast<int>(options.signals.size());
  const int n_jobs = options.seeds * n_signals;
  std::vector<std::vector<Eigen::VectorXd>> series(static_cast<std::size_t>(n_signals));
  for (int s = 0; s < n_signals; ++s)
    for (const core::Trajectory& t : train) series[static_cast<std::size_t>(s)].push_back(t.values.col(s));
  const int n_threads = std::clamp(options.threads, 1, std::min(2, n_jobs));
  std::vector<std::vector<Forecaster>> nets(static_cast<std::size_t>(n_threads));
  std::vector<std::vector<TrainingLog>> logs(static_cast<std::size_t>(n_threads));
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&](int part) {
    try {
      std::vector<std::vector<Eigen::VectorXd>> group;
      std::vector<std::uint64_t> seeds;
      for (int job = part * n_jobs / n_threads; job < (part + 1) * n_jobs / n_threads; ++job) {
        group.push_back(series[static_cast<std::size_t>(job % n_signals)]);
        seeds.push_back(static_cast<std::uint64_t>(job / n_signals + 1) * 1000003ULL + static_cast<std::uint64_t>(job % n_signals));
      }
      ForecasterOptions o = options.lstm;
      o.window = window;
      nets[static_cast<std::size_t>(part)] =
          Forecaster::train_group(group, seeds, o, &logs[static_cast<std::size_t>(part)]);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  const auto start = Clock::now();
  torch::set_num_threads(1);
  std::vector<std::thread> pool;
  for (int i = 1; i < n_threads; ++i) pool.emplace_back(worker, i);
  worker(0);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  Networks out;
  out.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  for (int part = 0; part < n_threads; ++part)
    for (std::size_t i = 0; i < nets[static_cast<std::size_t>(part)].size(); ++i) {
      out.nets.push_back(nets[static_cast<std::size_t>(part)][i]);
      const TrainingLog& log = logs[static_cast<std::size_t>(part)][i];
      out.loss_sum += log.epoch_loss.empty() ? 0.0 : log.epoch_loss.back();
    }
  out.count = n_jobs;
  return out;
}

// per-horizon accumulation: errors[signal] and lstm errors[signal][seed]
struct Accumulator {
  std::vector<std::vector<double>> promp, delayed;
  std::vector<std::vector<std::vector<double>>> lstm;  // (signal)(seed)(motion)
  int n_motions = 0;
  std::vector<std::string> skipped;
  int n_networks = 0;
  double train_s = 0.0, loss_sum = 0.0;
};

Accumulator make_accumulator(const ComparisonOptions& options) {
  const std::size_t n = options.signals.size();
  Accumulator acc;
  acc.promp.resize(n);
  acc.delayed.resize(n);
  acc.lstm.assign(n, std::vector<std::vector<double>>(static_cast<std::size_t>(options.seeds)));
  return acc;
}

// what one test motion gave at one horizon
struct MotionErrors {
  bool skipped = true;
  std::vector<double> promp, delayed;       // (signals)
  std::vector<std::vector<double>> lstm;    // (signals)(seeds)
};

void append(Accumulator& acc, const MotionErrors& m, const core::Motion& motion) {
  if (m.skipped) {
    acc.skipped.push_back(motion.task + "/" + motion.id);
    return;
  }
  for (std::size_t s = 0; s < m.promp.size(); ++s) {
    acc.promp[s].push_back(m.promp[s]);
    acc.delayed[s].push_back(m.delayed[s]);
    for (std::size_t seed = 0; seed < m.lstm[s].size(); ++seed) acc.lstm[s][seed].push_back(m.lstm[s][seed]);
  }
  ++acc.n_motions;
}

// evaluates one test motion at every horizon (see ComparisonOptions for the definition of the predicted point).
// The ProMP's recognition and conditioning at a time t do not depend on the horizon: done once per t.
std::vector<MotionErrors> evaluate_motion(const core::Motion& motion, const core::Trajectory& sub,
                                          const promp::TaskLibrary& library, const std::vector<Networks>& networks,
                                          const ComparisonOptions& options) {
  const core::Trajectory& traj = motion.trajectory;
  const int n_signals = static_cast<int>(options.signals.size());
  const std::size_t n_h = options.horizons_s.size();
  const double duration = traj.duration_s();
  const Eigen::VectorXd t_rel = traj.time_s.array() - traj.time_s(0);
  const double t0 = traj.time_s(0);
  // evaluation times: indices j of the subsampled grid, t_j = j / rate, from the recognition window to T - h
  const int j_first = static_cast<int>(std::ceil(options.promp.recognition_window_s * options.rate_hz - 1e-9));
  std::vector<int> j_last(n_h);
  int j_max = j_first - 1;
  for (std::size_t h = 0; h < n_h; ++h) {
    j_last[h] = std::min(static_cast<int>(std::floor((duration - options.horizons_s[h]) * options.rate_hz + 1e-9)),
                         sub.n_samples() - 1);
    j_max = std::max(j_max, j_last[h]);
  }
  std::vector<MotionErrors> out(n_h);
  if (j_max < j_first) return out;
  const int n_times = j_max - j_first + 1;

  // the ProMP: recognise and condition on everything received up to t, then the posterior mean at t + h
  std::vector<Eigen::MatrixXd> promp_pred(n_h, Eigen::MatrixXd::Zero(n_times, n_signals));
  Eigen::VectorXd at(static_cast<Eigen::Index>(n_h));
  Eigen::MatrixXd p;
  promp::RecognitionOptions recognition = options.promp.recognition;  // as eval prediction and the compensator
  if (recognition.alpha_columns.empty()) recognition.alpha_columns = promp::default_alpha_columns(library);
  for (int e = 0; e < n_times; ++e) {
    const double t = (j_first + e) / options.rate_hz;
    int n_obs = 0;
    while (n_obs < traj.n_samples() && t_rel(n_obs) <= t + 1e-9) ++n_obs;
    n_obs = std::max(n_obs, 1);
    const promp::Recognition r = promp::recognise(library, t_rel, traj.values, n_obs, recognition);
    const promp::TaskModel& task = library.tasks[static_cast<std::size_t>(r.task)];
    promp::TaskPosterior posterior = promp::make_task_posterior(task);
    promp::condition_rows(task, posterior, r.alpha, t_rel, traj.values, 0, n_obs);
    for (std::size_t h = 0; h < n_h; ++h) at(static_cast<Eigen::Index>(h)) = t + options.horizons_s[h];
    promp::predict(task, posterior, r.alpha, at, p);
    for (std::size_t h = 0; h < n_h; ++h) promp_pred[h].row(e) = p.row(static_cast<Eigen::Index>(h));
  }

  for (std::size_t h = 0; h < n_h; ++h) {
    const int n_eval = j_last[h] - j_first + 1;
    if (n_eval < 1) continue;
    const double horizon_s = options.horizons_s[h];
    const int k = window_of(horizon_s, options.rate_hz);
    MotionErrors& m = out[h];
    m.skipped = false;
    m.lstm.assign(static_cast<std::size_t>(n_signals), std::vector<double>(static_cast<std::size_t>(options.seeds)));
    // truth at t + h and the delayed value at t
    Eigen::MatrixXd truth(n_eval, n_signals), delayed(n_eval, n_signals);
    for (int e = 0; e < n_eval; ++e) {
      const double t = (j_first + e) / options.rate_hz;
      for (int s = 0; s < n_signals; ++s) {
        truth(e, s) = core::interpolate(traj, s, t0 + t + horizon_s);
        delayed(e, s) = core::interpolate(traj, s, t0 + t);
      }
    }
    for (int s = 0; s < n_signals; ++s) {
      const auto us = static_cast<std::size_t>(s);
      m.promp.push_back((promp_pred[h].block(0, s, n_eval, 1) - truth.col(s)).cwiseAbs().mean());
      m.delayed.push_back((delayed.col(s) - truth.col(s)).cwiseAbs().mean());
      // the LSTM: the k newest subsampled values up to t_j, its k-th output is t_j + h
      Eigen::MatrixXd in(n_eval, k);
      const Eigen::VectorXd series = sub.values.col(s);
      for (int e = 0; e < n_eval; ++e) in.row(e) = past_window(series, j_first + e, k).transpose();
      for (int seed = 0; seed < options.seeds; ++seed) {
        const Forecaster& f = networks[h].nets[static_cast<std::size_t>(seed * n_signals + s)];
        const Eigen::MatrixXd pred = f.predict(in);
        m.lstm[us][static_cast<std::size_t>(seed)] = (pred.col(k - 1) - truth.col(s)).cwiseAbs().mean();
      }
    }
  }
  return out;
}

// evaluate_motion over several motions, `threads` at a time, results in the motions' order
std::vector<std::vector<MotionErrors>> evaluate_motions(const std::vector<core::Motion>& motions,
                                                        const std::vector<core::Trajectory>& sub,
                                                        const promp::TaskLibrary& library,
                                                        const std::vector<Networks>& networks,
                                                        const ComparisonOptions& options) {
  std::vector<std::vector<MotionErrors>> out(motions.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < motions.size(); i = next++) {
      try {
        out[i] = evaluate_motion(motions[i], sub[i], library, networks, options);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  torch::set_num_threads(1);
  std::vector<std::thread> pool;
  for (int i = 1; i < std::clamp(options.threads, 1, 2); ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

HorizonResult finish(Accumulator& acc, double horizon_s, const ComparisonOptions& options) {
  HorizonResult r;
  r.horizon_s = horizon_s;
  r.window = window_of(horizon_s, options.rate_hz);
  r.n_motions = acc.n_motions;
  r.skipped = acc.skipped;
  r.n_networks = acc.n_networks;
  r.lstm_train_time_s = acc.train_s;
  r.mean_final_loss = acc.n_networks ? acc.loss_sum / acc.n_networks : 0.0;
  CoordinateErrors all{"all", {}, {}, {}};
  for (std::size_t s = 0; s < options.signals.size(); ++s) {
    CoordinateErrors c{options.signals[s], {}, acc.promp[s], acc.delayed[s]};
    for (const auto& per_seed : acc.lstm[s]) c.lstm.insert(c.lstm.end(), per_seed.begin(), per_seed.end());
    all.lstm.insert(all.lstm.end(), c.lstm.begin(), c.lstm.end());
    all.promp.insert(all.promp.end(), c.promp.begin(), c.promp.end());
    all.delayed.insert(all.delayed.end(), c.delayed.begin(), c.delayed.end());
    r.coordinates.push_back(std::move(c));
  }
  if (r.n_motions == 0) return r;
  std::vector<const CoordinateErrors*> groups;
  for (const CoordinateErrors& c : r.coordinates) groups.push_back(&c);
  groups.push_back(&all);
  for (const CoordinateErrors* c : groups) {
    const std::pair<const char*, const std::vector<double>*> named[] = {
        {"lstm", &c->lstm}, {"promp", &c->promp}, {"delayed", &c->delayed}};
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        r.tests.push_back({c->signal, named[i].first, named[j].first,
                           eval::mann_whitney_u(*named[i].second, *named[j].second), median_of(*named[i].second),
                           median_of(*named[j].second)});
  }
  return r;
}

void check_inputs(const std::vector<core::Motion>& motions, const ComparisonOptions& options) {
  if (options.seeds < 1) throw std::invalid_argument("eval lstm: --seeds must be at least 1");
  if (options.horizons_s.empty()) throw std::invalid_argument("eval lstm: no horizon");
  for (double h : options.horizons_s)
    if (window_of(h, options.rate_hz) < 1 || std::abs(h * options.rate_hz - window_of(h, options.rate_hz)) > 1e-6)
      throw std::invalid_argument(
          fmt::format("eval lstm: horizon {} s is not a whole number of the LSTM's {} Hz steps", h, options.rate_hz));
  if (motions.empty()) throw std::invalid_argument("eval lstm: no motions");
}

}  // namespace

ComparisonReport compare(const std::vector<core::Motion>& train_in, const std::vector<core::Motion>& test_in,
                         const ComparisonOptions& options) {
  check_inputs(train_in, options);
  check_inputs(test_in, options);
  const std::vector<core::Motion> train = select_signals(train_in, options), test = select_signals(test_in, options);
  const std::vector<core::Trajectory> train_sub = subsample(train, options.rate_hz);
  const std::vector<core::Trajectory> test_sub = subsample(test, options.rate_hz);
  const promp::TaskLibrary library = promp::train(train, options.promp.train);
  ComparisonReport report;
  report.split = "train/test";
  report.seeds = options.seeds;
  report.epochs = options.lstm.epochs;
  report.n_train = static_cast<int>(train.size());
  std::vector<Networks> networks;
  for (double h : options.horizons_s) {
    networks.push_back(train_networks(train_sub, window_of(h, options.rate_hz), options));
    std::fprintf(stderr, "eval lstm: %.1f s horizon: %d networks trained in %.1f s\n", h, networks.back().count,
                 networks.back().wall_s);
  }
  const auto start = Clock::now();
  const std::vector<std::vector<MotionErrors>> errors = evaluate_motions(test, test_sub, library, networks, options);
  std::fprintf(stderr, "eval lstm: %zu test motions evaluated in %.1f s\n", test.size(),
               std::chrono::duration<double>(Clock::now() - start).count());
  for (std::size_t h = 0; h < options.horizons_s.size(); ++h) {
    Accumulator acc = make_accumulator(options);
    acc.n_networks = networks[h].count, acc.train_s = networks[h].wall_s, acc.loss_sum = networks[h].loss_sum;
    for (std::size_t i = 0; i < test.size(); ++i) append(acc, errors[i][h], test[i]);
    report.horizons.push_back(finish(acc, options.horizons_s[h], options));
  }
  return report;
}

ComparisonReport compare_loo(const std::vector<core::Motion>& motions_in, const ComparisonOptions& options) {
  check_inputs(motions_in, options);
  if (motions_in.size() < 3) throw std::invalid_argument("eval lstm: leave-one-out needs at least 3 motions");
  const std::vector<core::Motion> motions = select_signals(motions_in, options);
  const std::vector<core::Trajectory> sub = subsample(motions, options.rate_hz);
  ComparisonReport report;
  report.split = "leave-one-out";
  report.seeds = options.seeds;
  report.epochs = options.lstm.epochs;
  report.n_train = static_cast<int>(motions.size()) - 1;
  std::vector<Accumulator> accs;
  for (std::size_t h = 0; h < options.horizons_s.size(); ++h) accs.push_back(make_accumulator(options));
  for (std::size_t i = 0; i < motions.size(); ++i) {
    std::vector<core::Motion> train;
    std::vector<core::Trajectory> train_sub;
    for (std::size_t j = 0; j < motions.size(); ++j)
      if (j != i) train.push_back(motions[j]), train_sub.push_back(sub[j]);
    const promp::TaskLibrary library = promp::train(train, options.promp.train);
    std::vector<Networks> networks;
    for (std::size_t h = 0; h < options.horizons_s.size(); ++h) {
      const double horizon = options.horizons_s[h];
      networks.push_back(train_networks(train_sub, window_of(horizon, options.rate_hz), options));
      accs[h].n_networks += networks[h].count, accs[h].train_s += networks[h].wall_s;
      accs[h].loss_sum += networks[h].loss_sum;
      std::fprintf(stderr, "eval lstm: fold %zu/%zu, %.1f s horizon: %d networks trained in %.1f s\n", i + 1,
                   motions.size(), horizon, networks[h].count, networks[h].wall_s);
    }
    const std::vector<MotionErrors> errors = evaluate_motion(motions[i], sub[i], library, networks, options);
    for (std::size_t h = 0; h < options.horizons_s.size(); ++h) append(accs[h], errors[h], motions[i]);
  }
  for (std::size_t h = 0; h < options.horizons_s.size(); ++h)
    report.horizons.push_back(finish(accs[h], options.horizons_s[h], options));
  return report;
}

std::string format_table(const ComparisonReport& report) {
  std::string out = fmt::format(
      "LSTM vs ProMP vs delayed ({}; {} training motions; LSTM: {} seeds x {} epochs)\n"
      "error of the point predicted h ahead, mean over each motion's evaluation times, cm: median [quartiles]\n",
      report.split, report.n_train, report.seeds, report.epochs);
  auto quartiles = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    auto q = [&](double f) {
      const double pos = f * static_cast<double>(v.size() - 1);
      const auto lo = static_cast<std::size_t>(std::floor(pos));
      const std::size_t hi = std::min(lo + 1, v.size() - 1);
      return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
    };
    return v.empty() ? std::string("-") : fmt::format("{:.2f} [{:.2f}, {:.2f}]", 100 * q(0.5), 100 * q(0.25), 100 * q(0.75));
  };
  for (const HorizonResult& h : report.horizons) {
    out += fmt::format("\n[{:.1f} s ahead, k = {}] {} test motions{}; {} networks trained in {:.1f} s, final loss {:.4f}\n",
                       h.horizon_s, h.window, h.n_motions,
                       h.skipped.empty() ? "" : fmt::format(" ({} too short, skipped)", h.skipped.size()),
                       h.n_networks, h.lstm_train_time_s, h.mean_final_loss);
    out += fmt::format("{:<14} {:>22} {:>22} {:>22}\n", "coordinate", "LSTM", "ProMP", "delayed");
    for (const CoordinateErrors& c : h.coordinates)
      out += fmt::format("{:<14} {:>22} {:>22} {:>22}\n", c.signal, quartiles(c.lstm), quartiles(c.promp),
                         quartiles(c.delayed));
    out += "Mann-Whitney U (two-sided, normal approximation) p-values:\n";
    out += fmt::format("{:<14} {:>14} {:>14} {:>14}\n", "coordinate", "LSTM-ProMP", "LSTM-delayed", "ProMP-delayed");
    for (std::size_t i = 0; i + 2 < h.tests.size(); i += 3)
      out += fmt::format("{:<14} {:>14.3g} {:>14.3g} {:>14.3g}\n", h.tests[i].signal, h.tests[i].test.p_value,
                         h.tests[i + 1].test.p_value, h.tests[i + 2].test.p_value);
  }
  return out;
}

std::string to_json(const ComparisonReport& report) {
  nlohmann::json root = {{"experiment", "lstm_vs_promp"}, {"split", report.split}, {"seeds", report.seeds},
                         {"epochs", report.epochs},       {"n_train", report.n_train}};
  nlohmann::json horizons = nlohmann::json::array();
  for (const HorizonResult& h : report.horizons) {
    nlohmann::json coords = nlohmann::json::array(), tests = nlohmann::json::array();
    for (const CoordinateErrors& c : h.coordinates)
      coords.push_back({{"signal", c.signal}, {"unit", "m"}, {"lstm", c.lstm}, {"promp", c.promp}, {"delayed", c.delayed}});
    for (const PairTest& t : h.tests)
      tests.push_back({{"signal", t.signal}, {"a", t.a}, {"b", t.b}, {"u_a", t.test.u_a}, {"z", t.test.z},
                       {"p_value", t.test.p_value}, {"n_a", t.test.n_a}, {"n_b", t.test.n_b},
                       {"median_a", t.median_a}, {"median_b", t.median_b}});
    horizons.push_back({{"horizon_s", h.horizon_s}, {"window", h.window}, {"n_motions", h.n_motions},
                        {"skipped", h.skipped}, {"n_networks", h.n_networks},
                        {"lstm_train_time_s", h.lstm_train_time_s}, {"mean_final_loss", h.mean_final_loss},
                        {"coordinates", coords}, {"tests", tests}});
  }
  root["horizons"] = horizons;
  return root.dump(1) + "\n";
}

namespace {
// Figs. S6a / S7a: reads {"title", "panels": [{"title", "signals", "lstm", "promp", "delayed" (lists of lists, cm),
// "p": [[p_lstm_promp, p_lstm_delayed, p_promp_delayed] per signal]}]}
constexpr const char* kBoxScript = R"PY(
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = json.load(open(sys.argv[1]))
panels = d["panels"]
fig, axes = plt.subplots(len(panels), 1, figsize=(10, 3.6 * len(panels)), squeeze=False)
colors = {"lstm": "#ff7f0e", "promp": "#1f77b4", "delayed": "#7f7f7f"}
names = {"lstm": "LSTM", "promp": "ProMP", "delayed": "Delayed"}
for ax, p in zip(axes[:, 0], panels):
    n = len(p["signals"])
    for i, key in enumerate(["lstm", "promp", "delayed"]):
        pos = [4 * s + i for s in range(n)]
        b = ax.boxplot(p[key], positions=pos, widths=0.8, patch_artist=True, showfliers=True,
                       flierprops={"markersize": 2})
        for box in b["boxes"]:
            box.set_facecolor(colors[key]); box.set_alpha(0.75)
        for med in b["medians"]:
            med.set_color("black")
        ax.plot([], [], color=colors[key], lw=8, alpha=0.75, label=names[key])
    ax.set_xticks([4 * s + 1 for s in range(n)])
    ax.set_xticklabels([s.replace("_hand_", " hand ") for s in p["signals"]])
    top = max(max((max(v) for v in p[k] if v), default=0) for k in ["lstm", "promp", "delayed"])
    for s in range(n):
        ps = p["p"][s]
        ax.text(4 * s + 1, top * 1.02, "p: %.0e / %.0e / %.0e" % tuple(ps), ha="center", fontsize=6)
    ax.set_ylim(0, top * 1.1 if top > 0 else 1)
    ax.set_ylabel("error [cm]"); ax.set_title(p["title"], fontsize=10); ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
fig.suptitle(d["title"], fontsize=10)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
)PY";
}  // namespace

void plot_comparison(const ComparisonReport& report, const std::filesystem::path& out) {
  nlohmann::json panels = nlohmann::json::array();
  auto cm = [](const std::vector<double>& v) {
    std::vector<double> c(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) c[i] = 100.0 * v[i];
    return c;
  };
  for (const HorizonResult& h : report.horizons) {
    nlohmann::json signals = nlohmann::json::array(), lstm = nlohmann::json::array(), promp = nlohmann::json::array(),
                   delayed = nlohmann::json::array(), p = nlohmann::json::array();
    for (const CoordinateErrors& c : h.coordinates) {
      signals.push_back(c.signal);
      lstm.push_back(cm(c.lstm)), promp.push_back(cm(c.promp)), delayed.push_back(cm(c.delayed));
      std::vector<double> ps;
      for (const PairTest& t : h.tests)
        if (t.signal == c.signal) ps.push_back(t.test.p_value);
      ps.resize(3, 1.0);
      p.push_back(ps);
    }
    panels.push_back({{"title", fmt::format("Fig. S{}a: prediction error, {:.0f}-s horizon ({} motions; LSTM {} "
                                            "seeds; p: LSTM-ProMP / LSTM-delayed / ProMP-delayed)",
                                            std::lround(h.horizon_s) == 2 ? 7 : 6, h.horizon_s, h.n_motions,
                                            report.seeds)},
                      {"signals", signals}, {"lstm", lstm}, {"promp", promp}, {"delayed", delayed}, {"p", p}});
  }
  const nlohmann::json data = {
      {"title", fmt::format("LSTM vs ProMP ({}, LSTM {} epochs)", report.split, report.epochs)}, {"panels", panels}};
  eval::run_plot_script(kBoxScript, data.dump(), out);
}

}  // namespace prescient::lstm
