// engine_consumer: load a task library, play one of its tasks' mean motion as an operator 0.4 s away, print what
// the compensator tells the robot to do. Usage: engine_consumer MODEL.json
#include <algorithm>
#include <cstdio>
#include <exception>
#include <vector>

#include "prescient/compensate/compensator.hpp"
#include "prescient/promp/model_io.hpp"

namespace pc = prescient::compensate;
namespace pp = prescient::promp;

int main(int argc, char** argv) try {
  if (argc != 2) return std::fprintf(stderr, "usage: engine_consumer MODEL.json\n"), 2;
  const pp::TaskLibrary library = pp::load_library(argv[1]);
  const pp::TaskModel& task = library.tasks.front();
  // the operator's motion: the task's mean over its mean duration, 1 s of rest on each side, 100 Hz
  const double rest_s = 1.0, tau_f_s = 0.4, tick_s = 0.01;
  const int n = static_cast<int>((task.mean_duration_s + 2 * rest_s) / tick_s);
  Eigen::VectorXd t_rel(n);
  for (int i = 0; i < n; ++i) t_rel(i) = i * tick_s - rest_s;
  Eigen::MatrixXd motion;
  pp::predict(task, pp::make_task_posterior(task), 1.0, t_rel, motion);  // (n x N), clamped at both ends

  pc::CompensatorConfig config;
  config.backward_delay_s = 0.4;  // tau_b: what the robot's video takes back to the operator
  const pc::Compensator compensator(library, config);
  pc::CompensatorState state = compensator.make_state(motion.row(0).transpose());
  pc::TickOutput out = compensator.make_output();
  const int lag = static_cast<int>(tau_f_s / tick_s);  // each command arrives tau_f after it was captured
  std::printf("task '%s', %d signals; %s: the delayed command, the reference sent, the operator's command at\n"
              "t + tau_b (what the reference should anticipate)\n",
              task.name.c_str(), compensator.n_signals(), task.signals.front().c_str());
  for (int i = 0; i < n; ++i) {
    std::vector<pc::CommandPacket> arrived;
    if (i >= lag) {
      pc::CommandPacket p;
      p.stamp_s = (i - lag) * tick_s;
      p.sequence = static_cast<std::uint64_t>(i - lag);
      p.n_signals = compensator.n_signals();
      for (int k = 0; k < p.n_signals; ++k) p.reference[k] = motion(i - lag, k);
      arrived.push_back(p);
    }
    compensator.step(state, arrived, i * tick_s, out);
    if (i % 50 == 0 && out.valid) {
      const int ahead = std::min(n - 1, i + static_cast<int>(config.backward_delay_s / tick_s));
      std::printf("t %5.2f s  %-12s  %8.4f  %8.4f  %8.4f  tau_f %.2f s\n", i * tick_s, pc::mode_name(out.mode),
                  out.delayed(0), out.reference(0), motion(ahead, 0), out.tau_f_s);
    }
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "engine_consumer: %s\n", e.what());
  return 1;
}
