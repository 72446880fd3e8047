// wbc/controller.cpp: building eq. S1's QP from MuJoCo Jacobians each tick, solving it and integrating the command.
#include "prescient/wbc/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace prescient::wbc {

namespace {

using RowJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;  // MuJoCo's (3 x nv) layout

// rows of the QP's A, in order
constexpr int kRowLeftFoot = 0;    // 6 rows: l_sole linear, angular velocity (equality)
constexpr int kRowRightFoot = 6;   // 6 rows: r_sole (equality)
constexpr int kRowCom = 12;        // 2 rows: CoM x, y velocity (equality)
constexpr int kRowZmp = 14;        // 2 rows: ZMP x, y after the tick inside the support polygon (inequality)
constexpr int kRowCount = 16;

int require(const mjModel& m, mjtObj type, const char* name, const char* what) {
  const int id = mj_name2id(&m, type, name);
  if (id < 0) throw std::invalid_argument(std::string("whole-body controller: the model has no ") + what + " '" + name + "'");
  return id;
}

// the joints of each posture term (sim::kJointNames)
constexpr std::array<const char*, 3> kHeadJoints = {"neck_pitch", "neck_roll", "neck_yaw"};
constexpr std::array<const char*, 3> kTorsoJoints = {"torso_pitch", "torso_roll", "torso_yaw"};
constexpr std::array<const char*, 10> kArmJoints = {"l_shoulder_yaw", "l_elbow",     "l_wrist_prosup", "l_wrist_pitch",
                                                     "l_wrist_yaw",    "r_shoulder_yaw", "r_elbow",      "r_wrist_prosup",
                                                     "r_wrist_pitch",  "r_wrist_yaw"};

// the rotation error of a frame (current R, desired R_d, columns = axes in world) as a world angular velocity
// direction: ½ Σ r_i × r_d,i (small-angle form of log(R_d Rᵀ))
Eigen::Vector3d rotation_error(const Eigen::Matrix3d& current, const Eigen::Matrix3d& desired) {
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) e += current.col(i).cross(desired.col(i));
  return 0.5 * e;
}

Eigen::Matrix3d matrix_from(const mjtNum* row_major) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = row_major[3 * i + j];
  return r;
}

// v scaled down to at most max_norm
template <class V>
V capped(const V& v, double max_norm) {
  const double norm = v.norm();
  return norm > max_norm ? V(v * (max_norm / norm)) : v;
}

// a task's velocity target v* = feed-forward + k e, shaped so that the task can stop within its acceleration cap:
// the feedback's norm at most sqrt(2 a |e|), then v* capped at max_speed, then its change from the last tick's
// target (previous) at most a dt. a <= 0 leaves out both acceleration steps.
template <class V>
V shaped_rate(const V& feedforward, const V& error, double k, double max_speed, double a, double dt, const V& previous) {
  V feedback = k * error;
  if (a > 0.0) feedback = capped(feedback, std::sqrt(2.0 * a * error.norm()));
  V rate = capped(V(feedforward + feedback), max_speed);
  if (a > 0.0) rate = previous + capped(V(rate - previous), a * dt);
  return rate;
}

}  // namespace

sim::JointVector ControllerConfig::default_velocity_limits() {
  sim::JointVector v = sim::JointVector::Constant(3.0);
  for (int i = 0; i < sim::kJointCount; ++i) {
    const std::string_view name = sim::kJointNames[i];
    if (name.find("hip_pitch") != std::string_view::npos) {
      v(i) = 5.10;
    } else if (name.find("hip") != std::string_view::npos || name.find("knee") != std::string_view::npos ||
               name.find("ankle") != std::string_view::npos) {
      v(i) = 7.64;
    }
  }
  return v;
}

QpOptions ControllerConfig::default_qp_options() {
  QpOptions o;
  o.warm_start = true;
  o.time_budget_us = 2000.0;
  return o;
}

bool ControlReference::all_finite() const {
  return com_xy_m.allFinite() && std::isfinite(waist_z_m) && right_hand_m.allFinite() && left_hand_m.allFinite() &&
         posture_rad.allFinite() && com_xy_m_s.allFinite() && std::isfinite(waist_z_m_s) &&
         right_hand_m_s.allFinite() && left_hand_m_s.allFinite() && posture_rad_s.allFinite();
}

