// promp/recognition.hpp: motion onset, task recognition (S17) and time modulation (S18 and a continuous search).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "prescient/promp/task_library.hpp"

namespace prescient::promp {

// what the continuous speed-factor search minimises
enum class AlphaCriterion {
  kMeanDistance,  // the paper's S18 distance to the prior mean, searched continuously
  kLikelihood,    // minus the log-likelihood of the observations under the ProMP, each observation predicted by
                  // the posterior conditioned on the ones before it (accounts for the learned variability)
};

// how recognition and time modulation search
struct RecognitionOptions {
  AlphaCriterion criterion = AlphaCriterion::kLikelihood;
  double alpha_min = 0.5;         // continuous search range of alpha = T / T_observed
  double alpha_max = 2.0;
  int alpha_grid = 41;            // log-spaced grid points before golden-section refinement
  bool continuous_alpha = true;   // false: the paper's S18 (alpha among the demonstrations' S_alpha_k only)
  double likelihood_noise_scale = 16.0;  // observation noise variance of the likelihood criterion, times the prior's
  std::vector<int> alpha_columns;  // signals the speed search scores (empty: all), e.g. the hands only
  int alpha_stride = 1;            // score every alpha_stride-th observation in the speed search
  double alpha_prior_scale = 1.0;  // likelihood search: log-normal prior on alpha, std = this x the spread of the
                                   // demonstrations' ln S_alpha_k (MAP estimate); 0 = flat prior (maximum likelihood)
  double alpha_prior_weight = 30.0;  // the prior's weight against the likelihood, as a number of scored terms:
                                    // successive samples at 100 Hz are far from independent, so 1 is too weak
  double alpha_prior_min_log_std = 0.05;  // floor of that spread (a task whose demonstrations share one speed)
};

// what recognition concluded
struct Recognition {
  int task = -1;                  // index in the library
  double alpha = 1.0;             // speed factor alpha
  double duration_s = 0.0;        // estimated total duration T / alpha
  double phase = 0.0;             // phase of the last observation, in [0, 1]
  double confidence = 0.0;        // margin to the runner-up: (cost_2 - cost_1) / cost_2, in [0, 1]; 1 with one task
  bool alpha_at_bound = false;    // the best alpha lies on the edge of the searched range (it may lie outside)
  double cost = 0.0;              // S17 distance of the chosen task (per observation and signal)
  std::vector<double> task_costs; // (n_tasks) best S17/S18 cost of each task
};

// scratch space of recognition, sized once for a library so that recognising allocates nothing
struct RecognitionWorkspace {
  TaskPosterior posterior;       // of the largest task
  Eigen::VectorXd phi;           // (K)
  std::vector<double> alphas;    // (n_tasks)
};
RecognitionWorkspace make_workspace(const TaskLibrary& library);
// the signals the speed search scores by default: every coordinate of the hands (the end-effectors whose speed
// marks the onset), so that tightly learned posture signals do not dominate the likelihood
std::vector<int> default_alpha_columns(const TaskLibrary& library);

// first sample at which the speed of any of the given 3-D position groups (column triples) exceeds the
// threshold [unit/s]; -1 when it never does
int detect_onset(const core::Trajectory& trajectory, const std::vector<int>& xyz_first_columns,
                 double speed_threshold);

// the onset by displacement (TrainOptions::onset_displacement > 0), for rows [0, n_rows) of times (sorted) and
// values: the first row i at which a hand (column triples from xyz_first_columns) is further than
// onset_displacement from its position at the reference row (the first row at or after time(i) - onset_window_s,
// and not before row `from`); returns the back-dated onset (backdate_onset) or -1 when no row qualifies
int detect_onset_displacement(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& values, int n_rows,
                              const std::vector<int>& xyz_first_columns, const TrainOptions& options, int from = 0);
// true when row i is further than distance from row reference on any hand
bool displaced(const Eigen::MatrixXd& values, int reference, int i, const std::vector<int>& xyz_first_columns,
               double distance);
// the last row j in (reference, detected] where no hand had moved more than options.onset_backdate over the
// options.onset_backdate_window_s before j (still at rest: the motion began after it); reference when none is.
// O(detected - reference)
int backdate_onset(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& values, int reference, int detected,
                   const std::vector<int>& xyz_first_columns, const TrainOptions& options);
// the onset of a whole trajectory under a library's rule (displacement, or the speed of detect_onset)
int detect_onset(const core::Trajectory& trajectory, const std::vector<int>& xyz_first_columns,
                 const TrainOptions& options);

// S17/S18 distance between the observations (times since motion start, values n x N) and a task's prior mean
// under speed factor alpha, divided by n*N: sum_n sum_t |y_n(t) - phi(alpha t / T)^T mu_n|
double alignment_cost(const TaskModel& task, double alpha, const Eigen::VectorXd& t_rel_s,
                      const Eigen::MatrixXd& values, int n_rows, Eigen::Ref<Eigen::VectorXd> scratch);

// minus the log-likelihood per observation of the first n_rows observations under a task at speed factor alpha
// (sequential conditioning from the prior; posterior is scratch space of make_task_posterior(task))
double likelihood_cost(const TaskModel& task, double alpha, const Eigen::VectorXd& t_rel_s,
                       const Eigen::MatrixXd& values, int n_rows, TaskPosterior& posterior,
                       double noise_scale = 1.0, const std::vector<int>& columns = {}, int stride = 1);

// the alpha that minimises the alignment cost for a task: over S_alpha_k (S18), then, if continuous, over a
// log grid of [alpha_min, alpha_max] refined by golden-section search
double estimate_alpha(const TaskModel& task, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                      int n_rows, const RecognitionOptions& options, bool* at_bound = nullptr,
                      RecognitionWorkspace* workspace = nullptr);

// a local continuous refinement of alpha by golden-section search in [alpha/(1+range), alpha*(1+range)]
// (iterations evaluations of the criterion); for re-estimating the speed while a motion goes on
double refine_alpha(const TaskModel& task, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                    int n_rows, double alpha, double range, int iterations, const RecognitionOptions& options,
                    RecognitionWorkspace& workspace);

// recognises the task (S17) and its speed (S18) from the first n_rows observations
Recognition recognise(const TaskLibrary& library, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
                      int n_rows, const RecognitionOptions& options);
// the same into a preallocated result with a workspace: no heap allocation once `out.task_costs` has the
// library's size
void recognise(const TaskLibrary& library, const Eigen::VectorXd& t_rel_s, const Eigen::MatrixXd& values,
               int n_rows, const RecognitionOptions& options, RecognitionWorkspace& workspace, Recognition& out);

}  // namespace prescient::promp
