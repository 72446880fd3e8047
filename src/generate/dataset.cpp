// generate/dataset.cpp: the Table I datasets' trials, noisy 300 Hz sampling, retargeting, and the fixed-format files.
#include "prescient/generate/dataset.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <map>
#include <numbers>

#include "prescient/io/csv.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"

namespace prescient::generate {

namespace fs = std::filesystem;

namespace {

using Vec = Eigen::Vector3d;

// mean demonstration durations [s] (Table I / Appendix II)
constexpr double kBottle_s = 6.1;
constexpr double kPick_s = 7.2;
constexpr double kPlace_s = 5.8;
constexpr double kObstacles_s = 6.9;
constexpr double kGoals_s = 6.1;

const Vec kBottleOnTable(0.42, -0.20, 0.90);
const Vec kBottleOnBox(0.40, -0.28, 1.12);
const Vec kOverTheObstacle(0.28, -0.21, 1.13);
const Vec kBesideTheObstacle(0.27, -0.42, 1.10);

TrialSpec reach(const std::string& task, const Vec& goal, std::vector<Vec> via, double duration_s) {
  TrialSpec t;
  t.task = task;
  t.kind = TaskKind::kReach;
  t.goal_m = goal;
  t.via_m = std::move(via);
  t.duration_s = duration_s;
  return t;
}

TrialSpec box(const std::string& task, TaskKind kind, const Vec& centre, double yaw_rad, double duration_s) {
  TrialSpec t;
  t.task = task;
  t.kind = kind;
  t.goal_m = centre;
  t.box_yaw_rad = yaw_rad;
  t.duration_s = duration_s;
  return t;
}

// n trials of a spec
void repeat(std::vector<TrialSpec>& trials, const TrialSpec& t, int n) {
  for (int i = 0; i < n; ++i) {
    trials.push_back(t);
  }
}

DatasetSpec multiple_tasks() {
  DatasetSpec d;
  d.name = "multiple_tasks";
  for (const bool train : {true, false}) {
    DatasetSplit split;
    split.name = train ? "train" : "test";
    const int bottle_half = train ? 3 : 5;
    const int box_n = train ? 6 : 3;
    auto& t = split.trials;
    repeat(t, reach("bottle_table", kBottleOnTable, {}, kBottle_s), bottle_half);
    repeat(t, reach("bottle_table", kBottleOnTable, {kOverTheObstacle}, kBottle_s), bottle_half);
    repeat(t, reach("bottle_box", kBottleOnBox, {}, kBottle_s), bottle_half);
    repeat(t, reach("bottle_box", kBottleOnBox, {kBesideTheObstacle}, kBottle_s), bottle_half);
    repeat(t, box("box_pick_low", TaskKind::kPick, {0.42, 0.0, 0.40}, 0.0, kPick_s), box_n);
    repeat(t, box("box_pick_mid", TaskKind::kPick, {0.40, -0.30, 0.62}, -0.6, kPick_s), box_n);
    repeat(t, box("box_pick_table", TaskKind::kPick, {0.48, 0.25, 0.88}, 0.45, kPick_s), box_n);
    repeat(t, box("box_place_floor", TaskKind::kPlace, {0.38, 0.0, 0.30}, 0.0, kPlace_s), box_n);
    repeat(t, box("box_place_table", TaskKind::kPlace, {0.45, 0.30, 0.88}, 0.5, kPlace_s), box_n);
    repeat(t, box("box_place_container", TaskKind::kPlace, {0.38, -0.40, 0.65}, -0.5, kPlace_s), box_n);
    repeat(t, box("box_place_hands", TaskKind::kPlace, {0.55, 0.0, 1.20}, 0.0, kPlace_s), box_n);
    d.splits.push_back(std::move(split));
  }
  return d;
}

DatasetSpec obstacles() {
  DatasetSpec d;
  d.name = "obstacles";
  const std::string task = "bottle_table";
  DatasetSplit train{"train", {}};
  // none; a box in between (over it); another obstacle (around it on the right)
  repeat(train.trials, reach(task, kBottleOnTable, {}, kObstacles_s), 2);
  repeat(train.trials, reach(task, kBottleOnTable, {kOverTheObstacle}, kObstacles_s), 2);
  repeat(train.trials, reach(task, kBottleOnTable, {Vec(0.30, -0.40, 1.00)}, kObstacles_s), 2);
  DatasetSplit test{"test", {}};
  // unseen: a small box approached by the right; a different, closer obstacle in front; the small box with a large
  // obstacle on the right, forcing the hand between the two
  repeat(test.trials, reach(task, kBottleOnTable, {Vec(0.32, -0.33, 1.02)}, kObstacles_s), 3);
  repeat(test.trials, reach(task, kBottleOnTable, {Vec(0.25, -0.22, 1.06)}, kObstacles_s), 3);
  repeat(test.trials, reach(task, kBottleOnTable, {Vec(0.30, -0.30, 1.08), Vec(0.38, -0.26, 1.00)}, kObstacles_s), 3);
  d.splits = {std::move(train), std::move(test)};
  return d;
}

DatasetSpec goals() {
  DatasetSpec d;
  d.name = "goals";
  const std::string task = "bottle_table";
  const double z = kBottleOnTable.z();
  DatasetSplit train{"train", {}};
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {0.38, -0.06}, {0.50, -0.06}, {0.34, -0.20}, {0.44, -0.20}, {0.54, -0.20}, {0.38, -0.36}, {0.50, -0.36}}) {
    train.trials.push_back(reach(task, Vec(x, y, z), {}, kGoals_s));
  }
  DatasetSplit test{"test", {}};
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0.41, -0.12}, {0.47, -0.12}, {0.38, -0.28},
                                                                  {0.44, -0.30}, {0.51, -0.28}, {0.44, -0.10},
                                                                  {0.36, -0.15}, {0.52, -0.15}, {0.42, -0.34},
                                                                  {0.47, -0.22}}) {
    test.trials.push_back(reach(task, Vec(x, y, z), {}, kGoals_s));
  }
  d.splits = {std::move(train), std::move(test)};
  return d;
}

