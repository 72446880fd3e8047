// retarget/retarget.cpp: hands scaled from their initial positions, postures by S2 offsets, CoM by normalised offsets.
#include "prescient/retarget/retarget.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::retarget {

namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector2d ground(const Eigen::Vector3d& p) { return p.head<2>(); }

// the human angles of kPostureJoints, mapped to iCub's signs (see retarget.hpp)
std::array<double, kPostureJoints.size()> mapped_posture(const HumanPosture& h) {
  return {h.r_shoulder_rotation_rad, h.r_elbow_flexion_rad, h.r_pronation_rad,
          h.l_shoulder_rotation_rad, h.l_elbow_flexion_rad, h.l_pronation_rad,
          -h.neck_flexion_rad,       h.neck_axial_rad,      h.torso_flexion_rad,
          -h.torso_lateral_rad,      -h.torso_axial_rad};
}

// the two ankles on the ground
void feet(const BodyPose& pose, Eigen::Vector2d& l_foot, Eigen::Vector2d& r_foot) {
  l_foot = ground(pose.position_m.col(kLeftFoot));
  r_foot = ground(pose.position_m.col(kRightFoot));
}

}  // namespace

void calibrate(const RetargetModel& model, RetargetState& state, const BodyPose& pose) {
  state.heading_rad = heading_rad(pose);
  state.world_to_robot = Eigen::AngleAxisd(-state.heading_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  state.r_hand0_m = pose.position_m.col(kRightHand);
  state.l_hand0_m = pose.position_m.col(kLeftHand);
  state.pelvis0_z_m = pose.position_m(2, kPelvis);
  state.com0_z_m = estimate_com_m(pose).z();
  state.height_scale = model.height_scale > 0.0 ? model.height_scale
                                                : model.robot.waist_home_m / std::max(state.pelvis0_z_m, 0.1);
  Eigen::Vector2d l_foot, r_foot;
  feet(pose, l_foot, r_foot);
  const Eigen::Vector2d n = feet_forward(l_foot, r_foot);
  if (model.human_forward_m > 0.0) {
    state.human_forward_m = model.human_forward_m;
  } else {
    const double l_ball = (ground(pose.position_m.col(kLeftToe)) - l_foot).dot(n);
    const double r_ball = (ground(pose.position_m.col(kRightToe)) - r_foot).dot(n);
    state.human_forward_m = std::max(0.5 * (l_ball + r_ball), 0.05);
  }
  state.human_backward_m = std::max(model.human_backward_m, 0.01);
  state.human0_rad = mapped_posture(human_posture(pose));
  state.initialised = true;
}

RetargetModel make_retarget_model(RobotHome robot) {
  RetargetModel model;
  model.robot = std::move(robot);
  for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
    model.posture_index[k] = model.robot.joint_index(kPostureJoints[k]);
    if (model.posture_index[k] < 0) {
      throw core::InputError(model.robot.source, "the robot has no joint '" + std::string(kPostureJoints[k]) + "'");
    }
  }
  return model;
}

RetargetState make_retarget_state() { return RetargetState{}; }

double joint_offset(double q0_robot_rad, double qi_human_rad, double q0_human_rad) {
  double delta = std::remainder(qi_human_rad - q0_human_rad, 2.0 * kPi);
  if (delta <= -kPi) {
    delta += 2.0 * kPi;
  }
  return q0_robot_rad + delta;
}

double com_line_offset(const Eigen::Vector2d& com_m, const Eigen::Vector2d& l_foot_m, const Eigen::Vector2d& r_foot_m) {
  const Eigen::Vector2d line = r_foot_m - l_foot_m;
  return (com_m - l_foot_m).dot(line) / line.squaredNorm();
}

Eigen::Vector2d feet_forward(const Eigen::Vector2d& l_foot_m, const Eigen::Vector2d& r_foot_m) {
  const Eigen::Vector2d left = (l_foot_m - r_foot_m).normalized();
  return {left.y(), -left.x()};
}

double com_orthogonal_offset(const Eigen::Vector2d& com_m, const Eigen::Vector2d& l_foot_m,
                             const Eigen::Vector2d& r_foot_m, double forward_m, double backward_m) {
  const double d = (com_m - l_foot_m).dot(feet_forward(l_foot_m, r_foot_m));
  return std::clamp(d >= 0.0 ? d / forward_m : d / backward_m, -1.0, 1.0);
}

Eigen::Vector2d robot_com_ground(const RobotHome& robot, double offset, double orthogonal) {
  const Eigen::Vector2d l = ground(robot.l_sole_m);
  const Eigen::Vector2d r = ground(robot.r_sole_m);
  const double range = orthogonal >= 0.0 ? robot.com_forward_m : robot.com_backward_m;
  return l + offset * (r - l) + orthogonal * range * feet_forward(l, r);
}

