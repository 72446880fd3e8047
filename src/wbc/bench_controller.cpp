// wbc/bench_controller.cpp: timing the controller QP, the control step and simulated ticks on a shipped motion.
#include "prescient/wbc/bench_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

#include "prescient/io/dataset.hpp"
#include "prescient/sim/camera.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::wbc {

core::Trajectory benchmark_motion() {
  io::LoadOptions options;
  options.format = io::DatasetFormat::kPaper;
  for (core::Motion& m : io::load_task_folder(
           std::string(PRESCIENT_DATA_DIR) + "/generated/multiple_tasks/test/robot/box_place_container", options)) {
    if (m.id == "1") return std::move(m.trajectory);
  }
  throw std::runtime_error("benchmark motion box_place_container/1 not found");
}

std::vector<QpProblem> record_controller_qps(const core::Trajectory& reference) {
  sim::Plant plant;
  WholeBodyController controller(plant.model());
  std::vector<QpProblem> problems;
  SimulationOptions options;
  options.on_tick = [&problems](const QpProblem& p, const QpResult&, ControlStatus) { problems.push_back(p); };
  simulate(reference, plant, controller, options);
  return problems;
}

std::vector<core::BenchRecord> run_controller_benchmarks(bool quick) {
  std::vector<core::BenchRecord> out;
  const core::Trajectory motion = benchmark_motion();
  const std::vector<QpProblem> problems = record_controller_qps(motion);
  const int n_qp = problems.front().n, m_qp = problems.front().m;
  const int passes = quick ? 1 : 10;
  const int reps = passes * static_cast<int>(problems.size());

  // the QP alone, warm-started along the sequence as the controller runs it, and cold
  QpWorkspace workspace = make_qp_workspace(n_qp, m_qp);
  QpResult result = make_qp_result(n_qp, m_qp);
  QpOptions warm = ControllerConfig::default_qp_options();
  warm.time_budget_us = 0.0;
  QpOptions cold = warm;
  cold.warm_start = false;
  std::size_t k = 0;
  const std::string shape = fmt::format("n {}, m {}", n_qp, m_qp);
  out.push_back(core::measure("wbc_qp_warm", reps, [&] {
    solve_qp(problems[k], warm, workspace, result);
    k = (k + 1) % problems.size();
  }, 10, "the controller's QP (" + shape + "), warm-started along box_place_container/1's 634 ticks"));
  k = 0;
  out.push_back(core::measure("wbc_qp_cold", reps, [&] {
    solve_qp(problems[k], cold, workspace, result);
    k = (k + 1) % problems.size();
  }, 10, "the same QPs, each from scratch"));

  // the whole control step on the commanded state: kinematics, Jacobians, QP build and solve, integration
  {
    sim::Plant plant;
    WholeBodyController controller(plant.model());
    controller.reset(plant.data());
    const core::Trajectory ref = core::resample_uniform(motion, 100.0);
    const ReferenceColumns columns = reference_columns(core::SignalLayout(ref.names, ref.units, ref.source));
    const sim::JointVector home = plant.home_joint_positions_rad();
    std::vector<ControlReference> targets(static_cast<std::size_t>(ref.n_samples()));
    const Eigen::RowVectorXd zero = Eigen::RowVectorXd::Zero(ref.n_signals());
    for (int i = 0; i < ref.n_samples(); ++i) reference_from_row(columns, ref.values.row(i), zero, home, targets[static_cast<std::size_t>(i)]);
    // the lead-in: settle on the first sample before timing
    for (int i = 0; i < 100; ++i) controller.step(targets.front());
    std::size_t t = 0;
    out.push_back(core::measure("wbc_control_step", passes * ref.n_samples(), [&] {
      controller.step(targets[t]);
      t = (t + 1) % targets.size();
    }, 10, "one 100 Hz controller tick: MuJoCo kinematics + Jacobians, QP build, solve, integration"));
  }

  // simulated 10 ms ticks: the controller and 10 physics steps, without and with rendering
  for (const bool render : {false, true}) {
    sim::Plant plant;
    WholeBodyController controller(plant.model());
    SimulationOptions options;
    std::unique_ptr<sim::CameraRenderer> renderer;
    std::vector<double> tick_us;
    auto last = std::chrono::steady_clock::now();
    options.on_tick = [&](const QpProblem&, const QpResult&, ControlStatus) {
      const auto now = std::chrono::steady_clock::now();
      tick_us.push_back(std::chrono::duration<double, std::micro>(now - last).count());
      last = now;
    };
    if (render) {
      renderer = std::make_unique<sim::CameraRenderer>(plant.model());
      const int head = renderer->camera_id("head_camera"), external = renderer->camera_id("external_camera");
      options.on_frame = [&renderer, head, external](sim::Plant& p) {
        renderer->render(p.data(), head);
        renderer->render(p.data(), external);
      };
    }
    const core::Trajectory played = quick ? core::slice(motion, 0, 100) : motion;
    const SimulationReport r = simulate(played, plant, controller, options);
    tick_us.erase(tick_us.begin());
    std::sort(tick_us.begin(), tick_us.end());
    core::BenchRecord rec;
    rec.name = render ? "sim_tick_render_2cams" : "sim_tick";
    rec.n = static_cast<int>(tick_us.size());
    rec.median_us = tick_us[tick_us.size() / 2];
    rec.p99_us = tick_us[std::min(tick_us.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(tick_us.size())))];
    rec.note = fmt::format("10 ms of simulation (control + 10 physics steps{}): {:.1f}x real time over {:.1f} s",
                           render ? ", both cameras 320x240 at 30 fps" : "", r.simulated_s / r.wall_s, r.simulated_s);
    out.push_back(std::move(rec));
  }
  return out;
}

}  // namespace prescient::wbc
