// apps/prescient/cmd_predict.cpp: `prescient predict` — recognise a partial motion and predict its continuation.
#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/promp/model_io.hpp"

namespace prescient::cli {
namespace {

// the most samples predict writes: an hour at 1 kHz
constexpr double kMaxPredictedSamples = 3.6e6;

}  // namespace

void register_predict(CLI::App& app) {
  struct Args {
    std::string model, input, out = "prediction.csv";
    double observe_s = -1.0, fraction = 0.5, horizon_s = -1.0;
    DatasetArgs dataset;
    promp::RecognitionOptions recognition;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "predict",
      "recognise the task and speed of the first part of a motion (S17, S18), condition the task's ProMPs on\n"
      "every observed sample (S20-S22) and write the predicted continuation with its +-1 sigma band as CSV\n"
      "(columns time, <signal>, <signal>_std; time since the motion started). Prints task, alpha, confidence.");
  cmd->add_option("-m,--model", a->model, "model file written by 'prescient train'")->required();
  cmd->add_option("input", a->input, "a recording: pN.csv of a dataset folder, or a time,<signal>... CSV")->required();
  cmd->add_option("--observe", a->observe_s, "seconds observed from the start (overrides --fraction)")
      ->check(motion_seconds());
  cmd->add_option("--fraction", a->fraction, "fraction of the recording observed")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--horizon", a->horizon_s, "seconds predicted after the last observation (default: to the "
                                             "estimated end of the motion)")
      ->check(motion_seconds());
  cmd->add_option("-o,--out", a->out, "CSV to write")->capture_default_str();
  add_dataset_options(*cmd, a->dataset);
  add_recognition_options(*cmd, a->recognition);
  cmd->callback([a] {
    const promp::TaskLibrary library = promp::load_library(a->model);
    const core::Trajectory input = core::select(io::load_recording(a->input, a->dataset.load_options()), library.tasks.front().signals);
    const Eigen::VectorXd t_rel = input.time_s.array() - input.time_s(0);
    const double t_obs = a->observe_s >= 0.0 ? a->observe_s : a->fraction * input.duration_s();
    int n_obs = 0;
    while (n_obs < input.n_samples() && t_rel(n_obs) <= t_obs + 1e-9) ++n_obs;
    if (n_obs < 1) throw core::InputError(a->input, "nothing observed: raise --observe or --fraction");
    const promp::Recognition r = promp::recognise(library, t_rel, input.values, n_obs, a->recognition);
    const promp::TaskModel& task = library.tasks[static_cast<std::size_t>(r.task)];
    promp::TaskPosterior posterior = promp::make_task_posterior(task);
    promp::condition_rows(task, posterior, r.alpha, t_rel, input.values, 0, n_obs);
    const double t_last = t_rel(n_obs - 1);
    const double t_stop = a->horizon_s > 0.0 ? t_last + a->horizon_s : std::max(r.duration_s, t_last);
    const double dt = input.n_samples() > 1 ? input.duration_s() / (input.n_samples() - 1) : 0.01;
    // every bound is checked (the recording and the horizon span at most an hour, the rate at most 10 kHz): the
    // count is too, before anything is allocated
    const double samples = std::max(1.0, std::floor((t_stop - t_last) / std::max(dt, 1.0 / core::kMaxRateHz)));
    if (samples > kMaxPredictedSamples)
      throw core::InputError(a->input, fmt::format("{:.3g} s predicted at its {:.3g} s spacing is {:.3g} samples, "
                                                   "more than {:.3g}: lower --horizon",
                                                   t_stop - t_last, dt, samples, kMaxPredictedSamples));
    const int n_out = static_cast<int>(samples);
    Eigen::VectorXd times(n_out);
    for (int i = 0; i < n_out; ++i) times(i) = t_last + (i + 1) * dt;
    Eigen::MatrixXd mean, std;
    promp::predict(task, posterior, r.alpha, times, mean, &std);
    core::Trajectory out;
    out.source = a->out;
    out.time_s = times;
    out.values.resize(n_out, 2 * mean.cols());
    for (Eigen::Index s = 0; s < mean.cols(); ++s) {
      out.values.col(2 * s) = mean.col(s);
      out.values.col(2 * s + 1) = std.col(s);
      out.names.push_back(task.signals[static_cast<std::size_t>(s)]);
      out.names.push_back(task.signals[static_cast<std::size_t>(s)] + "_std");
      out.units.push_back(task.units[static_cast<std::size_t>(s)]);
      out.units.push_back(task.units[static_cast<std::size_t>(s)]);
    }
    io::write_csv(a->out, out);
    std::printf("task=%s\nalpha=%.4f%s\nduration_s=%.3f\nphase=%.3f\nconfidence=%.3f\nobserved_s=%.3f\n",
                task.name.c_str(), r.alpha, r.alpha_at_bound ? " (at the edge of the searched range)" : "",
                r.duration_s, r.phase, r.confidence, t_last);
    std::fprintf(stderr, "wrote %s (%d samples)\n", a->out.c_str(), n_out);
  });
}

}  // namespace prescient::cli
