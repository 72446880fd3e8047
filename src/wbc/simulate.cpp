// wbc/simulate.cpp: a reference trajectory played through the robot's tick, with the no-fall, no-slide and
// tracking figures.
#include "prescient/wbc/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "prescient/core/error.hpp"

namespace prescient::wbc {

namespace {

// the delayed command on the reference's grid, checked to carry the same signals
Eigen::MatrixXd delayed_on_grid(const core::Trajectory& delayed, const core::Trajectory& reference) {
  delayed.validate();
  if (delayed.names != reference.names)
    throw core::InputError(delayed.source, "the delayed command's signals differ from the reference's");
  return core::resample(delayed, reference.time_s).values;
}

// the sole frames' positions (left, right)
std::array<Eigen::Vector3d, 2> soles(const sim::Plant& plant) {
  return {plant.foot_pose_world(sim::Side::kLeft).position_world_m,
          plant.foot_pose_world(sim::Side::kRight).position_world_m};
}

// the margin of the measured ZMP (both feet's centre of pressure) in the polygon; -1 without contact
double cop_margin(const sim::Plant& plant, const SupportPolygon& polygon) {
  const sim::FootContact l = plant.foot_contact(sim::Side::kLeft), r = plant.foot_contact(sim::Side::kRight);
  const double normal = l.normal_force_n + r.normal_force_n;
  if (!(normal > 0.0)) return -1.0;
  return polygon.margin_m(((l.normal_force_n * l.cop_world_m + r.normal_force_n * r.cop_world_m) / normal).head<2>());
}

// the simulated trajectory's columns (the reference's, the joints it lacks, com_margin_m and the foot slides) on the
// reference's grid; returns the probe of the lacking joints
SignalProbe start_actual(const std::string& source, const core::Trajectory& ref, const RobotModel& model,
                         const sim::Plant& plant, const WholeBodyController& controller, core::Trajectory& actual) {
  actual.source = source + " (simulated)";
  actual.time_s = ref.time_s;
  actual.names = ref.names;
  actual.units = ref.units.empty() ? std::vector<std::string>(ref.names.size()) : ref.units;
  std::vector<std::string> lacking;
  for (int j = 0; j < sim::kJointCount; ++j)
    if (model.columns().joint[static_cast<std::size_t>(j)] < 0) lacking.emplace_back(sim::kJointNames[j]);
  for (const std::string& name : lacking) actual.names.push_back(name), actual.units.emplace_back("rad");
  for (const char* name : {"com_margin_m", "l_foot_slide_m", "r_foot_slide_m"})
    actual.names.emplace_back(name), actual.units.emplace_back("m");
  actual.values.setZero(ref.n_samples(), static_cast<Eigen::Index>(actual.names.size()));
  return SignalProbe(plant, robot_layout(plant, controller, core::SignalLayout(lacking, {}, "the robot's other joints")));
}

// one row of the simulated trajectory after a tick
void record_sample(const TickOutput& out, const SignalProbe& lacking_probe, const RobotData& data,
                   const SupportPolygon& polygon, Eigen::VectorXd& lacking_values,
                   Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> row) {
  const auto n_signals = out.actual.size();
  row.head(n_signals) = out.actual.transpose();
  lacking_probe.measure(data.plant, lacking_values);
  row.segment(n_signals, lacking_values.size()) = lacking_values.transpose();
  const Eigen::Index diag = n_signals + lacking_values.size();
  row(diag) = polygon.margin_m(data.plant.com_world_m().head<2>());
  const std::array<Eigen::Vector3d, 2> now = soles(data.plant);
  for (std::size_t f = 0; f < 2; ++f)
    row(diag + 1 + static_cast<Eigen::Index>(f)) = (now[f] - data.foot_start[f]).head<2>().norm();
}

}  // namespace

SimulationReport simulate(const core::Trajectory& reference_in, sim::Plant& plant, WholeBodyController& controller,
                          const SimulationOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  reference_in.validate();
  if (reference_in.n_samples() < 2) throw core::InputError(reference_in.source, "a reference needs at least 2 samples");
  const double dt = controller.config().period_s;

  SimulationReport report;
  report.reference = core::resample_uniform(reference_in, 1.0 / dt);
  const core::Trajectory& ref = report.reference;
  const int n = ref.n_samples(), n_signals = ref.n_signals();
  const Eigen::MatrixXd delayed = options.delayed ? delayed_on_grid(*options.delayed, ref) : Eigen::MatrixXd();

  const RobotModel model(plant, controller, core::SignalLayout(ref.names, ref.units, reference_in.source),
                         options.tick);
  RobotData data(model, plant, controller);
  TickOutput out = make_tick_output(model);

  // the output columns: the reference's, the joints it lacks, the diagnostics
  const SignalProbe lacking_probe = start_actual(reference_in.source, ref, model, plant, controller, report.actual);
  Eigen::VectorXd lacking_values(lacking_probe.size());
  const SupportPolygon& polygon = controller.support_polygon();
  const int r_hand_site = plant.site_id("r_hand_site"), l_hand_site = plant.site_id("l_hand_site");
  const int settle_ticks = static_cast<int>(std::lround(options.settle_s / dt));
  const int lead_ticks = std::max(1, static_cast<int>(std::lround(options.tick.engage_s / dt)));
  const int hold_ticks = static_cast<int>(std::lround(options.hold_s / dt));
  const int total_ticks = settle_ticks + lead_ticks + n + hold_ticks;
  const double frame_period_s = options.frame_rate_hz > 0.0 ? 1.0 / options.frame_rate_hz : 0.0;
  double next_frame_s = 0.0, next_progress_s = 1.0, r_sq = 0.0, l_sq = 0.0;
  report.min_cop_margin_m = data.min_com_margin_m;
  Eigen::VectorXd desired(n_signals), delayed_now(n_signals);

  for (int tick_index = 0; tick_index < total_ticks; ++tick_index) {
    const int lead_tick = tick_index - settle_ticks;
    const int sample = lead_tick - lead_ticks;  // reference row played at this tick (row 0 during the lead-in)
    const int row = std::clamp(sample, 0, n - 1);
    desired = ref.values.row(row).transpose();
    if (options.delayed) delayed_now = delayed.row(row).transpose();
    TickInput in;
    in.now_s = tick_index * dt;
    in.commands_alive = lead_tick >= 0;
    in.since_last_command_s = in.commands_alive ? 0.0 : 1e9;
    in.desired = &desired;
    in.delayed = options.delayed ? &delayed_now : nullptr;
    if (lead_tick == 0) {  // the slide is measured from the lead-in on (the settling is not the motion's)
      data.foot_start = soles(plant);
      data.max_foot_slide_m = data.max_foot_lift_m = 0.0;
    }
    tick(model, data, in, out);
    if (options.on_tick) options.on_tick(controller.problem(), controller.result(), out.status);
    if (options.on_frame && frame_period_s > 0.0 && plant.time_s() + 1e-9 >= next_frame_s) {
      options.on_frame(plant);
      next_frame_s += frame_period_s;
    }
    if (lead_tick >= 0) report.min_cop_margin_m = std::min(report.min_cop_margin_m, cop_margin(plant, polygon));

    if (sample >= 0 && sample < n) {
      record_sample(out, lacking_probe, data, polygon, lacking_values, report.actual.values.row(sample));
      const double r_err = (plant.site_pose_world(r_hand_site).position_world_m - data.target.right_hand_m).norm();
      const double l_err = (plant.site_pose_world(l_hand_site).position_world_m - data.target.left_hand_m).norm();
      r_sq += r_err * r_err;
      l_sq += l_err * l_err;
      report.right_hand_max_m = std::max(report.right_hand_max_m, r_err);
      report.left_hand_max_m = std::max(report.left_hand_max_m, l_err);
    }
    if (options.on_progress && plant.time_s() >= next_progress_s) {
      options.on_progress(plant.time_s(), total_ticks * dt);
      next_progress_s += 1.0;
    }
  }
  report.right_hand_rms_m = std::sqrt(r_sq / n);
  report.left_hand_rms_m = std::sqrt(l_sq / n);
  report.min_com_margin_m = data.min_com_margin_m;
  report.max_foot_slide_m = data.max_foot_slide_m;
  report.max_foot_lift_m = data.max_foot_lift_m;
  report.falls = static_cast<int>(data.falls);
  report.fell = data.falls > 0;
  report.plant_unstable_steps = static_cast<int>(data.plant_unstable_steps);
  report.safety = data.safety_counters();
  report.counters = controller.counters();
  report.control_ticks = total_ticks;
  report.simulated_s = plant.time_s();
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return report;
}

}  // namespace prescient::wbc