const char* to_string(ControlStatus status) {
  switch (status) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kRejectedNonFinite: return "rejected_non_finite";
    case ControlStatus::kQpFailed: return "qp_failed";
    case ControlStatus::kNonFiniteSolution: return "non_finite_solution";
  }
  return "unknown";
}

double SupportPolygon::margin_m(const Eigen::Vector2d& p) const {
  return std::min({p.x() - min_xy_m.x(), max_xy_m.x() - p.x(), p.y() - min_xy_m.y(), max_xy_m.y() - p.y()});
}

// the MuJoCo side: the commanded data, the ids, the Jacobian buffers and the reset targets
struct WholeBodyController::Impl {
  const mjModel* model = nullptr;
  mjData* data = nullptr;
  int nv = 0;
  int root_body = -1;
  std::array<int, 2> hand_site{};  // left, right
  std::array<int, 2> sole_site{};
  std::array<int, 2> foot_geom{};
  std::array<int, sim::kJointCount> qpos_adr{};
  std::array<int, sim::kJointCount> dof_adr{};
  sim::JointVector q_min_rad, q_max_rad;
  std::array<int, kHeadJoints.size()> head{};
  std::array<int, kTorsoJoints.size()> torso{};
  std::array<int, kArmJoints.size()> arms{};

  RowJacobian jac_p, jac_r, jac_com;  // (3 x nv)
  Eigen::VectorXd qpos_before;        // (nq)
  Eigen::VectorXd qvel;               // (nv)
  std::array<Eigen::Vector3d, 2> sole_target_m;
  std::array<Eigen::Matrix3d, 2> sole_target_rotation;
  Eigen::Matrix3d root_target_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector2d com_rate = Eigen::Vector2d::Zero();  // the CoM velocity target of the last solved tick
  std::array<Eigen::Vector3d, 2> hand_rate{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};  // left, right: likewise

  ~Impl() {
    if (data != nullptr) mj_deleteData(data);
  }

  // positions, orientations, CoM and the quantities the Jacobians read (cdof)
  void kinematics() const {
    mj_kinematics(model, data);
    mj_comPos(model, data);
  }
  Eigen::Vector3d site_m(int site) const {
    return {data->site_xpos[3 * site], data->site_xpos[3 * site + 1], data->site_xpos[3 * site + 2]};
  }
  Eigen::Vector3d com_m() const {
    const mjtNum* c = data->subtree_com + 3 * root_body;
    return {c[0], c[1], c[2]};
  }
  double q(int joint) const { return data->qpos[qpos_adr[joint]]; }
};

WholeBodyController::WholeBodyController(const mjModel& model, ControllerConfig config)
    : impl_(std::make_unique<Impl>()), config_(std::move(config)) {
  Impl& s = *impl_;
  s.model = &model;
  s.nv = model.nv;
  s.root_body = require(model, mjOBJ_BODY, "root_link", "body");
  const int root_joint = model.body_jntadr[s.root_body];
  if (root_joint < 0 || model.jnt_type[root_joint] != mjJNT_FREE || model.jnt_dofadr[root_joint] != 0) {
    throw std::invalid_argument("whole-body controller: root_link must carry the model's first joint, a free joint");
  }
  s.hand_site = {require(model, mjOBJ_SITE, "l_hand_site", "site"), require(model, mjOBJ_SITE, "r_hand_site", "site")};
  s.sole_site = {require(model, mjOBJ_SITE, "l_sole", "site"), require(model, mjOBJ_SITE, "r_sole", "site")};
  s.foot_geom = {require(model, mjOBJ_GEOM, "l_foot_contact", "geom"),
                 require(model, mjOBJ_GEOM, "r_foot_contact", "geom")};
  s.q_min_rad.setZero();
  s.q_max_rad.setZero();
  for (int i = 0; i < sim::kJointCount; ++i) {
    const std::string name(sim::kJointNames[i]);
    const int joint = require(model, mjOBJ_JOINT, name.c_str(), "joint");
    if (model.jnt_type[joint] != mjJNT_HINGE) throw std::invalid_argument("whole-body controller: joint '" + name + "' is not a hinge");
    s.qpos_adr[i] = model.jnt_qposadr[joint];
    s.dof_adr[i] = model.jnt_dofadr[joint];
    s.q_min_rad(i) = model.jnt_range[2 * joint] + config_.joint_limit_margin_rad;
    s.q_max_rad(i) = model.jnt_range[2 * joint + 1] - config_.joint_limit_margin_rad;
    if (name.find("knee") != std::string::npos) s.q_max_rad(i) = std::min(s.q_max_rad(i), -config_.knee_min_flexion_rad);
  }
  auto indices = [](const auto& names, auto& out) {
    for (std::size_t k = 0; k < names.size(); ++k) out[k] = sim::joint_index(names[k]);
  };
  indices(kHeadJoints, s.head);
  indices(kTorsoJoints, s.torso);
  indices(kArmJoints, s.arms);
  if (!(config_.period_s > 0.0) || !config_.velocity_limit_rad_s.allFinite() || (config_.velocity_limit_rad_s.array() <= 0.0).any()) {
    throw std::invalid_argument("whole-body controller: the period and the joint speed limits must be positive");
  }

  s.data = mj_makeData(&model);
  if (s.data == nullptr) throw std::runtime_error("whole-body controller: MuJoCo could not allocate its data");
  s.jac_p.setZero(3, s.nv);
  s.jac_r.setZero(3, s.nv);
  s.jac_com.setZero(3, s.nv);
  s.qpos_before.setZero(model.nq);
  s.qvel.setZero(s.nv);

  problem_ = make_qp_problem(s.nv, kRowCount);
  workspace_ = make_qp_workspace(s.nv, kRowCount);
  result_ = make_qp_result(s.nv, kRowCount);

  const int home = mj_name2id(&model, mjOBJ_KEY, "home");
  if (home >= 0) {
    mj_resetDataKeyframe(&model, s.data, home);
  } else {
    mj_resetData(&model, s.data);
  }
  reset(*s.data);
}

