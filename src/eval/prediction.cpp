// eval/prediction.cpp: the Table S1 / Fig. 5 prediction experiment, with leave-one-out or an explicit split.
#include "prescient/eval/prediction.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "prescient/core/error.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/eval/signals.hpp"

namespace prescient::eval {

const char* label(Portion portion) {
  switch (portion) {
    case Portion::kNoObs: return "no_obs";
    case Portion::kRecognition: return "recognition";
    case Portion::kQuarter: return "quarter";
    case Portion::kHalf: return "half";
  }
  return "?";
}

namespace {

constexpr Portion kPortions[] = {Portion::kNoObs, Portion::kRecognition, Portion::kQuarter, Portion::kHalf};
using core::kNaN;

// per (signal, portion, horizon index or -1 for the rest) the per-motion errors
struct Key {
  std::size_t signal;
  int portion;
  int horizon;  // -1: RMS over the rest of the motion
  bool operator<(const Key& o) const {
    return std::tie(signal, portion, horizon) < std::tie(o.signal, o.portion, o.horizon);
  }
};
struct Samples {
  std::vector<double> promp, hold;
};

struct Accumulator {
  std::vector<ErrorSignal> signals;
  std::map<Key, Samples> samples;
  std::vector<ErrorCurve> curves;
  std::vector<double> recognition_fraction;
  int correct = 0;
  std::vector<MotionOutcome> motions;
};

// one held-out motion through every portion
void evaluate_motion(const promp::TaskLibrary& library, const core::Motion& motion, const PredictionOptions& options,
                     Accumulator& acc) {
  const core::Trajectory& traj = motion.trajectory;
  const int k_true = library.find(motion.task);
  if (k_true < 0) throw core::InputError(traj.source, "its task '" + motion.task + "' is not in the training set");
  const int n = traj.n_samples();
  // one sample to observe and at least one to predict (with one, no sample is left to observe: task -1)
  if (n < 2)
    throw core::InputError(traj.source, fmt::format("a test recording needs at least 2 samples (one observed, one "
                                                    "predicted), this one has {}", n));
  const Eigen::VectorXd t_rel = traj.time_s.array() - traj.time_s(0);
  const double duration = traj.duration_s();
  MotionOutcome outcome{motion.task, motion.id, "", 1.0, duration};
  // the recognition window starts at the motion's onset (S17: "the recognition starts whenever a motion is
  // detected"), as the compensator does; a recording whose hands never pass the onset speed starts at 0
  promp::RecognitionOptions recognition = options.recognition;  // the compensator's defaults
  if (recognition.alpha_columns.empty()) recognition.alpha_columns = promp::default_alpha_columns(library);
  const int onset = promp::detect_onset(traj, promp::signal_layout(library).hand_groups(), library.options.onset_speed);
  const double t_onset = onset > 0 ? t_rel(onset) : 0.0;
  outcome.onset_s = t_onset;

  for (int pi = 0; pi < 4; ++pi) {
    const Portion portion = kPortions[pi];
    double t_end = 0.0;
    switch (portion) {
      case Portion::kNoObs: t_end = -1.0; break;
      case Portion::kRecognition: t_end = t_onset + options.recognition_window_s; break;
      // fractions of the motion itself, from its onset (the rest before it is not "motion")
      case Portion::kQuarter: t_end = t_onset + 0.25 * (duration - t_onset); break;
      case Portion::kHalf: t_end = t_onset + 0.5 * (duration - t_onset); break;
    }
    int n_obs = 0;
    while (n_obs < n && t_rel(n_obs) <= t_end + 1e-9) ++n_obs;
    if (portion != Portion::kNoObs && n_obs < 1) n_obs = 1;
    if (n_obs >= n) n_obs = n - 1;  // leave at least one sample to predict
    int task_index = k_true;
    double alpha = 1.0;
    if (portion != Portion::kNoObs) {
      const promp::Recognition r = promp::recognise(library, t_rel, traj.values, n_obs, recognition);
      task_index = r.task;
      alpha = r.alpha;
      if (portion == Portion::kRecognition) {
        outcome.recognised_task = library.tasks[static_cast<std::size_t>(r.task)].name;
        if (r.task == k_true) ++acc.correct;
        acc.recognition_fraction.push_back((t_rel(n_obs - 1) - t_onset) / (duration - t_onset));
      }
      if (portion == Portion::kHalf) outcome.alpha = alpha;
    }
    const promp::TaskModel& task = library.tasks[static_cast<std::size_t>(task_index)];
    promp::TaskPosterior posterior = promp::make_task_posterior(task);
    promp::condition_rows(task, posterior, alpha, t_rel, traj.values, 0, n_obs);
    Eigen::MatrixXd predicted;
    promp::predict(task, posterior, alpha, t_rel, predicted);
    const int last = std::max(n_obs - 1, 0);
    const Eigen::RowVectorXd held = traj.values.row(last);

    // RMS over the rest of the motion
    const int first_rest = portion == Portion::kNoObs ? std::max(onset, 0) : n_obs;  // no_obs: the motion from its onset
    for (std::size_t s = 0; s < acc.signals.size(); ++s) {
      double se_p = 0.0, se_h = 0.0;
      for (int i = first_rest; i < n; ++i) {
        const double ep = signal_error(acc.signals[s], predicted.row(i), traj.values.row(i));
        const double eh = signal_error(acc.signals[s], held, traj.values.row(i));
        se_p += ep * ep, se_h += eh * eh;
      }
      const double count = static_cast<double>(n - first_rest);
      auto& smp = acc.samples[Key{s, pi, -1}];
      smp.promp.push_back(std::sqrt(se_p / count));
      smp.hold.push_back(std::sqrt(se_h / count));
    }
    // errors at horizons after the last observation (the start of the motion for no_obs)
    const double t_last = portion == Portion::kNoObs ? t_onset : t_rel(last);
    for (std::size_t hi = 0; hi < options.horizons_s.size(); ++hi) {
      const double t_h = t_last + options.horizons_s[hi];
      if (t_h > duration + 1e-9) continue;
      Eigen::VectorXd th(1);
      th(0) = t_h;
      Eigen::MatrixXd p_h;
      promp::predict(task, posterior, alpha, th, p_h);
      Eigen::RowVectorXd truth(traj.n_signals());
      for (int c = 0; c < traj.n_signals(); ++c) truth(c) = core::interpolate(traj, c, traj.time_s(0) + t_h);
      for (std::size_t s = 0; s < acc.signals.size(); ++s) {
        auto& smp = acc.samples[Key{s, pi, static_cast<int>(hi)}];
        smp.promp.push_back(signal_error(acc.signals[s], p_h.row(0), truth));
        smp.hold.push_back(signal_error(acc.signals[s], held, truth));
      }
    }
    // error curves over the normalised time of the motion
    const int points = options.curve_points;
    Eigen::VectorXd tc(points);
    for (int j = 0; j < points; ++j) tc(j) = duration * j / (points - 1);
    Eigen::MatrixXd pc;
    promp::predict(task, posterior, alpha, tc, pc);
    for (std::size_t s = 0; s < acc.signals.size(); ++s) {
      ErrorCurve& curve = acc.curves[s * 4 + static_cast<std::size_t>(pi)];
      std::vector<double> e(static_cast<std::size_t>(points));
      for (int j = 0; j < points; ++j) {
        Eigen::RowVectorXd truth(traj.n_signals());
        for (int c = 0; c < traj.n_signals(); ++c) truth(c) = core::interpolate(traj, c, traj.time_s(0) + tc(j));
        e[static_cast<std::size_t>(j)] =
            (portion != Portion::kNoObs && tc(j) < t_last) ? kNaN : signal_error(acc.signals[s], pc.row(j), truth);
      }
      curve.errors.push_back(std::move(e));
    }
  }
  acc.motions.push_back(outcome);
}

Accumulator make_accumulator(const core::Trajectory& example, const PredictionOptions& options) {
  Accumulator acc;
  acc.signals = error_signals(example);
  for (const ErrorSignal& s : acc.signals)
    for (Portion p : kPortions) {
      ErrorCurve c;
      c.signal = s.name;
      c.portion = p;
      for (int j = 0; j < options.curve_points; ++j) c.phase.push_back(static_cast<double>(j) / (options.curve_points - 1));
      acc.curves.push_back(std::move(c));
    }
  return acc;
}

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s / static_cast<double>(v.size());
}
double std_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() < 2 ? 0.0 : std::sqrt(s / static_cast<double>(v.size() - 1));
}

