// promp/recognition.cpp: motion onset, task recognition (S17) and time modulation (S18, continuous search).
#include "prescient/promp/recognition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace prescient::promp {

namespace {

// S18: the demonstrations' own speed factor that best aligns the observations with the prior mean
double best_demonstrated_alpha(const TaskModel& task, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                               int n_rows, Eigen::Ref<Eigen::VectorXd> scratch) {
  double best_alpha = 1.0, best_cost = std::numeric_limits<double>::infinity();
  for (double a : task.alphas) {
    const double c = alignment_cost(task, a, t_rel_s, values, n_rows, scratch);
    if (c < best_cost) best_cost = c, best_alpha = a;
  }
  return best_alpha;
}

// golden-section minimisation of f over [lo, hi] with at most max_evals evaluations (stops earlier at a
// relative width of 1e-5); the minimiser, its cost in *best
template <class F>
double golden_section(F&& f, double lo, double hi, int max_evals, double* best) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo);
  double c1 = f(x1), c2 = f(x2);
  for (int it = 2; it < max_evals && hi - lo > 1e-5 * hi; ++it) {
    if (c1 < c2) {
      hi = x2, x2 = x1, c2 = c1, x1 = hi - ratio * (hi - lo), c1 = f(x1);
    } else {
      lo = x1, x1 = x2, c1 = c2, x2 = lo + ratio * (hi - lo), c2 = f(x2);
    }
  }
  *best = std::min(c1, c2);
  return c1 < c2 ? x1 : x2;
}

// MAP rather than maximum likelihood in the speed search: a log-normal prior on alpha fitted to the
// demonstrations' own speed factors S_alpha_k (widened by alpha_prior_scale), so that early or uninformative
// observations (a hand that has barely moved) keep the speed near the demonstrated ones instead of drifting to
// the search's edge; var = 0 is the flat prior
struct SpeedPrior {
  double mean = 0.0;  // of ln alpha
  double var = 0.0;
};
SpeedPrior speed_prior(const TaskModel& task, const RecognitionOptions& options) {
  SpeedPrior prior;
  if (options.alpha_prior_scale <= 0.0 || task.alphas.empty()) return prior;
  for (double a : task.alphas) prior.mean += std::log(a);
  prior.mean /= static_cast<double>(task.alphas.size());
  double spread = 0.0;
  for (double a : task.alphas) spread += (std::log(a) - prior.mean) * (std::log(a) - prior.mean);
  spread = task.alphas.size() > 1 ? std::sqrt(spread / static_cast<double>(task.alphas.size() - 1)) : 0.0;
  const double sd = options.alpha_prior_scale * std::max(spread, options.alpha_prior_min_log_std);
  prior.var = sd * sd;
  return prior;
}
// the likelihood criterion per scored term, plus the prior's share (alpha_prior_weight terms' worth)
double speed_likelihood_cost(const TaskModel& task, double alpha, const Eigen::VectorXd& t_rel_s,
                             const Eigen::MatrixXd& values, int n_rows, TaskPosterior& posterior,
                             const RecognitionOptions& options, const SpeedPrior& prior) {
  double c = likelihood_cost(task, alpha, t_rel_s, values, n_rows, posterior, options.likelihood_noise_scale,
                             options.alpha_columns, options.alpha_stride);
  if (prior.var > 0.0 && n_rows > 0) {
    const int stride = std::max(options.alpha_stride, 1);
    const double n_terms = static_cast<double>((n_rows + stride - 1) / stride) *
                           static_cast<double>(options.alpha_columns.empty() ? task.promps.size()
                                                                             : options.alpha_columns.size());
    const double d = std::log(alpha) - prior.mean;
    c += 0.5 * d * d / prior.var * options.alpha_prior_weight / n_terms;
  }
  return c;
}

}  // namespace

