// wbc/tick.cpp: the robot's 100 Hz tick as a script of stage calls, and the model it reads.
#include "prescient/wbc/tick.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include "prescient/core/error.hpp"

namespace prescient::wbc {

namespace {

bool is_leg_joint(std::string_view joint) {
  return joint.find("_hip_") != std::string_view::npos || joint.ends_with("_knee") ||
         joint.find("_ankle_") != std::string_view::npos;
}

// the supervisor's configuration: the layout's bounds and rates, the safe posture where the robot stands now
SafetyConfig safety_config(const core::SignalLayout& layout, const SignalProbe& probe, const sim::Plant& plant,
                           const TickConfig& config) {
  SafetyConfig s;
  s.engage_s = config.engage_s;
  s.hold_after_s = config.hold_after_s;
  s.return_after_s = config.return_after_s;
  s.return_s = config.return_s;
  const int n = layout.size();
  s.lower.resize(n);
  s.upper.resize(n);
  s.max_rate.resize(n);
  for (int c = 0; c < n; ++c) {
    s.lower(c) = layout[c].lower;
    s.upper(c) = layout[c].upper;
    s.max_rate(c) = layout[c].max_rate;
  }
  s.safe.resize(n);
  probe.measure(plant, s.safe);
  s.safe = s.safe.cwiseMax(s.lower).cwiseMin(s.upper);
  return s;
}

// the 1 ms physics steps of one tick; returns the smallest CoM margin over them
double step_physics(const RobotModel& model, RobotData& d) {
  const SupportPolygon& polygon = d.controller.support_polygon();
  double margin = 1e9;
  for (int k = 0; k < model.steps_per_tick(); ++k) {
    if (model.config().gravity_compensation) model.gravity().apply(d.plant.data());
    if (d.plant.step(1) != sim::PlantStatus::kOk) ++d.plant_unstable_steps;
    margin = std::min(margin, polygon.margin_m(d.plant.com_world_m().head<2>()));
  }
  return margin;
}

std::array<Eigen::Vector3d, 2> sole_positions(const sim::Plant& plant) {
  return {plant.foot_pose_world(sim::Side::kLeft).position_world_m,
          plant.foot_pose_world(sim::Side::kRight).position_world_m};
}

sim::Plant& at_home(sim::Plant& plant) {
  plant.reset_home();
  return plant;
}

// the layout, once checked to hold what the controller needs (named first, before any other complaint)
core::SignalLayout with_controller_signals(core::SignalLayout layout) {
  reference_columns(layout);
  return layout;
}

void add_counters(SafetyCounters& into, const SafetyCounters& c) {
  into.non_finite += c.non_finite;
  into.clamped += c.clamped;
  into.engagements += c.engagements;
  into.holds += c.holds;
  into.returns += c.returns;
  into.rate_limited += c.rate_limited;
}

// a fall: counted, and the simulated robot stands up again at home (as a gantry would catch the real one) so that
// a session goes on; the supervisor starts over (waiting, then a ramp)
void reset_after_fall(const RobotModel& model, RobotData& d) {
  ++d.falls;
  d.plant.reset_home();
  d.controller.reset(d.plant.data());
  add_counters(d.carried, d.safety.counters());
  d.safety = SafetySupervisor(model.safety());
  d.foot_start = sole_positions(d.plant);
}

}  // namespace

UpperBodyGravityCompensation::UpperBodyGravityCompensation(const mjModel& model) {
  std::size_t k = 0;
  for (int j = 0; j < sim::kJointCount; ++j) {
    const std::string name(sim::kJointNames[j]);
    if (is_leg_joint(name)) continue;
    const int joint = mj_name2id(&model, mjOBJ_JOINT, name.c_str());
    if (joint < 0 || k >= dofs_.size()) throw core::InputError("model", "no upper-body joint '" + name + "'");
    dofs_[k++] = model.jnt_dofadr[joint];
  }
  if (k != dofs_.size()) throw core::InputError("model", "not 20 upper-body joints");
}

void UpperBodyGravityCompensation::apply(mjData& data) const {
  for (const int d : dofs_) data.qfrc_applied[d] = data.qfrc_bias[d];
}

ReferenceColumns reference_columns(const core::SignalLayout& layout) {
  static constexpr std::array<std::string_view, 9> kNeeded = {
      "com_x", "com_y", "waist_z", "right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x", "left_hand_y",
      "left_hand_z"};
  layout.require(kNeeded, "the whole-body controller");
  ReferenceColumns c;
  c.com_x = layout.com(0);
  c.com_y = layout.com(1);
  c.waist_z = layout.waist_height();
  for (int axis = 0; axis < 3; ++axis) {
    c.right_hand[static_cast<std::size_t>(axis)] = layout.right_hand() + axis;
    c.left_hand[static_cast<std::size_t>(axis)] = layout.left_hand() + axis;
  }
  for (int j = 0; j < sim::kJointCount; ++j) c.joint[static_cast<std::size_t>(j)] = layout.find(sim::kJointNames[j]);
  return c;
}

void reference_from_row(const ReferenceColumns& c, const Eigen::Ref<const Eigen::RowVectorXd>& values,
                        const Eigen::Ref<const Eigen::RowVectorXd>& rates, const sim::JointVector& home_rad,
                        ControlReference& out) {
  out.com_xy_m = {values(c.com_x), values(c.com_y)};
  out.com_xy_m_s = {rates(c.com_x), rates(c.com_y)};
  out.waist_z_m = values(c.waist_z);
  out.waist_z_m_s = rates(c.waist_z);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    out.right_hand_m(static_cast<Eigen::Index>(axis)) = values(c.right_hand[axis]);
    out.right_hand_m_s(static_cast<Eigen::Index>(axis)) = rates(c.right_hand[axis]);
    out.left_hand_m(static_cast<Eigen::Index>(axis)) = values(c.left_hand[axis]);
    out.left_hand_m_s(static_cast<Eigen::Index>(axis)) = rates(c.left_hand[axis]);
  }
  for (int j = 0; j < sim::kJointCount; ++j) {
    const int col = c.joint[static_cast<std::size_t>(j)];
    out.posture_rad(j) = col >= 0 ? values(col) : home_rad(j);
    out.posture_rad_s(j) = col >= 0 ? rates(col) : 0.0;
  }
}