PredictionReport finish(Accumulator& acc, const PredictionOptions& options, std::string split) {
  PredictionReport report;
  report.split = std::move(split);
  const double rec_fraction = mean_of(acc.recognition_fraction);
  for (const auto& [key, smp] : acc.samples) {
    PredictionRecord r;
    r.signal = acc.signals[key.signal].name;
    r.unit = acc.signals[key.signal].unit;
    r.portion = kPortions[key.portion];
    r.fraction = r.portion == Portion::kNoObs ? 0.0
                 : r.portion == Portion::kRecognition ? rec_fraction
                 : r.portion == Portion::kQuarter ? 0.25 : 0.5;
    if (key.horizon >= 0) r.horizon_s = options.horizons_s[static_cast<std::size_t>(key.horizon)];
    r.promp_error = mean_of(smp.promp);
    r.promp_std = std_of(smp.promp);
    r.promp_min = *std::min_element(smp.promp.begin(), smp.promp.end());
    r.promp_max = *std::max_element(smp.promp.begin(), smp.promp.end());
    r.hold_error = mean_of(smp.hold);
    r.hold_std = std_of(smp.hold);
    r.n_motions = static_cast<int>(smp.promp.size());
    report.records.push_back(r);
  }
  report.curves = std::move(acc.curves);
  report.motions = std::move(acc.motions);
  report.recognition_accuracy =
      report.motions.empty() ? 0.0 : static_cast<double>(acc.correct) / static_cast<double>(report.motions.size());
  return report;
}

}  // namespace