RobotReference retarget_step(const RetargetModel& model, RetargetState& state, const BodyPose& pose) {
  if (!state.initialised) {
    calibrate(model, state, pose);
  }
  const RobotHome& robot = model.robot;
  RobotReference out;
  // hands: S2 on positions, scaled, turned into the robot's heading
  out.right_hand_m = robot.r_hand_home_m +
                     model.hand_scale * (state.world_to_robot * (pose.position_m.col(kRightHand) - state.r_hand0_m));
  out.left_hand_m = robot.l_hand_home_m +
                    model.hand_scale * (state.world_to_robot * (pose.position_m.col(kLeftHand) - state.l_hand0_m));
  // postures: S2 per joint, clamped to the joint limits
  const std::array<double, kPostureJoints.size()> human = mapped_posture(human_posture(pose));
  for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
    const auto j = static_cast<Eigen::Index>(model.posture_index[k]);
    const double q = joint_offset(robot.q_home_rad(j), human[k], state.human0_rad[k]);
    out.posture_rad[k] = std::clamp(q, robot.q_min_rad(j), robot.q_max_rad(j));
  }
  // centre of mass: normalised offsets between the feet, rebuilt between the robot's soles
  const Eigen::Vector3d com = estimate_com_m(pose);
  Eigen::Vector2d l_foot, r_foot;
  feet(pose, l_foot, r_foot);
  out.com_offset = std::clamp(com_line_offset(ground(com), l_foot, r_foot), 0.0, 1.0);
  out.com_orthogonal =
      com_orthogonal_offset(ground(com), l_foot, r_foot, state.human_forward_m, state.human_backward_m);
  const Eigen::Vector2d com_robot = robot_com_ground(robot, out.com_offset, out.com_orthogonal);
  out.com_x_m = com_robot.x();
  out.com_y_m = com_robot.y();
  // heights: scaled changes from sample 0
  const double k = state.height_scale;
  out.waist_z_m = std::clamp(robot.waist_home_m + k * (pose.position_m(2, kPelvis) - state.pelvis0_z_m),
                             robot.waist_min_m, robot.waist_max_m);
  out.com_z_m = robot.com_home_m.z() + k * (com.z() - state.com0_z_m);
  return out;
}

const std::vector<std::string>& reference_signal_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"com_x",       "com_y",       "com_z",       "waist_z",     "right_hand_x",
                                  "right_hand_y", "right_hand_z", "left_hand_x", "left_hand_y", "left_hand_z"};
    for (const std::string_view joint : kPostureJoints) {
      n.emplace_back(joint);
    }
    return n;
  }();
  return names;
}

core::Trajectory retarget_trajectory(const RetargetModel& model, const core::Trajectory& segments) {
  const SegmentColumns columns = segment_columns(segments);
  if (segments.n_samples() < 1) {
    throw core::InputError(segments.source, "no samples to retarget");
  }
  core::Trajectory out;
  out.source = segments.source;
  out.time_s = segments.time_s;
  out.names = reference_signal_names();
  out.units.assign(out.names.size(), "m");
  for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
    out.units[out.units.size() - kPostureJoints.size() + k] = "rad";
  }
  out.values.resize(segments.n_samples(), static_cast<Eigen::Index>(out.names.size()));
  RetargetState state = make_retarget_state();
  BodyPose pose;
  Eigen::VectorXd row(static_cast<Eigen::Index>(out.names.size()));  // scratch: values is column-major
  for (int i = 0; i < segments.n_samples(); ++i) {
    read_pose(segments, columns, i, pose);
    const RobotReference r = retarget_step(model, state, pose);
    write_reference(r, std::span<double>(row.data(), static_cast<std::size_t>(row.size())));
    out.values.row(i) = row.transpose();
  }
  return out;
}

void write_reference(const RobotReference& r, std::span<double> row) {
  if (row.size() != reference_signal_names().size()) {
    throw std::invalid_argument("write_reference: row of " + std::to_string(row.size()) + " values, expected " +
                                std::to_string(reference_signal_names().size()));
  }
  row[0] = r.com_x_m;
  row[1] = r.com_y_m;
  row[2] = r.com_z_m;
  row[3] = r.waist_z_m;
  for (std::size_t k = 0; k < 3; ++k) {
    row[4 + k] = r.right_hand_m(static_cast<Eigen::Index>(k));
    row[7 + k] = r.left_hand_m(static_cast<Eigen::Index>(k));
  }
  for (std::size_t k = 0; k < kPostureJoints.size(); ++k) {
    row[10 + k] = r.posture_rad[k];
  }
}

core::Trajectory retarget_recording(const RetargetModel& model, const std::filesystem::path& segments_csv,
                                    double rate_hz) {
  return retarget_trajectory(model, io::read_xsens_segments(segments_csv, rate_hz));
}

std::vector<core::Motion> load_retargeted_dataset(const RetargetModel& model, const std::filesystem::path& path,
                                                  const io::LoadOptions& options) {
  io::LoadOptions xsens = options;
  if (xsens.rate_hz <= 0.0) xsens.rate_hz = 60.0;
  std::vector<core::Motion> motions = io::load_dataset(path, xsens);
  for (core::Motion& motion : motions) {
    const std::filesystem::path source = motion.trajectory.source;
    if (io::detect_format(source.parent_path()) != io::DatasetFormat::kXsens) {
      throw core::InputError(source.parent_path().string(),
                             "not Xsens segment exports (pN.csv with 161 columns): nothing to retarget");
    }
    std::string source_name = motion.trajectory.source;
    motion.trajectory = retarget_recording(model, source, xsens.rate_hz);
    motion.trajectory.source = std::move(source_name);
  }
  return motions;
}

}  // namespace prescient::retarget