core::SignalLayout robot_layout(const sim::Plant& plant, const WholeBodyController& controller,
                                core::SignalLayout layout) {
  const SupportPolygon& support = controller.support_polygon();
  const ControllerConfig& cc = controller.config();
  const double margin = cc.support_margin_m;
  const double waist_home_m = plant.root_pose_world().position_world_m.z();
  const sim::JointVector q_lo = plant.joint_lower_limits_rad(), q_hi = plant.joint_upper_limits_rad();
  static constexpr double kHandLo[3] = {-0.3, -0.7, 0.0}, kHandHi[3] = {0.7, 0.7, 1.3};
  for (int c = 0; c < layout.size(); ++c) {
    const core::SignalInfo& s = layout[c];
    switch (s.kind) {
      case core::SignalKind::kCom:
        if (s.axis == 2) {
          layout.set_robot_limits(c, 0.2, 1.0, cc.max_waist_speed_m_s, true, -1);
        } else {
          const auto a = static_cast<Eigen::Index>(s.axis);
          layout.set_robot_limits(c, support.min_xy_m(a) + margin, support.max_xy_m(a) - margin,
                                  cc.max_com_speed_m_s, true, -1);
        }
        break;
      case core::SignalKind::kWaistHeight:
        layout.set_robot_limits(c, kFallPelvisZ_m, waist_home_m + 0.05, cc.max_waist_speed_m_s, true, -1);
        break;
      case core::SignalKind::kRightHand:
      case core::SignalKind::kLeftHand:
        layout.set_robot_limits(c, kHandLo[s.axis], kHandHi[s.axis], cc.max_hand_speed_m_s, false, -1);
        break;
      case core::SignalKind::kPosture: {
        const int j = sim::joint_index(s.name);
        if (j < 0) {
          throw core::InputError(layout.source(), "the robot has no joint '" + s.name +
                                                      "' (a posture signal must name one of the 32 iCub joints)");
        }
        layout.set_robot_limits(c, q_lo(j), q_hi(j), 1.5, is_leg_joint(sim::kJointNames[j]), j);
        break;
      }
    }
  }
  return layout;
}