// smooth measurement noise per segment axis: white noise through two first-order low-pass filters in cascade
// (time constant tau, pole rho = exp(-dt / tau)), scaled to the stationary std sigma; the cascade's stationary
// variance for unit input variance is (1 + rho^2) / (1 + rho)^2
struct Noise {
  Eigen::Matrix<double, 3, retarget::kSegmentCount> stage1 = Eigen::Matrix<double, 3, retarget::kSegmentCount>::Zero();
  Eigen::Matrix<double, 3, retarget::kSegmentCount> stage2 = Eigen::Matrix<double, 3, retarget::kSegmentCount>::Zero();
  double rho = 0.0;
  double sigma = 0.0;

  // one step of the filters
  void step(Random& rng) {
    const double gain = std::sqrt(1.0 - rho * rho);
    for (int s = 0; s < retarget::kSegmentCount; ++s) {
      for (int k = 0; k < 3; ++k) {
        stage1(k, s) = rho * stage1(k, s) + gain * rng.normal();
        stage2(k, s) = rho * stage2(k, s) + (1.0 - rho) * stage1(k, s);
      }
    }
  }
  // the noise of segment s
  Eigen::Vector3d value(int s) const {
    return sigma / std::sqrt((1.0 + rho * rho) / ((1.0 + rho) * (1.0 + rho))) * stage2.col(s);
  }
};

// a noise process started in its stationary regime (ten time constants of burn-in)
Noise make_noise(double sigma, double time_constant_s, Random& rng) {
  Noise n;
  n.rho = std::exp(-1.0 / (kInternalRateHz * time_constant_s));
  n.sigma = sigma;
  const int burn_in = static_cast<int>(std::ceil(10.0 * time_constant_s * kInternalRateHz));
  for (int i = 0; i < burn_in; ++i) {
    n.step(rng);
  }
  return n;
}

core::Trajectory empty_trajectory(const std::string& source, const std::vector<std::string>& names,
                                  const std::vector<std::string>& units, Eigen::Index rows, double rate_hz) {
  core::Trajectory t;
  t.source = source;
  t.names = names;
  t.units = units;
  t.values.setZero(rows, static_cast<Eigen::Index>(names.size()));
  t.time_s.resize(rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    t.time_s(i) = static_cast<double>(i) / rate_hz;
  }
  return t;
}