PredictionReport evaluate_prediction(const std::vector<core::Motion>& train, const std::vector<core::Motion>& test,
                                     const PredictionOptions& options) {
  if (test.empty()) throw std::invalid_argument("eval prediction: no test motions");
  const promp::TaskLibrary library = promp::train(train, options.train);
  Accumulator acc = make_accumulator(test.front().trajectory, options);
  for (const core::Motion& m : test) evaluate_motion(library, m, options, acc);
  return finish(acc, options, "train/test");
}

PredictionReport evaluate_prediction_loo(const std::vector<core::Motion>& motions, const PredictionOptions& options) {
  if (motions.size() < 3) throw std::invalid_argument("eval prediction: leave-one-out needs at least 3 motions");
  Accumulator acc = make_accumulator(motions.front().trajectory, options);
  for (std::size_t i = 0; i < motions.size(); ++i) {
    std::vector<core::Motion> train;
    for (std::size_t j = 0; j < motions.size(); ++j)
      if (j != i) train.push_back(motions[j]);
    const promp::TaskLibrary library = promp::train(train, options.train);
    evaluate_motion(library, motions[i], options, acc);
  }
  return finish(acc, options, "leave-one-out");
}

std::string format_table(const PredictionReport& report) {
  // rows: signal; columns: portion x (rest RMS, each horizon), "promp / hold"
  std::vector<std::string> signals;
  std::vector<double> horizons;
  for (const PredictionRecord& r : report.records) {
    if (std::find(signals.begin(), signals.end(), r.signal) == signals.end()) signals.push_back(r.signal);
    if (r.horizon_s && std::find(horizons.begin(), horizons.end(), *r.horizon_s) == horizons.end())
      horizons.push_back(*r.horizon_s);
  }
  std::sort(horizons.begin(), horizons.end());
  auto find = [&](const std::string& s, Portion p, std::optional<double> h) -> const PredictionRecord* {
    for (const PredictionRecord& r : report.records)
      if (r.signal == s && r.portion == p && r.horizon_s == h) return &r;
    return nullptr;
  };
  std::string out = fmt::format("Prediction error ({}, {} motions; recognition correct for {:.0f} %)\n",
                                report.split, report.motions.size(), 100.0 * report.recognition_accuracy);
  out += "each cell: ProMP error / hold-last-value error (mean over motions); 'rest' = RMS over the remaining motion,\n"
         "'+h s' = error h seconds after the last observation\n";
  for (Portion p : kPortions) {
    const PredictionRecord* any = find(signals.front(), p, std::nullopt);
    out += fmt::format("\n[{}] observed fraction {:.2f}\n", label(p), any ? any->fraction : 0.0);
    out += fmt::format("{:<16} {:>6} {:>17}", "signal", "unit", "rest");
    for (double h : horizons) out += fmt::format(" {:>17}", fmt::format("+{:.1f} s", h));
    out += "\n";
    for (const std::string& s : signals) {
      const PredictionRecord* rest = find(s, p, std::nullopt);
      if (!rest) continue;
      if (rest->promp_max == 0.0 && rest->hold_error == 0.0) continue;  // a signal that never moves (unused joint)
      const bool cm = rest->unit == "m";
      const double scale = cm ? 100.0 : 1.0;
      out += fmt::format("{:<16} {:>6} {:>17}", s, cm ? "cm" : rest->unit,
                         fmt::format("{:.3f} / {:.3f}", rest->promp_error * scale, rest->hold_error * scale));
      for (double h : horizons) {
        const PredictionRecord* r = find(s, p, h);
        out += r ? fmt::format(" {:>17}", fmt::format("{:.3f} / {:.3f}", r->promp_error * scale, r->hold_error * scale))
                 : fmt::format(" {:>17}", "-");
      }
      out += "\n";
    }
  }
  return out;
}