RobotModel::RobotModel(sim::Plant& plant, const WholeBodyController& controller, core::SignalLayout layout,
                       TickConfig config)
    : layout_(robot_layout(at_home(plant), controller, with_controller_signals(std::move(layout)))),
      config_(config),
      columns_(reference_columns(layout_)),
      probe_(plant, layout_),
      safety_(safety_config(layout_, probe_, plant, config_)),
      home_(plant.home_joint_positions_rad()),
      gravity_(plant.model()),
      zero_rates_(Eigen::RowVectorXd::Zero(layout_.size())),
      steps_per_tick_(std::max(1, static_cast<int>(std::lround(controller.config().period_s / plant.timestep_s())))),
      period_s_(controller.config().period_s) {}

RobotData::RobotData(const RobotModel& model, sim::Plant& p, WholeBodyController& c)
    : plant(p), controller(c), safety(model.safety()) {
  plant.reset_home();
  controller.reset(plant.data());
  target = controller.hold_reference();
  desired.setZero(model.n_signals());
  foot_start = sole_positions(plant);
  min_com_margin_m = controller.support_polygon().margin_m(plant.com_world_m().head<2>());
  min_pelvis_z_m = plant.root_pose_world().position_world_m.z();
}

SafetyCounters RobotData::safety_counters() const {
  SafetyCounters all = carried;
  add_counters(all, safety.counters());
  return all;
}

TickOutput make_tick_output(const RobotModel& model) {
  TickOutput out;
  out.reference.setZero(model.n_signals());
  out.actual.setZero(model.n_signals());
  return out;
}

void tick(const RobotModel& model, RobotData& d, const TickInput& in, TickOutput& out) {
  const core::SignalLayout& layout = model.layout();
  const int n = layout.size();
  // reference: what the operator side wants now, the balance signals from the delayed command (inputs of the wrong
  // size are no command: the supervisor holds)
  const bool sized = in.desired && in.desired->size() == n && (!in.delayed || in.delayed->size() == n);
  if (sized) {
    d.desired = *in.desired;
    if (in.delayed && !model.config().anticipate_balance)
      for (int c = 0; c < n; ++c)
        if (layout[c].balance) d.desired(c) = (*in.delayed)(c);
  }
  // safety
  out.safety =
      d.safety.step(in.now_s, sized && in.commands_alive, in.since_last_command_s, d.desired, out.reference);
  // mapping: no rate is fed forward. The live stream is a staircase (under 100 ms of jitter the newest command
  // advances by several samples at once, and 90 % of the delayed reference's ticks do not change), and its
  // one-tick differences drove the hands at several times their speed for a tick, then at none: the feet slid
  // 14 cm over the full demo's delayed session and the robot fell. Without it the same 220 s of references stand
  // with 2 mm of slide; the feedback alone costs 0.03 cm of hand RMS on the shipped motions (`prescient sim --all`)
  reference_from_row(model.columns(), Eigen::Map<const Eigen::RowVectorXd>(out.reference.data(), n),
                     model.zero_rates(), model.home(), d.target);
  // controller
  out.status = d.controller.step(d.target);
  if (out.status != ControlStatus::kOk) ++d.controller_failures;
  d.plant.set_joint_targets_rad(d.controller.joint_command_rad());
  out.controller_end_ns = in.clock_ns ? in.clock_ns() : 0;
  // plant
  out.com_margin_m = step_physics(model, d);
  out.physics_end_ns = in.clock_ns ? in.clock_ns() : 0;
  // probe
  model.probe().measure(d.plant, out.actual);
  // health
  ++d.ticks;
  out.pelvis_z_m = d.plant.root_pose_world().position_world_m.z();
  d.min_com_margin_m = std::min(d.min_com_margin_m, out.com_margin_m);
  d.min_pelvis_z_m = std::min(d.min_pelvis_z_m, out.pelvis_z_m);
  for (std::size_t f = 0; f < 2; ++f) {
    const Eigen::Vector3d delta =
        d.plant.foot_pose_world(f == 0 ? sim::Side::kLeft : sim::Side::kRight).position_world_m - d.foot_start[f];
    d.max_foot_slide_m = std::max(d.max_foot_slide_m, delta.head<2>().norm());
    d.max_foot_lift_m = std::max(d.max_foot_lift_m, std::abs(delta.z()));
  }
  out.fell = out.pelvis_z_m < kFallPelvisZ_m || out.com_margin_m < -kFallComOutside_m;
  if (out.fell) reset_after_fall(model, d);
}

}  // namespace prescient::wbc