std::vector<std::string> segment_names(std::vector<std::string>& units) {
  std::vector<std::string> names;
  for (const std::string_view segment : io::kXsensSegments) {
    for (const char* suffix : {"_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz"}) {
      names.push_back(std::string(segment) + suffix);
      units.emplace_back(suffix[1] == 'q' ? "1" : "m");
    }
  }
  return names;
}

std::vector<std::string> joint_names(std::vector<std::string>& units) {
  std::vector<std::string> names;
  for (const std::string_view joint : io::kXsensJoints) {
    for (const char* suffix : {"_x", "_y", "_z"}) {
      names.push_back(std::string(joint) + suffix);
      units.emplace_back("deg");
    }
  }
  return names;
}

// the column names of io::load_dataset's paper layout
std::vector<std::string> paper_names(std::vector<std::string>& units) {
  std::vector<std::string> names = {"waist_z",     "right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x",
                                    "left_hand_y", "left_hand_z",  "com_x",        "com_y",        "com_z"};
  units.assign(names.size(), "m");
  for (const std::string& joint : io::paper_joint_names()) {
    names.push_back(joint);
    units.emplace_back("rad");
  }
  return names;
}

// rows of a matrix, comma-separated, each column scaled and written with its number of decimals ("%.<d>f"); a
// value that rounds to zero is written "0" (the robot layout's many joints at a zero home angle)
std::string format_rows(const Eigen::MatrixXd& values, const std::vector<int>& decimals, const std::vector<double>& scale) {
  fmt::memory_buffer out;
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (c > 0) {
        out.push_back(',');
      }
      const auto i = static_cast<std::size_t>(c);
      const double v = values(r, c) * scale[i];
      if (std::abs(v) < 0.5 * std::pow(10.0, -decimals[i])) {
        out.push_back('0');
      } else {
        fmt::format_to(std::back_inserter(out), "{:.{}f}", v, decimals[i]);
      }
    }
    out.push_back('\n');
  }
  return fmt::to_string(out);
}

}  // namespace

const std::vector<std::string>& dataset_names() {
  static const std::vector<std::string> names = {"multiple_tasks", "obstacles", "goals"};
  return names;
}

DatasetSpec dataset_spec(const std::string& name) {
  if (name == "multiple_tasks") return multiple_tasks();
  if (name == "obstacles") return obstacles();
  if (name == "goals") return goals();
  throw core::InputError(name, "unknown dataset: expected multiple_tasks, obstacles or goals");
}

