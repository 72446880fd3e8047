// promp/promp_test_util.hpp: shared helpers of the ProMP tests — random priors, synthetic 3-D hand tasks of known
// shape (minimum-jerk segments through a via-point) and relative matrix errors.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/promp/promp.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::promp::testing {

// a measured number: in the XML report and on stdout
inline void report(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::printf("[ measured ] %s = %.3g\n", key.c_str(), value);
}

// ||a - b||_F / ||b||_F
inline double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

// weights w_i = mean + L z_i with L random, z ~ N(0, I): demonstrations that lie exactly in the basis span
inline std::vector<Eigen::VectorXd> random_weights(int k, int n_demos, std::mt19937& rng, double spread = 0.3) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd mean(k);
  for (int i = 0; i < k; ++i) mean(i) = std::sin(3.0 * i / k) + 0.5;
  Eigen::MatrixXd l(k, k);
  for (int r = 0; r < k; ++r)
    for (int c = 0; c < k; ++c) l(r, c) = spread * normal(rng) / std::sqrt(static_cast<double>(k));
  std::vector<Eigen::VectorXd> out;
  for (int d = 0; d < n_demos; ++d) {
    Eigen::VectorXd z(k);
    for (int i = 0; i < k; ++i) z(i) = normal(rng);
    out.push_back(mean + l * z);
  }
  return out;
}

// a demonstration phi(v)^T w at n uniformly spaced phases of [0, 1]
inline Demo demo_from_weights(const Basis& basis, const Eigen::VectorXd& w, int n_samples) {
  Demo d;
  d.phase = Eigen::VectorXd::LinSpaced(n_samples, 0.0, 1.0);
  d.value = basis.matrix(d.phase) * w;
  return d;
}

// a prior learned from n_demos demonstrations in the span of the basis
inline ProMP random_prior(const Basis& basis, int n_demos, unsigned seed, double obs_noise_var = 1e-4) {
  std::mt19937 rng(seed);
  std::vector<Demo> demos;
  for (const Eigen::VectorXd& w : random_weights(basis.n_basis, n_demos, rng))
    demos.push_back(demo_from_weights(basis, w, 200));
  return fit(basis, demos, obs_noise_var);
}

// minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1]
inline double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

// a hand task: start -> via (reached at normalised time via_time) -> goal, minimum-jerk segments
struct TaskShape {
  std::string name;
  Eigen::Vector3d start, via, goal;
  double via_time = 0.5;
};

// position at normalised time tau in [0, 1]
inline Eigen::Vector3d shape_at(const TaskShape& s, const Eigen::Vector3d& via, const Eigen::Vector3d& goal,
                                double tau) {
  if (tau <= s.via_time) return s.start + (via - s.start) * min_jerk(tau / s.via_time);
  return via + (goal - via) * min_jerk((tau - s.via_time) / (1.0 - s.via_time));
}

// four tasks from the same start, moving in clearly different directions
inline std::vector<TaskShape> task_shapes() {
  const Eigen::Vector3d start(0.30, -0.20, 0.90);
  return {
      {"drop", start, Eigen::Vector3d(0.30, -0.35, 0.70), Eigen::Vector3d(0.20, -0.40, 0.50), 0.5},
      {"lift", start, Eigen::Vector3d(0.35, -0.20, 1.30), Eigen::Vector3d(0.50, -0.10, 1.20), 0.5},
      {"push", start, Eigen::Vector3d(0.55, -0.20, 0.95), Eigen::Vector3d(0.75, -0.20, 0.95), 0.4},
      {"sweep", start, Eigen::Vector3d(0.40, 0.10, 0.90), Eigen::Vector3d(0.40, 0.30, 1.00), 0.6},
  };
}

// one recording of a task at 100 Hz: via and goal perturbed by ~1 cm, duration uniform in [2, 3] s
inline core::Motion make_motion(const TaskShape& shape, std::mt19937& rng, const std::string& id) {
  std::normal_distribution<double> offset(0.0, 0.01);
  std::uniform_real_distribution<double> duration_dist(2.0, 3.0);
  const Eigen::Vector3d via = shape.via + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  const Eigen::Vector3d goal = shape.goal + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  const double duration = duration_dist(rng);
  const int n = static_cast<int>(std::floor(duration * 100.0)) + 1;
  core::Motion m;
  m.task = shape.name;
  m.id = id;
  core::Trajectory& t = m.trajectory;
  t.source = shape.name + "/" + id + ".csv";
  t.names = {"right_hand_x", "right_hand_y", "right_hand_z"};
  t.units = {"m", "m", "m"};
  t.time_s.resize(n);
  t.values.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    t.time_s(i) = 0.01 * i;
    t.values.row(i) = shape_at(shape, via, goal, t.time_s(i) / (0.01 * (n - 1))).transpose();
  }
  return m;
}

// n_demos recordings of each of the four tasks
inline std::vector<core::Motion> make_dataset(int n_demos, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<core::Motion> motions;
  for (const TaskShape& s : task_shapes())
    for (int d = 0; d < n_demos; ++d) motions.push_back(make_motion(s, rng, std::to_string(d + 1)));
  return motions;
}

// times since start and values of a motion that is a task's prior mean time-scaled by alpha (duration T / alpha)
inline void scaled_mean(const TaskModel& task, double alpha, Eigen::VectorXd& t_rel, Eigen::MatrixXd& values) {
  const int n = static_cast<int>(std::floor(task.mean_duration_s / alpha * 100.0)) + 1;
  t_rel = Eigen::VectorXd::LinSpaced(n, 0.0, 0.01 * (n - 1));
  values.resize(n, static_cast<Eigen::Index>(task.promps.size()));
  for (int i = 0; i < n; ++i)
    for (std::size_t s = 0; s < task.promps.size(); ++s)
      values(i, static_cast<Eigen::Index>(s)) = mean_at(task.promps[s], phase_of(task, alpha, t_rel(i)));
}

}  // namespace prescient::promp::testing
