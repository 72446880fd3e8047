// promp/task_library.hpp: a task = one ProMP per signal plus its speed factors; a library = the learned tasks.
#pragma once

#include <string>
#include <vector>

#include "prescient/core/signal_layout.hpp"
#include "prescient/core/trajectory.hpp"
#include "prescient/promp/promp.hpp"

namespace prescient::promp {

// one learned task (paper §III-B: "each task is associated with a set of ProMPs")
struct TaskModel {
  std::string name;
  std::vector<std::string> signals;  // (N) signal names, the same for every task of a library
  std::vector<std::string> units;    // (N)
  std::vector<ProMP> promps;         // (N) one per signal
  double mean_duration_s = 0.0;      // mean demonstration duration T
  std::vector<double> alphas;        // S_alpha_k of S18: T / T_i of each demonstration
  int n_demos = 0;
  double onset_delay_s = 0.0;        // mean time from a demonstration's start to its motion onset (TrainOptions'
                                     // rule: detect_onset_displacement, or the first sample where a hand moves
                                     // faster than onset_speed), over the demonstrations where one is found
};


// how a library is learned
struct TrainOptions {
  Basis basis;                // K and width shared by every ProMP
  double obs_noise_rel = 0.02;  // observation noise std as a fraction of each signal's spread in the demos
  double obs_noise_min = 1e-4;  // floor of the observation noise std, in the signal's unit
  double onset_speed = 0.10;    // hand speed [m/s] that marks a motion's onset (S17: "the derivative of the
                                // observed end-effector trajectories exceeds a given threshold"); only used when
                                // onset_displacement is 0 (the per-sample rule: slow reaches, 0.06-0.15 m/s at
                                // their peak, cross it late, on a noise spike, or never)
  double onset_displacement = 0.02;  // [m] > 0: the onset rule by displacement (detect_onset_displacement): a hand
  double onset_window_s = 1.0;       // further than this from where it was onset_window_s earlier marks a motion;
  double onset_backdate = 0.004;     // the onset is back-dated to the last sample where no hand had moved more
  double onset_backdate_window_s = 0.2;  // than onset_backdate [m] in the onset_backdate_window_s before it (a
                                     // mean speed of 0.02 m/s: still at rest; where the motion really began)
};

// the learned tasks; immutable once trained, shared by every run
struct TaskLibrary {
  std::vector<TaskModel> tasks;
  TrainOptions options;

  int n_signals() const { return tasks.empty() ? 0 : static_cast<int>(tasks.front().signals.size()); }
  // index of a task by name, -1 when absent
  int find(const std::string& name) const;
};

// what the library's signals are (kinds, hand groups, units), validated: the one layout the compensator, the
// robot and the experiments take from a library. Throws core::InputError naming `source` on an invalid one.
core::SignalLayout signal_layout(const TaskLibrary& library, const std::string& source = "the task library");

// learns one task from its demonstrations (each motion's samples mapped to phase (t - t_first) / duration)
TaskModel train_task(const std::string& name, const std::vector<const core::Motion*>& demos,
                     const TrainOptions& options);

// learns a library: one task per distinct Motion::task (sorted by name). Every motion must carry the same
// signals; throws core::InputError naming the offending recording otherwise.
TaskLibrary train(const std::vector<core::Motion>& motions, const TrainOptions& options);

// the conditioned state of every signal of one task
struct TaskPosterior {
  std::vector<Posterior> signals;  // (N)
  Eigen::VectorXd scratch;         // (K)
};

// a posterior per signal, equal to the prior
TaskPosterior make_task_posterior(const TaskModel& task);
// back to the prior, no allocation
void reset(const TaskModel& task, TaskPosterior& posterior);

// phase of a time since the motion started: v = alpha * t / T, clamped to [0, 1]
double phase_of(const TaskModel& task, double alpha, double t_rel_s);

// conditions every signal on rows [first, last) of an observed window (times since motion start, values
// (n x N)) with the model's observation noise times noise_scale; returns the number of rejected values
int condition_rows(const TaskModel& task, TaskPosterior& posterior, double alpha, const Eigen::VectorXd& t_rel_s,
                   const Eigen::MatrixXd& values, int first, int last, double noise_scale = 1.0);

// posterior mean (and std when given) of every signal at the given times since motion start (n x N)
void predict(const TaskModel& task, const TaskPosterior& posterior, double alpha, const Eigen::VectorXd& t_rel_s,
             Eigen::MatrixXd& mean, Eigen::MatrixXd* std = nullptr);

}  // namespace prescient::promp