std::string format_table_s1(const PredictionReport& report) {
  // the paper's rows (Table S1), in its order, with its names
  static const std::pair<const char*, const char*> kRows[] = {
      {"neck_yaw", "head yaw"},         {"torso_pitch", "torso pitch"},  {"torso_roll", "torso roll"},
      {"torso_yaw", "torso yaw"},       {"r_shoulder_yaw", "r. should. yaw"}, {"r_elbow", "r. elbow"},
      {"r_wrist_prosup", "r. wrist pros."}, {"right_hand_x", "r. hand x"}, {"right_hand_y", "r. hand y"},
      {"right_hand_z", "r. hand z"},    {"com_x", "com x"},              {"com_y", "com y"},
      {"waist_z", "waist z"}};
  auto find = [&](const std::string& s, Portion p) -> const PredictionRecord* {
    for (const PredictionRecord& r : report.records)
      if (r.signal == s && r.portion == p && !r.horizon_s) return &r;
    return nullptr;
  };
  std::string out = fmt::format(
      "Table S1 ({}, {} motions; recognition correct for {:.0f} %): ProMP RMS error over the rest of the motion,\n"
      "mean +- std over motions; 'falls' = lower at 1/2 motion than with no observation, 'monotone' = lower at every step\n",
      report.split, report.motions.size(), 100.0 * report.recognition_accuracy);
  out += fmt::format("{:<16} {:>5} {:>15} {:>15} {:>15} {:>15}  {:<5} {}\n", "trajectory", "unit", "no obs",
                     "recognition", "1/4 motion", "1/2 motion", "falls", "monotone");
  int n = 0, falls = 0, monotone = 0;
  for (const auto& [signal, name] : kRows) {
    const PredictionRecord* r[4];
    bool present = true;
    for (int i = 0; i < 4; ++i) present = present && (r[i] = find(signal, kPortions[i])) != nullptr;
    if (!present) continue;
    const bool cm = r[0]->unit == "m";
    const double scale = cm ? 100.0 : 1.0;
    out += fmt::format("{:<16} {:>5}", name, cm ? "cm" : r[0]->unit);
    for (int i = 0; i < 4; ++i)
      out += fmt::format(" {:>15}", cm ? fmt::format("{:.2f}+-{:.2f}", r[i]->promp_error * scale, r[i]->promp_std * scale)
                                       : fmt::format("{:.3f}+-{:.3f}", r[i]->promp_error, r[i]->promp_std));
    const bool f = r[3]->promp_error < r[0]->promp_error;
    const bool m = r[1]->promp_error < r[0]->promp_error && r[2]->promp_error < r[1]->promp_error &&
                   r[3]->promp_error < r[2]->promp_error;
    out += fmt::format("  {:<5} {}\n", f ? "yes" : "NO", m ? "yes" : "no");
    ++n, falls += f, monotone += m;
  }
  out += fmt::format("{} of {} signals fall from no obs to 1/2 motion; {} of {} at every step\n", falls, n, monotone, n);
  return out;
}

std::string to_json(const PredictionReport& report) {
  nlohmann::json root;
  root["experiment"] = "prediction";
  root["split"] = report.split;
  root["recognition_accuracy"] = report.recognition_accuracy;
  nlohmann::json records = nlohmann::json::array();
  for (const PredictionRecord& r : report.records) {
    nlohmann::json j = {{"signal", r.signal},        {"fraction", r.fraction},     {"label", label(r.portion)},
                        {"promp_error", r.promp_error}, {"promp_std", r.promp_std}, {"promp_min", r.promp_min},
                        {"promp_max", r.promp_max},   {"hold_error", r.hold_error}, {"hold_std", r.hold_std},
                        {"unit", r.unit},             {"n_motions", r.n_motions}};
    j["horizon_s"] = r.horizon_s ? nlohmann::json(*r.horizon_s) : nlohmann::json(nullptr);
    records.push_back(j);
  }
  root["records"] = records;
  nlohmann::json motions = nlohmann::json::array();
  for (const MotionOutcome& m : report.motions)
    motions.push_back({{"task", m.task}, {"id", m.id}, {"recognised_task", m.recognised_task},
                       {"alpha_at_half", m.alpha}, {"duration_s", m.duration_s}, {"onset_s", m.onset_s}});
  root["motions"] = motions;
  return root.dump(1) + "\n";
}

}  // namespace prescient::eval