double refine_alpha(const TaskModel& task, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                    int n_rows, double alpha, double range, int iterations, const RecognitionOptions& options,
                    RecognitionWorkspace& workspace) {
  const SpeedPrior prior = speed_prior(task, options);
  auto cost = [&](double a) {
    return options.criterion == AlphaCriterion::kLikelihood
               ? speed_likelihood_cost(task, a, t_rel_s, values, n_rows, workspace.posterior, options, prior)
               : alignment_cost(task, a, t_rel_s, values, n_rows, workspace.phi);
  };
  const double lo = std::max(alpha / (1.0 + range), options.alpha_min);
  const double hi = std::min(alpha * (1.0 + range), options.alpha_max);
  if (!(lo < hi)) return alpha;
  double unused = 0.0;
  return golden_section(cost, lo, hi, iterations, &unused);
}

RecognitionWorkspace make_workspace(const TaskLibrary& library) {
  RecognitionWorkspace w;
  std::size_t largest = 0;
  for (std::size_t k = 0; k < library.tasks.size(); ++k)
    if (library.tasks[k].promps.size() > library.tasks[largest].promps.size()) largest = k;
  if (!library.tasks.empty()) {
    w.posterior = make_task_posterior(library.tasks[largest]);
    w.phi.resize(library.tasks[largest].promps.front().basis.n_basis);
  }
  w.alphas.resize(library.tasks.size());
  return w;
}

std::vector<int> default_alpha_columns(const TaskLibrary& library) {
  std::vector<int> columns;
  if (library.tasks.empty()) return columns;
  const core::SignalLayout layout = signal_layout(library);
  for (int c : layout.hand_groups())
    for (int k = 0; k < 3; ++k) columns.push_back(c + k);
  return columns;
}

int detect_onset(const core::Trajectory& trajectory, const std::vector<int>& xyz_first_columns,
                 double speed_threshold) {
  for (int i = 1; i < trajectory.n_samples(); ++i) {
    const double dt = trajectory.time_s(i) - trajectory.time_s(i - 1);
    for (int c : xyz_first_columns) {
      const double d = (trajectory.values.row(i).segment(c, 3) - trajectory.values.row(i - 1).segment(c, 3)).norm();
      if (d / dt > speed_threshold) return i - 1;
    }
  }
  return -1;
}

bool displaced(const Eigen::MatrixXd& values, int reference, int i, const std::vector<int>& xyz_first_columns,
               double distance) {
  for (int c : xyz_first_columns)
    if ((values.row(i).segment(c, 3) - values.row(reference).segment(c, 3)).squaredNorm() > distance * distance)
      return true;
  return false;
}

int backdate_onset(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& values, int reference, int detected,
                   const std::vector<int>& xyz_first_columns, const TrainOptions& options) {
  int p = detected;  // the first row at or after time(j) - onset_backdate_window_s (moves back with j)
  for (int j = detected; j > reference; --j) {
    while (p > reference && time_s(p - 1) >= time_s(j) - options.onset_backdate_window_s - 1e-9) --p;
    if (!displaced(values, std::min(p, j), j, xyz_first_columns, options.onset_backdate)) return j;
  }
  return reference;
}

int detect_onset_displacement(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& values, int n_rows,
                              const std::vector<int>& xyz_first_columns, const TrainOptions& options, int from) {
  if (xyz_first_columns.empty() || !(options.onset_displacement > 0.0)) return -1;
  int reference = std::max(from, 0);
  for (int i = reference + 1; i < n_rows; ++i) {
    while (reference < i && time_s(reference) < time_s(i) - options.onset_window_s - 1e-9) ++reference;
    if (displaced(values, reference, i, xyz_first_columns, options.onset_displacement))
      return backdate_onset(time_s, values, reference, i, xyz_first_columns, options);
  }
  return -1;
}

int detect_onset(const core::Trajectory& trajectory, const std::vector<int>& xyz_first_columns,
                 const TrainOptions& options) {
  if (options.onset_displacement > 0.0)
    return detect_onset_displacement(trajectory.time_s, trajectory.values, trajectory.n_samples(), xyz_first_columns,
                                     options);
  return detect_onset(trajectory, xyz_first_columns, options.onset_speed);
}