WholeBodyController::~WholeBodyController() = default;
WholeBodyController::WholeBodyController(WholeBodyController&&) noexcept = default;
WholeBodyController& WholeBodyController::operator=(WholeBodyController&&) noexcept = default;

void WholeBodyController::reset(const mjData& plant_data) {
  Impl& s = *impl_;
  const mjModel& m = *s.model;
  if (&plant_data != s.data) {
    for (int i = 0; i < m.nq; ++i) s.data->qpos[i] = plant_data.qpos[i];
  }
  for (int i = 0; i < m.nv; ++i) s.data->qvel[i] = 0.0;
  s.kinematics();
  for (int f = 0; f < 2; ++f) {
    s.sole_target_m[f] = s.site_m(s.sole_site[f]);
    s.sole_target_rotation[f] = matrix_from(s.data->site_xmat + 9 * s.sole_site[f]);
  }
  s.root_target_rotation = matrix_from(s.data->xmat + 9 * s.root_body);
  // the support rectangle: the bounding box of both foot contact boxes' corners
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = Eigen::Vector2d::Constant(-1e9);
  for (const int geom : s.foot_geom) {
    const Eigen::Vector3d centre(s.data->geom_xpos[3 * geom], s.data->geom_xpos[3 * geom + 1], s.data->geom_xpos[3 * geom + 2]);
    const Eigen::Matrix3d rotation = matrix_from(s.data->geom_xmat + 9 * geom);
    const mjtNum* half = m.geom_size + 3 * geom;
    for (int corner = 0; corner < 4; ++corner) {
      const Eigen::Vector3d local((corner & 1) ? half[0] : -half[0], (corner & 2) ? half[1] : -half[1], 0.0);
      const Eigen::Vector2d p = (centre + rotation * local).head<2>();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  support_.min_xy_m = lo;
  support_.max_xy_m = hi;
  for (int i = 0; i < sim::kJointCount; ++i) q_command_rad_(i) = s.q(i);
  s.com_rate.setZero();
  for (Eigen::Vector3d& r : s.hand_rate) r.setZero();
  counters_ = ControllerCounters{};
  reset_warm_start(workspace_);
}

ControlReference WholeBodyController::hold_reference() const {
  ControlReference r;
  const Eigen::Vector3d com = com_m();
  r.com_xy_m = com.head<2>();
  r.waist_z_m = waist_z_m();
  r.right_hand_m = hand_m(sim::Side::kRight);
  r.left_hand_m = hand_m(sim::Side::kLeft);
  r.posture_rad = q_command_rad_;
  return r;
}

Eigen::Vector3d WholeBodyController::com_m() const { return impl_->com_m(); }

Eigen::Vector3d WholeBodyController::hand_m(sim::Side side) const {
  return impl_->site_m(impl_->hand_site[side == sim::Side::kLeft ? 0 : 1]);
}

double WholeBodyController::waist_z_m() const { return impl_->data->xpos[3 * impl_->root_body + 2]; }

sim::Pose WholeBodyController::sole_pose(sim::Side side) const {
  const int site = impl_->sole_site[side == sim::Side::kLeft ? 0 : 1];
  return {impl_->site_m(site), matrix_from(impl_->data->site_xmat + 9 * site)};
}

ControlStatus WholeBodyController::step(const ControlReference& ref) {
  Impl& s = *impl_;
  const mjModel& m = *s.model;
  ++counters_.ticks;
  if (!ref.all_finite()) {
    ++counters_.rejected_references;
    return ControlStatus::kRejectedNonFinite;
  }
  const double dt = config_.period_s;
  const double k = config_.task_gain_per_s;
  QpProblem& p = problem_;
  p.H.setZero();
  p.H.diagonal().setConstant(config_.regularisation);
  p.g.setZero();

  // a Cartesian cost term: w |J q̇ - v|² adds w JᵀJ to H and -w Jᵀv to g
  auto add_task = [&](const auto& jacobian, const auto& velocity, double w) {
    p.H.noalias() += w * jacobian.transpose() * jacobian;
    p.g.noalias() -= w * jacobian.transpose() * velocity;
  };

  // hands
  const std::array<const Eigen::Vector3d*, 2> hand_ref = {&ref.left_hand_m, &ref.right_hand_m};
  const std::array<const Eigen::Vector3d*, 2> hand_ref_rate = {&ref.left_hand_m_s, &ref.right_hand_m_s};
  std::array<Eigen::Vector3d, 2> hand_rate;
  for (int h = 0; h < 2; ++h) {
    mj_jacSite(&m, s.data, s.jac_p.data(), nullptr, s.hand_site[h]);
    hand_rate[h] = shaped_rate(*hand_ref_rate[h], Eigen::Vector3d(*hand_ref[h] - s.site_m(s.hand_site[h])), k,
                               config_.max_hand_speed_m_s, config_.max_hand_acceleration_m_s2, dt, s.hand_rate[h]);
    add_task(s.jac_p, hand_rate[h], config_.w_hands);
  }
  // waist height and pelvis orientation
  mj_jacBody(&m, s.data, s.jac_p.data(), s.jac_r.data(), s.root_body);
  {
    const double v = std::clamp(ref.waist_z_m_s + k * (ref.waist_z_m - waist_z_m()), -config_.max_waist_speed_m_s,
                                config_.max_waist_speed_m_s);
    add_task(s.jac_p.row(2), Eigen::Matrix<double, 1, 1>(v), config_.w_waist_height);
    const Eigen::Vector3d w =
        k * rotation_error(matrix_from(s.data->xmat + 9 * s.root_body), s.root_target_rotation);
    add_task(s.jac_r, w, config_.w_waist_orientation);
  }
  // postures: w (q̇_j - q̇*_j)²
  auto add_posture = [&](const auto& joints, double w) {
    for (const int j : joints) {
      const int d = s.dof_adr[j];
      const double target = ref.posture_rad_s(j) + k * (std::clamp(ref.posture_rad(j), s.q_min_rad(j), s.q_max_rad(j)) - s.q(j));
      p.H(d, d) += w;
      p.g(d) -= w * target;
    }
  };
  add_posture(s.head, config_.w_head);
  add_posture(s.torso, config_.w_torso);
  add_posture(s.arms, config_.w_arms);

  // the CoM: its ground projection an equality (the reference clamped into the shrunk polygon, the speed capped),
  // and the ZMP inside the polygon in its quasi-static form, the CoM projection after the tick: c + dt J q̇
  mj_jacSubtreeCom(&m, s.data, s.jac_com.data(), s.root_body);
  const Eigen::Vector3d com = s.com_m();
  const Eigen::Vector2d lo = support_.min_xy_m.array() + config_.support_margin_m;
  const Eigen::Vector2d hi = support_.max_xy_m.array() - config_.support_margin_m;
  const Eigen::Vector2d com_target = ref.com_xy_m.cwiseMax(lo).cwiseMin(hi);
  // shaped per axis (the support polygon's box is per axis too), the hands' shaping in 1-D
  Eigen::Vector2d com_rate;
  for (int axis = 0; axis < 2; ++axis) {
    using V1 = Eigen::Matrix<double, 1, 1>;
    com_rate(axis) = shaped_rate(V1(ref.com_xy_m_s(axis)), V1(com_target(axis) - com(axis)), k,
                                 config_.max_com_speed_m_s, config_.max_com_acceleration_m_s2, dt,
                                 V1(s.com_rate(axis)))(0);
  }
  for (int axis = 0; axis < 2; ++axis) {
    p.A.row(kRowCom + axis) = s.jac_com.row(axis);
    p.lbA(kRowCom + axis) = p.ubA(kRowCom + axis) = com_rate(axis);
    p.A.row(kRowZmp + axis) = dt * s.jac_com.row(axis);
    p.lbA(kRowZmp + axis) = std::min(0.0, support_.min_xy_m(axis) - com(axis));
    p.ubA(kRowZmp + axis) = std::max(0.0, support_.max_xy_m(axis) - com(axis));
  }

  // the feet: their 6-D velocities bring them back to (and keep them at) their reset poses
  for (int f = 0; f < 2; ++f) {
    const int site = s.sole_site[f];
    mj_jacSite(&m, s.data, s.jac_p.data(), s.jac_r.data(), site);
    const int row = f == 0 ? kRowLeftFoot : kRowRightFoot;
    p.A.middleRows<3>(row) = s.jac_p;
    p.A.middleRows<3>(row + 3) = s.jac_r;
    const Eigen::Vector3d v = k * (s.sole_target_m[f] - s.site_m(site));
    const Eigen::Vector3d w = k * rotation_error(matrix_from(s.data->site_xmat + 9 * site), s.sole_target_rotation[f]);
    p.lbA.segment<3>(row) = v;
    p.ubA.segment<3>(row) = v;
    p.lbA.segment<3>(row + 3) = w;
    p.ubA.segment<3>(row + 3) = w;
  }

  // bounds: the floating base is free; the joints within their speeds and, after the tick, their limits
  p.lb.head<6>().setConstant(-kQpInfinity);
  p.ub.head<6>().setConstant(kQpInfinity);
  for (int j = 0; j < sim::kJointCount; ++j) {
    const int d = s.dof_adr[j];
    const double vmax = config_.velocity_limit_rad_s(j);
    const double q = s.q(j);
    const double lower = std::max(-vmax, (s.q_min_rad(j) - q) / dt);
    const double upper = std::min(vmax, (s.q_max_rad(j) - q) / dt);
    p.lb(d) = std::min(lower, vmax);   // a joint beyond its upper limit comes back at most at full speed
    p.ub(d) = std::max(upper, -vmax);  // and likewise beyond its lower limit
  }

  const QpStatus status = solve_qp(p, config_.qp, workspace_, result_);
  s.com_rate = com_rate;
  s.hand_rate = hand_rate;
  if (status != QpStatus::kOptimal) {
    s.com_rate.setZero();  // the command is held: the CoM and the hands stop
    for (Eigen::Vector3d& r : s.hand_rate) r.setZero();
    ++counters_.qp_failures;
    counters_.last_qp_failure = status;
    return ControlStatus::kQpFailed;
  }
  if (!result_.x.allFinite()) {
    s.com_rate.setZero();
    ++counters_.non_finite_solutions;
    return ControlStatus::kNonFiniteSolution;
  }
  // integrate q ← q ⊕ q̇ dt (the free joint's quaternion on its manifold)
  for (int i = 0; i < m.nq; ++i) s.qpos_before(i) = s.data->qpos[i];
  for (int i = 0; i < s.nv; ++i) s.qvel(i) = result_.x(i);
  mj_integratePos(&m, s.data->qpos, s.qvel.data(), dt);
  bool finite = true;
  for (int i = 0; i < m.nq; ++i) finite = finite && std::isfinite(s.data->qpos[i]);
  if (!finite) {
    for (int i = 0; i < m.nq; ++i) s.data->qpos[i] = s.qpos_before(i);
    s.com_rate.setZero();
    ++counters_.non_finite_solutions;
    return ControlStatus::kNonFiniteSolution;
  }
  s.kinematics();
  for (int i = 0; i < sim::kJointCount; ++i) q_command_rad_(i) = s.q(i);
  ++counters_.ok;
  return ControlStatus::kOk;
}

}  // namespace prescient::wbc