GeneratedMotion generate_motion(const std::string& dataset, const std::string& split, const TrialSpec& trial, int id,
                                const GenerateOptions& options, const retarget::RetargetModel& model) {
  const int human_step = static_cast<int>(std::lround(kInternalRateHz / options.human_rate_hz));
  if (!(options.human_rate_hz > 0.0) || human_step < 1 ||
      std::abs(human_step * options.human_rate_hz - kInternalRateHz) > 1e-9) {
    throw core::InputError(fmt::format("{} Hz", options.human_rate_hz), "the human rate must divide 300 Hz");
  }
  const int robot_step = static_cast<int>(kInternalRateHz / kRobotRateHz);
  const std::string label = fmt::format("{}/{}/{}/{}", dataset, split, trial.task, id);
  Random rng(derive_seed(options.seed, label));
  Random noise_rng(derive_seed(options.seed, label + "/noise"));
  Random frame_rng(derive_seed(options.seed, label + "/frame"));
  const Skeleton skeleton = make_skeleton(options.stature_m);
  const MotionPlan plan = plan_motion(skeleton, trial, options.variability, rng);
  // the recording's Xsens global frame
  const double heading = frame_rng.uniform(-std::numbers::pi, std::numbers::pi);
  const Eigen::Vector3d offset(frame_rng.uniform(-options.frame_offset_m, options.frame_offset_m),
                               frame_rng.uniform(-options.frame_offset_m, options.frame_offset_m), 0.0);
  const Eigen::Matrix3d to_global = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();

  GeneratedMotion m;
  m.dataset = dataset;
  m.split = split;
  m.task = trial.task;
  m.id = id;
  m.alpha = plan.alpha;
  const int n = static_cast<int>(std::floor(plan.duration_s * kInternalRateHz + 1e-9)) + 1;
  const bool human = options.layout != Layout::kRobot;
  const bool robot = options.layout != Layout::kHuman;
  std::vector<std::string> units;
  if (human) {
    const auto rows = static_cast<Eigen::Index>((n - 1) / human_step + 1);
    std::vector<std::string> seg_units, joint_units;
    const std::vector<std::string> seg = segment_names(seg_units);
    const std::vector<std::string> joints = joint_names(joint_units);
    m.segments = empty_trajectory(label + "/human", seg, seg_units, rows, options.human_rate_hz);
    m.joints = empty_trajectory(label + "/human", joints, joint_units, rows, options.human_rate_hz);
  }
  if (robot) {
    const auto rows = static_cast<Eigen::Index>((n - 1) / robot_step + 1);
    const std::vector<std::string> names = paper_names(units);
    m.robot = empty_trajectory(label + "/robot", names, units, rows, kRobotRateHz);
  }

  const double dt = 1.0 / kInternalRateHz;
  Noise position_noise = make_noise(options.noise_position_m, options.noise_time_constant_s, noise_rng);
  Noise rotation_noise = make_noise(options.noise_orientation_rad, options.noise_time_constant_s, noise_rng);
  retarget::RetargetState state = retarget::make_retarget_state();
  {
    // teleoperation started in the calibration pose: S2's offsets are taken from it
    retarget::BodyPose calibration = pose_body(skeleton, plan.calibration);
    for (int s = 0; s < retarget::kSegmentCount; ++s) {
      const auto q = calibration.orientation_wxyz.col(s);
      const Eigen::Quaterniond turned = Eigen::Quaterniond(to_global) * Eigen::Quaterniond(q(0), q(1), q(2), q(3));
      calibration.orientation_wxyz.col(s) = Eigen::Vector4d(turned.w(), turned.x(), turned.y(), turned.z());
      calibration.position_m.col(s) = to_global * Eigen::Vector3d(calibration.position_m.col(s)) + offset;
    }
    retarget::calibrate(model, state, calibration);
  }
  Eigen::Matrix<double, 4, retarget::kSegmentCount> previous_q = Eigen::Matrix<double, 4, retarget::kSegmentCount>::Zero();
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    retarget::BodyPose pose = pose_body(skeleton, command_at(skeleton, plan, t));
    if (k > 0) {
      position_noise.step(noise_rng);
      rotation_noise.step(noise_rng);
    }
    for (int s = 0; s < retarget::kSegmentCount; ++s) {
      const auto q = pose.orientation_wxyz.col(s);
      const Eigen::Vector3d w = rotation_noise.value(s);
      const Eigen::Quaterniond jitter(Eigen::AngleAxisd(w.norm(), w.norm() > 0.0 ? Eigen::Vector3d(w / w.norm())
                                                                                  : Eigen::Vector3d::UnitX()));
      Eigen::Quaterniond turned(Eigen::Quaterniond(to_global) * jitter * Eigen::Quaterniond(q(0), q(1), q(2), q(3)));
      turned.normalize();
      Eigen::Vector4d wxyz(turned.w(), turned.x(), turned.y(), turned.z());
      if (k > 0 && wxyz.dot(previous_q.col(s)) < 0.0) {
        wxyz = -wxyz;  // the same rotation, continuous with the previous sample
      }
      previous_q.col(s) = wxyz;
      pose.orientation_wxyz.col(s) = wxyz;
      pose.position_m.col(s) = to_global * (Eigen::Vector3d(pose.position_m.col(s)) + position_noise.value(s)) + offset;
    }
    if (human && k % human_step == 0) {
      const Eigen::Index row = k / human_step;
      for (int s = 0; s < retarget::kSegmentCount; ++s) {
        m.segments.values.row(row).segment<3>(7 * s) = pose.position_m.col(s).transpose();
        m.segments.values.row(row).segment<4>(7 * s + 3) = pose.orientation_wxyz.col(s).transpose();
      }
      const auto angles = retarget::joint_angles_rad(pose);
      for (int j = 0; j < retarget::kJointCount; ++j) {
        m.joints.values.row(row).segment<3>(3 * j) = angles.col(j).transpose() * (180.0 / std::numbers::pi);
      }
    }
    if (robot && k % robot_step == 0) {
      const retarget::RobotReference r = retarget::retarget_step(model, state, pose);
      auto row = m.robot.values.row(k / robot_step);
      row(0) = r.waist_z_m;
      row.segment<3>(1) = r.right_hand_m.transpose();
      row.segment<3>(4) = r.left_hand_m.transpose();
      row(7) = r.com_x_m;
      row(8) = r.com_y_m;
      row(9) = r.com_z_m;
      row.segment(10, model.robot.q_home_rad.size()) = model.robot.q_home_rad.transpose();
      for (std::size_t p = 0; p < retarget::kPostureJoints.size(); ++p) {
        row(10 + model.posture_index[p]) = r.posture_rad[p];
      }
    }
  }
  return m;
}