double alignment_cost(const TaskModel& task, double alpha, const Eigen::VectorXd& t_rel_s,
                      const Eigen::MatrixXd& values, int n_rows, Eigen::Ref<Eigen::VectorXd> scratch) {
  double cost = 0.0;
  const auto n_signals = static_cast<Eigen::Index>(task.promps.size());
  // every signal of a library shares one basis: evaluate it once per observation
  const Basis& basis = task.promps.front().basis;
  for (int i = 0; i < n_rows; ++i) {
    basis.evaluate(phase_of(task, alpha, t_rel_s(i)), scratch);
    for (Eigen::Index s = 0; s < n_signals; ++s)
      cost += std::abs(values(i, s) - scratch.dot(task.promps[static_cast<std::size_t>(s)].mean_w));
  }
  return n_rows > 0 ? cost / static_cast<double>(n_rows * n_signals) : 0.0;
}

double likelihood_cost(const TaskModel& task, double alpha, const Eigen::VectorXd& t_rel_s,
                       const Eigen::MatrixXd& values, int n_rows, TaskPosterior& posterior, double noise_scale,
                       const std::vector<int>& columns, int stride) {
  const std::size_t n_cols = columns.empty() ? task.promps.size() : columns.size();
  for (std::size_t c = 0; c < n_cols; ++c) {
    const std::size_t s = columns.empty() ? c : static_cast<std::size_t>(columns[c]);
    reset(task.promps[s], posterior.signals[s]);
  }
  double nll = 0.0;
  int n_scored = 0;
  Observation o;
  for (int i = 0; i < n_rows; i += std::max(stride, 1)) {
    o.phase = phase_of(task, alpha, t_rel_s(i));
    ++n_scored;
    for (std::size_t c = 0; c < n_cols; ++c) {
      const std::size_t s = columns.empty() ? c : static_cast<std::size_t>(columns[c]);
      const ProMP& prior = task.promps[s];
      Posterior& p = posterior.signals[s];
      // predictive distribution of this observation given the ones before: N(h^T mean, |S^T h|^2 + r)
      prior.basis.evaluate(o.phase, p.h);
      p.f.noalias() = p.cov_sqrt.transpose() * p.h;
      o.noise_var = noise_scale * prior.obs_noise_var;
      const double var = p.f.squaredNorm() + o.noise_var;
      const double e = values(i, static_cast<Eigen::Index>(s)) - p.h.dot(p.mean_w);
      nll += 0.5 * (e * e / var + std::log(var));
      o.value = values(i, static_cast<Eigen::Index>(s));
      condition(prior, p, o);
    }
  }
  return n_scored > 0 ? nll / static_cast<double>(n_scored * static_cast<int>(n_cols)) : 0.0;
}


