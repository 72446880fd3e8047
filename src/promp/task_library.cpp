// promp/task_library.cpp: learning tasks from labelled motions, and conditioning/predicting a whole task.
#include "prescient/promp/task_library.hpp"

#include "prescient/promp/recognition.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "prescient/core/error.hpp"

namespace prescient::promp {

int TaskLibrary::find(const std::string& name) const {
  for (std::size_t i = 0; i < tasks.size(); ++i)
    if (tasks[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

// learns every signal's ProMP from demonstrations whose phase is rate_i * (t - t_first), clamped to [0, 1]; a
// demonstration ending before phase 1 is extended by holding its last sample, samples past phase 1 are dropped
void fit_signals(TaskModel& task, const std::vector<const core::Motion*>& demos, const std::vector<double>& rates,
                 const TrainOptions& options) {
  task.promps.clear();
  for (int s = 0; s < static_cast<int>(task.signals.size()); ++s) {
    std::vector<Demo> signal_demos;
    double spread_sq = 0.0;
    Eigen::Index n_total = 0;
    for (std::size_t i = 0; i < demos.size(); ++i) {
      const core::Trajectory& t = demos[i]->trajectory;
      const Eigen::VectorXd phase = (t.time_s.array() - t.time_s(0)) * rates[i];
      Eigen::Index n = 0;
      while (n < phase.size() && phase(n) <= 1.0) ++n;
      const double end = phase(n - 1);
      const Eigen::Index n_pad = end < 1.0 ? static_cast<Eigen::Index>(std::ceil((1.0 - end) / (phase(1) - phase(0)))) : 0;
      Demo d;
      d.phase.resize(n + n_pad);
      d.value.resize(n + n_pad);
      d.phase.head(n) = phase.head(n);
      d.value.head(n) = t.values.col(s).head(n);
      for (Eigen::Index j = 0; j < n_pad; ++j) {
        d.phase(n + j) = std::min(1.0, end + static_cast<double>(j + 1) * (1.0 - end) / static_cast<double>(n_pad));
        d.value(n + j) = t.values(n - 1, s);
      }
      spread_sq += (d.value.array() - d.value.mean()).square().sum();
      n_total += d.value.size();
      signal_demos.push_back(std::move(d));
    }
    const double spread = std::sqrt(spread_sq / static_cast<double>(n_total));
    const double noise_std = std::max(options.obs_noise_rel * spread, options.obs_noise_min);
    task.promps.push_back(fit(options.basis, signal_demos, noise_std * noise_std));
  }
}

}  // namespace

core::SignalLayout signal_layout(const TaskLibrary& library, const std::string& source) {
  if (library.tasks.empty()) throw core::InputError(source, "the task library has no task");
  const TaskModel& first = library.tasks.front();
  return core::SignalLayout(first.signals, first.units, source);
}

TaskModel train_task(const std::string& name, const std::vector<const core::Motion*>& demos,
                     const TrainOptions& options) {
  if (demos.empty()) throw std::invalid_argument("train: task '" + name + "' has no demonstrations");
  const core::Trajectory& first = demos.front()->trajectory;
  TaskModel task;
  task.name = name;
  task.signals = first.names;
  task.units = first.units;
  task.n_demos = static_cast<int>(demos.size());

  std::vector<double> durations;
  for (const core::Motion* m : demos) {
    const core::Trajectory& t = m->trajectory;
    if (t.names != task.signals)
      throw core::InputError(t.source, "its signals differ from those of " + first.source + " (task '" + name + "')");
    if (t.n_samples() < 2 || !(t.duration_s() > 0.0))
      throw core::InputError(t.source, "a demonstration needs at least two samples spanning a positive duration");
    durations.push_back(t.duration_s());
  }
  double sum = 0.0;
  for (double d : durations) sum += d;
  task.mean_duration_s = sum / static_cast<double>(durations.size());
  for (double d : durations) task.alphas.push_back(task.mean_duration_s / d);

  std::vector<double> rates;
  for (double d : durations) rates.push_back(1.0 / d);
  fit_signals(task, demos, rates, options);
  const std::vector<int> hands = core::SignalLayout(task.signals, task.units, first.source).hand_groups();
  double onset_sum = 0.0;
  int onsets = 0;
  for (const core::Motion* m : demos) {
    const core::Trajectory& t = m->trajectory;
    const int onset = hands.empty() ? -1 : detect_onset(t, hands, options);
    if (onset >= 0) onset_sum += t.time_s(onset) - t.time_s(0), ++onsets;
  }
  // a demonstration without an onset tells nothing of the delay: the mean over those with one
  task.onset_delay_s = onsets > 0 ? onset_sum / onsets : 0.0;
  return task;
}

TaskLibrary train(const std::vector<core::Motion>& motions, const TrainOptions& options) {
  if (motions.empty()) throw std::invalid_argument("train: no motions");
  std::map<std::string, std::vector<const core::Motion*>> by_task;
  for (const core::Motion& m : motions) by_task[m.task].push_back(&m);
  TaskLibrary library;
  library.options = options;
  for (const auto& [name, demos] : by_task) {
    library.tasks.push_back(train_task(name, demos, options));
    if (library.tasks.back().signals != library.tasks.front().signals)
      throw core::InputError(demos.front()->trajectory.source,
                             "task '" + name + "' has other signals than task '" + library.tasks.front().name + "'");
  }
  return library;
}

TaskPosterior make_task_posterior(const TaskModel& task) {
  TaskPosterior posterior;
  for (const ProMP& p : task.promps) posterior.signals.push_back(make_posterior(p));
  posterior.scratch.resize(task.promps.empty() ? 1 : task.promps.front().basis.n_basis);
  return posterior;
}

void reset(const TaskModel& task, TaskPosterior& posterior) {
  for (std::size_t s = 0; s < task.promps.size(); ++s) reset(task.promps[s], posterior.signals[s]);
}

double phase_of(const TaskModel& task, double alpha, double t_rel_s) {
  return std::clamp(alpha * t_rel_s / task.mean_duration_s, 0.0, 1.0);
}

int condition_rows(const TaskModel& task, TaskPosterior& posterior, double alpha, const Eigen::VectorXd& t_rel_s,
                   const Eigen::MatrixXd& values, int first, int last, double noise_scale) {
  int rejected = 0;
  for (int i = first; i < last; ++i) {
    Observation o;
    o.phase = phase_of(task, alpha, t_rel_s(i));
    for (std::size_t s = 0; s < task.promps.size(); ++s) {
      o.value = values(i, static_cast<Eigen::Index>(s));
      o.noise_var = noise_scale * task.promps[s].obs_noise_var;
      if (condition(task.promps[s], posterior.signals[s], o) != ConditionStatus::kOk) ++rejected;
    }
  }
  return rejected;
}

void predict(const TaskModel& task, const TaskPosterior& posterior, double alpha, const Eigen::VectorXd& t_rel_s,
             Eigen::MatrixXd& mean, Eigen::MatrixXd* std) {
  const auto n = t_rel_s.size();
  const auto n_signals = static_cast<Eigen::Index>(task.promps.size());
  mean.resize(n, n_signals);
  if (std) std->resize(n, n_signals);
  const int k = task.promps.front().basis.n_basis;
  Eigen::VectorXd phi(k), tmp(k);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = phase_of(task, alpha, t_rel_s(i));
    for (Eigen::Index s = 0; s < n_signals; ++s) {
      const Posterior& p = posterior.signals[static_cast<std::size_t>(s)];
      const Basis& basis = task.promps[static_cast<std::size_t>(s)].basis;
      if (std) {
        (*std)(i, s) = std_at(p, basis, v, phi, tmp);
      }
      mean(i, s) = mean_at(p, basis, v, phi);
    }
  }
}

}  // namespace prescient::promp