void generate_dataset(const std::string& dataset, const GenerateOptions& options,
                      const retarget::RetargetModel& model, const std::function<void(const GeneratedMotion&)>& sink) {
  const DatasetSpec spec = dataset_spec(dataset);
  for (const DatasetSplit& split : spec.splits) {
    std::map<std::string, int> count;
    for (const TrialSpec& trial : split.trials) {
      sink(generate_motion(spec.name, split.name, trial, ++count[trial.task], options, model));
    }
  }
}

std::vector<std::pair<fs::path, std::string>> motion_files(const GeneratedMotion& m, Layout layout) {
  std::vector<std::pair<fs::path, std::string>> files;
  const fs::path base = fs::path(m.dataset) / m.split;
  const std::string id = std::to_string(m.id);
  if (layout != Layout::kRobot && m.segments.n_samples() > 0) {
    const fs::path folder = base / "human" / m.task;
    std::vector<int> decimals;
    std::vector<double> scale;
    for (int s = 0; s < retarget::kSegmentCount; ++s) {
      for (int k = 0; k < 7; ++k) {
        decimals.push_back(k < 3 ? 5 : 4);
        scale.push_back(k < 3 ? 1.0 : io::kXsensQuaternionScale);
      }
    }
    files.emplace_back(folder / ("p" + id + ".csv"), format_rows(m.segments.values, decimals, scale));
    files.emplace_back(folder / (id + ".csv"),
                       format_rows(m.joints.values, std::vector<int>(io::kXsensJointColumns, 3),
                                   std::vector<double>(io::kXsensJointColumns, 1.0)));
  }
  if (layout != Layout::kHuman && m.robot.n_samples() > 0) {
    const fs::path folder = base / "robot" / m.task;
    const Eigen::MatrixXd& v = m.robot.values;
    auto cols = [](Eigen::Index n) { return std::vector<int>(static_cast<std::size_t>(n), 4); };
    auto ones = [](Eigen::Index n) { return std::vector<double>(static_cast<std::size_t>(n), 1.0); };
    files.emplace_back(folder / ("p" + id + ".csv"), format_rows(v.leftCols(7), cols(7), ones(7)));
    // joint angles to 1 mrad (0.06 deg), positions to 0.1 mm
    files.emplace_back(folder / (id + ".csv"), format_rows(v.rightCols(v.cols() - 10),
                                                           std::vector<int>(static_cast<std::size_t>(v.cols() - 10), 3),
                                                           ones(v.cols() - 10)));
    files.emplace_back(folder / ("c" + id + ".csv"), format_rows(v.middleCols(7, 3), cols(3), ones(3)));
  }
  return files;
}

void write_motion(const fs::path& out, const GeneratedMotion& motion, Layout layout) {
  for (const auto& [path, text] : motion_files(motion, layout)) {
    core::write_file_atomic(out / path, text);
  }
}

}  // namespace prescient::generate