double estimate_alpha(const TaskModel& task, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                      int n_rows, const RecognitionOptions& options, bool* at_bound, RecognitionWorkspace* workspace) {
  RecognitionWorkspace local;
  if (!workspace) {
    local.posterior = make_task_posterior(task);
    local.phi.resize(task.promps.front().basis.n_basis);
    workspace = &local;
  }
  Eigen::VectorXd& scratch = workspace->phi;
  TaskPosterior& posterior = workspace->posterior;
  const bool likelihood = options.continuous_alpha && options.criterion == AlphaCriterion::kLikelihood;
  auto mean_distance = [&](double alpha) { return alignment_cost(task, alpha, t_rel_s, values, n_rows, scratch); };
  const SpeedPrior prior = speed_prior(task, options);
  auto cost = [&](double alpha) {
    return likelihood ? speed_likelihood_cost(task, alpha, t_rel_s, values, n_rows, posterior, options, prior)
                      : mean_distance(alpha);
  };
  // S18: the demonstrations' own speed factors
  double best_alpha = 1.0, best_cost = std::numeric_limits<double>::infinity();
  for (double a : task.alphas) {
    const double c = cost(a);
    if (c < best_cost) best_cost = c, best_alpha = a;
  }
  if (at_bound) *at_bound = false;
  if (!options.continuous_alpha || n_rows == 0) return best_alpha;
  // continuous: log grid, then golden-section between the neighbours of the best grid point
  const int n = std::max(options.alpha_grid, 3);
  const double log_min = std::log(options.alpha_min), log_max = std::log(options.alpha_max);
  auto grid = [&](int i) { return std::exp(log_min + (log_max - log_min) * i / (n - 1)); };
  auto grid_search = [&](auto&& f, double* best) {
    int best_i = 0;
    *best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double c = f(grid(i));
      if (c < *best) *best = c, best_i = i;
    }
    return best_i;
  };
  double grid_best = 0.0;
  const int best_i = grid_search(cost, &grid_best);
  double refined_cost = 0.0;
  const double refined = golden_section(cost, grid(std::max(best_i - 1, 0)), grid(std::min(best_i + 1, n - 1)), 42,
                                        &refined_cost);
  if (std::min(refined_cost, grid_best) < best_cost) {
    best_alpha = refined_cost <= grid_best ? refined : grid(best_i);
    if (at_bound) *at_bound = best_i == 0 || best_i == n - 1;
  }
  if (likelihood && prior.var == 0.0) {
    // (with a prior on alpha the edges are what it rules out)
    // the sequential likelihood can hold an interior local minimum near the demonstrated speeds for a motion far
    // outside the range; the mean distance does not: when it puts the speed on an edge, and fits there at least
    // twice as well as at the likelihood's choice, report that edge
    double edge_cost = 0.0;
    const int edge = grid_search(mean_distance, &edge_cost);
    if ((edge == 0 || edge == n - 1) && edge_cost < 0.5 * mean_distance(best_alpha)) {
      if (at_bound) *at_bound = true;
      best_alpha = grid(edge);
    }
  }
  return best_alpha;
}

Recognition recognise(const TaskLibrary& library, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                      int n_rows, const RecognitionOptions& options) {
  RecognitionWorkspace workspace = make_workspace(library);
  Recognition r;
  recognise(library, t_rel_s, values, n_rows, options, workspace, r);
  return r;
}

void recognise(const TaskLibrary& library, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
               int n_rows, const RecognitionOptions& options, RecognitionWorkspace& workspace, Recognition& r) {
  r.task = -1;
  r.alpha = 1.0;
  r.alpha_at_bound = false;
  r.confidence = 0.0;
  if (library.tasks.empty() || n_rows <= 0) return;
  r.task_costs.resize(library.tasks.size());
  // S17 with the speed of S18: each task at its best demonstrated speed factor
  for (std::size_t k = 0; k < library.tasks.size(); ++k) {
    workspace.alphas[k] = best_demonstrated_alpha(library.tasks[k], t_rel_s, values, n_rows, workspace.phi);
    r.task_costs[k] = alignment_cost(library.tasks[k], workspace.alphas[k], t_rel_s, values, n_rows, workspace.phi);
  }
  const auto best = static_cast<int>(std::min_element(r.task_costs.begin(), r.task_costs.end()) - r.task_costs.begin());
  r.task = best;
  double runner_up = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < r.task_costs.size(); ++k)
    if (static_cast<int>(k) != best) runner_up = std::min(runner_up, r.task_costs[k]);
  r.confidence = std::isfinite(runner_up) && runner_up > 0.0 ? (runner_up - r.task_costs[best]) / runner_up : 1.0;
  const TaskModel& task = library.tasks[static_cast<std::size_t>(best)];
  r.alpha = options.continuous_alpha
                ? estimate_alpha(task, t_rel_s, values, n_rows, options, &r.alpha_at_bound, &workspace)
                : workspace.alphas[static_cast<std::size_t>(best)];
  r.cost = alignment_cost(task, r.alpha, t_rel_s, values, n_rows, workspace.phi);
  r.duration_s = task.mean_duration_s / r.alpha;
  r.phase = phase_of(task, r.alpha, t_rel_s(n_rows - 1));
}

}  // namespace prescient::promp
