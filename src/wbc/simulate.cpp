// wbc/simulate.cpp: the 100 Hz control loop over the 1 kHz plant, with the no-fall, no-slide and tracking figures.
#include "prescient/wbc/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "prescient/core/error.hpp"
#include "prescient/wbc/signal_probe.hpp"

namespace prescient::wbc {

namespace {

// 3 s² - 2 s³ and its derivative: a smooth blend from 0 to 1
double smoothstep(double s) { return s * s * (3.0 - 2.0 * s); }
double smoothstep_rate(double s) { return 6.0 * s * (1.0 - s); }

}  // namespace

UpperBodyGravityCompensation::UpperBodyGravityCompensation(const mjModel& model) {
  std::size_t k = 0;
  for (int j = 0; j < sim::kJointCount; ++j) {
    const std::string name(sim::kJointNames[j]);
    if (name.find("hip") != std::string::npos || name.find("knee") != std::string::npos ||
        name.find("ankle") != std::string::npos) {
      continue;
    }
    const int joint = mj_name2id(&model, mjOBJ_JOINT, name.c_str());
    if (joint < 0 || k >= dofs_.size()) throw core::InputError("model", "no upper-body joint '" + name + "'");
    dofs_[k++] = model.jnt_dofadr[joint];
  }
  if (k != dofs_.size()) throw core::InputError("model", "not 20 upper-body joints");
}

void UpperBodyGravityCompensation::apply(mjData& data) const {
  for (const int d : dofs_) data.qfrc_applied[d] = data.qfrc_bias[d];
}

ReferenceColumns reference_columns(const core::Trajectory& reference) {
  ReferenceColumns c;
  c.com_x = reference.index("com_x");
  c.com_y = reference.index("com_y");
  c.waist_z = reference.index("waist_z");
  for (int axis = 0; axis < 3; ++axis) {
    const std::string suffix(1, static_cast<char>('x' + axis));
    c.right_hand[axis] = reference.index("right_hand_" + suffix);
    c.left_hand[axis] = reference.index("left_hand_" + suffix);
  }
  for (int j = 0; j < sim::kJointCount; ++j) c.joint[j] = reference.find(sim::kJointNames[j]);
  return c;
}

void reference_from_row(const ReferenceColumns& c, const Eigen::Ref<const Eigen::RowVectorXd>& values,
                        const Eigen::Ref<const Eigen::RowVectorXd>& rates, const sim::JointVector& home_rad,
                        ControlReference& out) {
  out.com_xy_m = {values(c.com_x), values(c.com_y)};
  out.com_xy_m_s = {rates(c.com_x), rates(c.com_y)};
  out.waist_z_m = values(c.waist_z);
  out.waist_z_m_s = rates(c.waist_z);
  for (int axis = 0; axis < 3; ++axis) {
    out.right_hand_m(axis) = values(c.right_hand[axis]);
    out.right_hand_m_s(axis) = rates(c.right_hand[axis]);
    out.left_hand_m(axis) = values(c.left_hand[axis]);
    out.left_hand_m_s(axis) = rates(c.left_hand[axis]);
  }
  for (int j = 0; j < sim::kJointCount; ++j) {
    out.posture_rad(j) = c.joint[j] >= 0 ? values(c.joint[j]) : home_rad(j);
    out.posture_rad_s(j) = c.joint[j] >= 0 ? rates(c.joint[j]) : 0.0;
  }
}

SimulationReport simulate(const core::Trajectory& reference_in, sim::Plant& plant, WholeBodyController& controller,
                          const SimulationOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  reference_in.validate();
  if (reference_in.n_samples() < 2) throw core::InputError(reference_in.source, "a reference needs at least 2 samples");
  const double dt = controller.config().period_s;
  const int steps_per_tick = std::max(1, static_cast<int>(std::lround(dt / plant.timestep_s())));
  const ReferenceColumns columns = reference_columns(reference_in);

  SimulationReport report;
  report.reference = core::resample_uniform(reference_in, 1.0 / dt);
  const core::Trajectory& ref = report.reference;
  const int n = ref.n_samples();
  // rates of change by central differences over +-rate_window ticks (one-sided at the ends)
  Eigen::MatrixXd rates(n, ref.n_signals());
  const int w = std::max(1, options.rate_window_ticks);
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - w), b = std::min(n - 1, i + w);
    rates.row(i) = (ref.values.row(b) - ref.values.row(a)) / (ref.time_s(b) - ref.time_s(a));
  }
  if (!options.feed_forward) rates.setZero();

  // the output columns: the reference's known ones, the joints it lacks, the diagnostics
  std::vector<ColumnSignal> out_signals;
  core::Trajectory& actual = report.actual;
  actual.source = reference_in.source + " (simulated)";
  actual.time_s = ref.time_s;
  for (int col = 0; col < ref.n_signals(); ++col) {
    const ColumnSignal s = column_signal(ref.names[col]);
    if (s.signal == Signal::kUnknown) continue;
    out_signals.push_back(s);
    actual.names.push_back(ref.names[col]);
    actual.units.push_back(ref.units.empty() ? "" : ref.units[col]);
  }
  for (int j = 0; j < sim::kJointCount; ++j) {
    if (columns.joint[j] >= 0) continue;
    out_signals.push_back({Signal::kJoint, j});
    actual.names.emplace_back(sim::kJointNames[j]);
    actual.units.emplace_back("rad");
  }
  const int n_known = static_cast<int>(out_signals.size());
  for (const char* name : {"com_margin_m", "l_foot_slide_m", "r_foot_slide_m"}) {
    actual.names.emplace_back(name);
    actual.units.emplace_back("m");
  }
  actual.values.setZero(n, static_cast<Eigen::Index>(actual.names.size()));

  plant.reset_home();
  controller.reset(plant.data());
  const sim::JointVector home = plant.home_joint_positions_rad();
  const int r_hand_site = plant.site_id("r_hand_site");
  const int l_hand_site = plant.site_id("l_hand_site");
  const SupportPolygon& polygon = controller.support_polygon();
  const UpperBodyGravityCompensation compensation(plant.model());

  const int settle_ticks = static_cast<int>(std::lround(options.settle_s / dt));
  const int lead_ticks = std::max(1, static_cast<int>(std::lround(options.lead_in_s / dt)));
  const int hold_ticks = static_cast<int>(std::lround(options.hold_s / dt));
  const int total_ticks = settle_ticks + lead_ticks + n + hold_ticks;
  const double frame_period_s = options.frame_rate_hz > 0.0 ? 1.0 / options.frame_rate_hz : 0.0;
  double next_frame_s = 0.0;
  double next_progress_s = 1.0;

  const ControlReference home_reference = controller.hold_reference();
  ControlReference target;
  reference_from_row(columns, ref.values.row(0), Eigen::RowVectorXd::Zero(ref.n_signals()), home, target);
  const ControlReference first = target;
  std::array<Eigen::Vector3d, 2> foot_start{plant.foot_pose_world(sim::Side::kLeft).position_world_m,
                                            plant.foot_pose_world(sim::Side::kRight).position_world_m};
  report.min_com_margin_m = polygon.margin_m(plant.com_world_m().head<2>());
  report.min_cop_margin_m = report.min_com_margin_m;
  double r_sq = 0.0, l_sq = 0.0;

  for (int tick = 0; tick < total_ticks; ++tick) {
    const int lead_tick = tick - settle_ticks;
    const int sample = lead_tick - lead_ticks;  // reference row played at this tick (clamped for the hold)
    if (lead_tick < 0) {
      target = home_reference;
    } else if (sample < 0) {
      const double s = static_cast<double>(lead_tick + 1) / lead_ticks;
      const double b = smoothstep(s), rate = smoothstep_rate(s) / options.lead_in_s;
      target.com_xy_m = home_reference.com_xy_m + b * (first.com_xy_m - home_reference.com_xy_m);
      target.com_xy_m_s = rate * (first.com_xy_m - home_reference.com_xy_m);
      target.waist_z_m = home_reference.waist_z_m + b * (first.waist_z_m - home_reference.waist_z_m);
      target.waist_z_m_s = rate * (first.waist_z_m - home_reference.waist_z_m);
      target.right_hand_m = home_reference.right_hand_m + b * (first.right_hand_m - home_reference.right_hand_m);
      target.right_hand_m_s = rate * (first.right_hand_m - home_reference.right_hand_m);
      target.left_hand_m = home_reference.left_hand_m + b * (first.left_hand_m - home_reference.left_hand_m);
      target.left_hand_m_s = rate * (first.left_hand_m - home_reference.left_hand_m);
      target.posture_rad = home_reference.posture_rad + b * (first.posture_rad - home_reference.posture_rad);
      target.posture_rad_s = rate * (first.posture_rad - home_reference.posture_rad);
    } else if (sample < n) {
      reference_from_row(columns, ref.values.row(sample), rates.row(sample), home, target);
    } else {
      reference_from_row(columns, ref.values.row(n - 1), Eigen::RowVectorXd::Zero(ref.n_signals()), home, target);
    }
    if (lead_tick == 0) {
      foot_start = {plant.foot_pose_world(sim::Side::kLeft).position_world_m,
                    plant.foot_pose_world(sim::Side::kRight).position_world_m};
    }

    const ControlStatus status = controller.step(target);
    if (options.on_tick) options.on_tick(controller.problem(), controller.result(), status);
    plant.set_joint_targets_rad(controller.joint_command_rad());
    for (int k = 0; k < steps_per_tick; ++k) {
      if (options.gravity_compensation) compensation.apply(plant.data());
      if (plant.step(1) != sim::PlantStatus::kOk) ++report.plant_unstable_steps;
      const double margin = polygon.margin_m(plant.com_world_m().head<2>());
      report.min_com_margin_m = std::min(report.min_com_margin_m, margin);
      if (options.on_frame && frame_period_s > 0.0 && plant.time_s() + 1e-9 >= next_frame_s) {
        options.on_frame(plant);
        next_frame_s += frame_period_s;
      }
    }
    if (lead_tick >= 0) {
      for (int f = 0; f < 2; ++f) {
        const Eigen::Vector3d d =
            plant.foot_pose_world(f == 0 ? sim::Side::kLeft : sim::Side::kRight).position_world_m - foot_start[f];
        report.max_foot_slide_m = std::max(report.max_foot_slide_m, d.head<2>().norm());
        report.max_foot_lift_m = std::max(report.max_foot_lift_m, std::abs(d.z()));
      }
    }
    if (plant.root_pose_world().position_world_m.z() < 0.35) report.fell = true;
    if (lead_tick >= 0) {
      const sim::FootContact l = plant.foot_contact(sim::Side::kLeft), r = plant.foot_contact(sim::Side::kRight);
      const double normal = l.normal_force_n + r.normal_force_n;
      const double margin =
          normal > 0.0 ? polygon.margin_m(((l.normal_force_n * l.cop_world_m + r.normal_force_n * r.cop_world_m) / normal).head<2>())
                       : -1.0;
      report.min_cop_margin_m = std::min(report.min_cop_margin_m, margin);
    }

    if (sample >= 0 && sample < n) {
      const Eigen::Vector3d com = plant.com_world_m();
      const Eigen::Vector3d r_hand = plant.site_pose_world(r_hand_site).position_world_m;
      const Eigen::Vector3d l_hand = plant.site_pose_world(l_hand_site).position_world_m;
      const sim::JointVector q = plant.joint_positions_rad();
      auto row = actual.values.row(sample);
      for (int c = 0; c < n_known; ++c) {
        const ColumnSignal& s = out_signals[c];
        double v = 0.0;
        switch (s.signal) {
          case Signal::kComX: v = com.x(); break;
          case Signal::kComY: v = com.y(); break;
          case Signal::kComZ: v = com.z(); break;
          case Signal::kWaistZ: v = plant.root_pose_world().position_world_m.z(); break;
          case Signal::kRightHand: v = r_hand(s.index); break;
          case Signal::kLeftHand: v = l_hand(s.index); break;
          case Signal::kJoint: v = q(s.index); break;
          case Signal::kUnknown: break;
        }
        row(c) = v;
      }
      row(n_known) = polygon.margin_m(com.head<2>());
      for (int f = 0; f < 2; ++f) {
        const Eigen::Vector3d d =
            plant.foot_pose_world(f == 0 ? sim::Side::kLeft : sim::Side::kRight).position_world_m - foot_start[f];
        row(n_known + 1 + f) = d.head<2>().norm();
      }
      const double r_err = (r_hand - target.right_hand_m).norm();
      const double l_err = (l_hand - target.left_hand_m).norm();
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
  if (report.min_com_margin_m < 0.0) report.fell = true;
  report.right_hand_rms_m = std::sqrt(r_sq / n);
  report.left_hand_rms_m = std::sqrt(l_sq / n);
  report.counters = controller.counters();
  report.control_ticks = total_ticks;
  report.simulated_s = plant.time_s();
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return report;
}

}  // namespace prescient::wbc
