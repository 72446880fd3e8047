// promp/task_library_test.cpp: tests of learning tasks from labelled motions and of conditioning/predicting a
// whole task, on synthetic 3-D hand tasks of known shape.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/core/error.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/promp/task_library.hpp"
#include "prescient/promp/recognition.hpp"
#include "promp_test_util.hpp"

namespace prescient::promp {
namespace {

using core::kNaN;

class TaskLibraryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    motions_ = new std::vector<core::Motion>(testing::make_dataset(6, 42));
    library_ = new TaskLibrary(train(*motions_, TrainOptions{}));
  }
  static void TearDownTestSuite() {
    delete library_;
    delete motions_;
  }
  static std::vector<core::Motion>* motions_;
  static TaskLibrary* library_;
};
std::vector<core::Motion>* TaskLibraryTest::motions_ = nullptr;
TaskLibrary* TaskLibraryTest::library_ = nullptr;

TEST_F(TaskLibraryTest, OneTaskPerLabelSortedByName) {
  const TaskLibrary& lib = *library_;
  ASSERT_EQ(lib.tasks.size(), 4u);
  EXPECT_EQ(lib.tasks[0].name, "drop");
  EXPECT_EQ(lib.tasks[1].name, "lift");
  EXPECT_EQ(lib.tasks[2].name, "push");
  EXPECT_EQ(lib.tasks[3].name, "sweep");
  EXPECT_EQ(lib.find("push"), 2);
  EXPECT_EQ(lib.find("wave"), -1);
  EXPECT_EQ(lib.n_signals(), 3);
  EXPECT_EQ(TaskLibrary{}.n_signals(), 0);
  for (const TaskModel& t : lib.tasks) {
    EXPECT_EQ(t.n_demos, 6);
    EXPECT_EQ(t.signals, (std::vector<std::string>{"right_hand_x", "right_hand_y", "right_hand_z"}));
    EXPECT_EQ(t.units, (std::vector<std::string>{"m", "m", "m"}));
    ASSERT_EQ(t.promps.size(), 3u);
    for (const ProMP& p : t.promps) {
      EXPECT_EQ(p.n_demos, 6);
      EXPECT_EQ(p.basis.n_basis, 20);
      EXPECT_EQ(p.mean_w.size(), 20);
    }
  }
}

TEST_F(TaskLibraryTest, DurationsAndSpeedFactors) {
  for (std::size_t k = 0; k < 4; ++k) {
    const TaskModel& t = library_->tasks[k];
    double sum = 0.0;
    std::vector<double> durations;
    for (const core::Motion& m : *motions_)
      if (m.task == t.name) durations.push_back(m.trajectory.duration_s()), sum += m.trajectory.duration_s();
    ASSERT_EQ(durations.size(), 6u);
    const double mean = sum / 6.0;
    EXPECT_NEAR(t.mean_duration_s, mean, 1e-12);
    ASSERT_EQ(t.alphas.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(t.alphas[i], mean / durations[i], 1e-12);
    EXPECT_GT(t.mean_duration_s, 2.0);
    EXPECT_LT(t.mean_duration_s, 3.0);
  }
}

TEST_F(TaskLibraryTest, PriorMeanFollowsTheTaskShape) {
  // the learned mean at phase v is close to the noise-free task shape at normalised time v (demos vary by ~1 cm)
  const std::vector<testing::TaskShape> shapes = testing::task_shapes();
  for (std::size_t k = 0; k < 4; ++k) {
    const TaskModel& t = library_->tasks[k];
    double worst = 0.0;
    for (int i = 0; i <= 100; ++i) {
      const double v = i / 100.0;
      const Eigen::Vector3d truth = testing::shape_at(shapes[k], shapes[k].via, shapes[k].goal, v);
      for (int s = 0; s < 3; ++s)
        worst = std::max(worst, std::abs(mean_at(t.promps[static_cast<std::size_t>(s)], v) - truth(s)));
    }
    EXPECT_LT(worst, 0.02) << t.name;
    // the spread at the goal reflects the ~1 cm goal variation, at the common start it is small
    for (int s = 0; s < 3; ++s) {
      const ProMP& p = t.promps[static_cast<std::size_t>(s)];
      EXPECT_LT(std_at(p, 0.0), 2e-3) << t.name << " " << s;
      EXPECT_GT(std_at(p, 1.0), 1e-3) << t.name << " " << s;
      EXPECT_LT(std_at(p, 1.0), 3e-2) << t.name << " " << s;
    }
  }
}

TEST_F(TaskLibraryTest, ObservationNoiseIsTwoPercentOfTheSpread) {
  // obs_noise_rel 0.02 of the signal's RMS spread about its mean, floor 1e-4
  const TaskModel& t = library_->tasks[static_cast<std::size_t>(library_->find("lift"))];
  double sq = 0.0;
  int n = 0;
  for (const core::Motion& m : *motions_) {
    if (m.task != "lift") continue;
    const Eigen::VectorXd z = m.trajectory.values.col(2);
    sq += (z.array() - z.mean()).square().sum();
    n += static_cast<int>(z.size());
  }
  // the trainer maps each demo onto phase [0, 1] exactly (rate 1 / T_i): no padding, so this is its spread
  const double expected_std = 0.02 * std::sqrt(sq / n);
  EXPECT_GT(expected_std, 1e-4);  // above the floor
  EXPECT_NEAR(std::sqrt(t.promps[2].obs_noise_var), expected_std, 1e-3 * expected_std);
  TrainOptions floor;
  floor.obs_noise_min = 0.5;
  const TaskLibrary floored = train(*motions_, floor);
  EXPECT_DOUBLE_EQ(floored.tasks[0].promps[0].obs_noise_var, 0.25);
}

TEST_F(TaskLibraryTest, PhaseOfIsClampedToTheUnitInterval) {
  const TaskModel& t = library_->tasks[0];
  for (double alpha : {0.5, 1.0, 2.0}) {
    for (int i = -100; i <= 1000; ++i) {
      const double time = 0.01 * i;
      const double v = phase_of(t, alpha, time);
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
      const double unclamped = alpha * time / t.mean_duration_s;
      if (unclamped >= 0.0 && unclamped <= 1.0) {
        EXPECT_NEAR(v, unclamped, 1e-15);
      }
    }
  }
  EXPECT_EQ(phase_of(t, 1.0, t.mean_duration_s), 1.0);
  EXPECT_EQ(phase_of(t, 1.0, -3.0), 0.0);
  EXPECT_EQ(phase_of(t, 1.0, 1e9), 1.0);
  EXPECT_NEAR(phase_of(t, 2.0, 0.25 * t.mean_duration_s), 0.5, 1e-15);
}

TEST_F(TaskLibraryTest, ConditionRowsAndPredictFollowTheObservedMotion) {
  // a new recording of "push": conditioning on its first half predicts the second half better than the prior
  std::mt19937 rng(777);
  const core::Motion m = testing::make_motion(testing::task_shapes()[2], rng, "new");
  const TaskModel& t = library_->tasks[2];
  const core::Trajectory& traj = m.trajectory;
  const double alpha = t.mean_duration_s / traj.duration_s();  // the true speed factor
  const int half = traj.n_samples() / 2;
  TaskPosterior post = make_task_posterior(t);
  ASSERT_EQ(post.signals.size(), 3u);
  EXPECT_EQ(post.scratch.size(), 20);
  EXPECT_EQ(condition_rows(t, post, alpha, traj.time_s, traj.values, 0, half), 0);
  for (const Posterior& p : post.signals) EXPECT_EQ(p.n_observations, half);
  Eigen::MatrixXd mean, std;
  predict(t, post, alpha, traj.time_s, mean, &std);
  ASSERT_EQ(mean.rows(), traj.n_samples());
  ASSERT_EQ(mean.cols(), 3);
  ASSERT_EQ(std.rows(), traj.n_samples());
  TaskPosterior prior_post = make_task_posterior(t);
  Eigen::MatrixXd prior_mean;
  predict(t, prior_post, alpha, traj.time_s, prior_mean);
  double err_post = 0.0, err_prior = 0.0, err_seen = 0.0;
  for (int i = half; i < traj.n_samples(); ++i) {
    err_post = std::max(err_post, (mean.row(i) - traj.values.row(i)).norm());
    err_prior = std::max(err_prior, (prior_mean.row(i) - traj.values.row(i)).norm());
  }
  for (int i = 0; i < half; ++i) err_seen = std::max(err_seen, (mean.row(i) - traj.values.row(i)).norm());
  EXPECT_LT(err_seen, 2e-3);  // the observed part is tracked to a few mm
  EXPECT_LT(err_post, err_prior);
  EXPECT_LT(err_post, 0.03);
  // the std shrinks where observed, stays wider at the end
  EXPECT_LT(std(half / 2, 0), 0.5 * std_at(t.promps[0], phase_of(t, alpha, traj.time_s(half / 2))) + 1e-9);
  EXPECT_GT(std(traj.n_samples() - 1, 0), std(half / 2, 0));
  // predict without std gives the same mean
  Eigen::MatrixXd mean2;
  predict(t, post, alpha, traj.time_s, mean2);
  EXPECT_EQ(mean, mean2);

  // reset goes back to the prior
  reset(t, post);
  for (std::size_t s = 0; s < 3; ++s) {
    EXPECT_EQ(post.signals[s].mean_w, t.promps[s].mean_w);
    EXPECT_EQ(post.signals[s].n_observations, 0);
  }
}

TEST_F(TaskLibraryTest, ConditionRowsCountsNonFiniteValues) {
  const TaskModel& t = library_->tasks[1];
  TaskPosterior post = make_task_posterior(t);
  Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(10, 0.0, 0.09);
  Eigen::MatrixXd values = Eigen::MatrixXd::Constant(10, 3, 0.5);
  values(2, 0) = kNaN;
  values(4, 1) = kNaN;
  values(4, 2) = kNaN;
  EXPECT_EQ(condition_rows(t, post, 1.0, times, values, 0, 10), 3);
  EXPECT_EQ(post.signals[0].n_observations, 9);
  EXPECT_EQ(post.signals[1].n_observations, 9);
  EXPECT_EQ(post.signals[2].n_observations, 9);
  ASSERT_TRUE(post.signals[0].mean_w.allFinite());
  // rows [first, last) only
  reset(t, post);
  EXPECT_EQ(condition_rows(t, post, 1.0, times, values, 5, 8), 0);
  EXPECT_EQ(post.signals[0].n_observations, 3);
}

TEST_F(TaskLibraryTest, ConditionRowsScalesTheObservationNoise) {
  // noise_scale multiplies each signal's obs_noise_var: the same as conditioning one by one with that variance
  const TaskModel& t = library_->tasks[3];
  std::mt19937 rng(12);
  const core::Motion m = testing::make_motion(testing::task_shapes()[3], rng, "n");
  const double alpha = 1.05;
  TaskPosterior scaled = make_task_posterior(t), unit = make_task_posterior(t), manual = make_task_posterior(t);
  EXPECT_EQ(condition_rows(t, scaled, alpha, m.trajectory.time_s, m.trajectory.values, 0, 60, 9.0), 0);
  EXPECT_EQ(condition_rows(t, unit, alpha, m.trajectory.time_s, m.trajectory.values, 0, 60), 0);
  for (int i = 0; i < 60; ++i) {
    for (std::size_t s = 0; s < 3; ++s) {
      Observation o;
      o.phase = phase_of(t, alpha, m.trajectory.time_s(i));
      o.value = m.trajectory.values(i, static_cast<Eigen::Index>(s));
      o.noise_var = 9.0 * t.promps[s].obs_noise_var;
      condition(t.promps[s], manual.signals[s], o);
    }
  }
  Eigen::VectorXd s1(20), s2(20);
  for (std::size_t s = 0; s < 3; ++s) {
    EXPECT_EQ(scaled.signals[s].mean_w, manual.signals[s].mean_w);
    EXPECT_EQ(scaled.signals[s].cov_sqrt, manual.signals[s].cov_sqrt);
    // a noisier observation leaves more spread at the observed phases
    const double v = phase_of(t, alpha, m.trajectory.time_s(30));
    EXPECT_GT(std_at(scaled.signals[s], t.promps[s].basis, v, s1, s2),
              1.5 * std_at(unit.signals[s], t.promps[s].basis, v, s1, s2));
  }
}

TEST(TaskLibrary, TrainRejectsInconsistentInput) {
  std::vector<core::Motion> motions = testing::make_dataset(3, 5);
  EXPECT_THROW(train({}, TrainOptions{}), std::invalid_argument);
  // a recording with other signals, named in the error
  std::vector<core::Motion> other = motions;
  other[4].trajectory.names[1] = "left_hand_y";
  try {
    train(other, TrainOptions{});
    FAIL() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), other[4].trajectory.source);
  }
  // another task with other signals (each task consistent on its own)
  std::vector<core::Motion> other_task = motions;
  for (core::Motion& m : other_task)
    if (m.task == "sweep") m.trajectory.names[2] = "waist_z";
  EXPECT_THROW(train(other_task, TrainOptions{}), core::InputError);
  // a single-sample demonstration
  std::vector<core::Motion> short_one = motions;
  short_one[0].trajectory = core::slice(short_one[0].trajectory, 0, 1);
  EXPECT_THROW(train(short_one, TrainOptions{}), core::InputError);
  EXPECT_THROW(train_task("x", {}, TrainOptions{}), std::invalid_argument);
}

TEST(TaskLibrary, TrainTaskMapsEachDemoToTheUnitPhase) {
  // two demos of one straight line at different speeds: x(t) = t / T_i; the learned mean is the line v
  std::vector<core::Motion> demos(2);
  for (int d = 0; d < 2; ++d) {
    const double duration = d == 0 ? 2.0 : 4.0;
    core::Trajectory& t = demos[static_cast<std::size_t>(d)].trajectory;
    const int n = static_cast<int>(duration * 100.0) + 1;
    t.source = "line" + std::to_string(d);
    t.names = {"x"};
    t.units = {"m"};
    t.time_s = Eigen::VectorXd::LinSpaced(n, 5.0, 5.0 + duration);  // a time origin that is not 0
    t.values = (t.time_s.array() - 5.0).matrix() / duration;
  }
  const TaskModel task = train_task("line", {&demos[0], &demos[1]}, TrainOptions{});
  EXPECT_NEAR(task.mean_duration_s, 3.0, 1e-12);
  EXPECT_NEAR(task.alphas[0], 1.5, 1e-12);
  EXPECT_NEAR(task.alphas[1], 0.75, 1e-12);
  for (double v : {0.05, 0.3, 0.5, 0.8, 0.95}) {
    EXPECT_NEAR(mean_at(task.promps[0], v), v, 2e-3) << v;
    EXPECT_LT(std_at(task.promps[0], v), 1e-3) << v;  // both demos are the same curve in phase
  }
}

TEST(TaskLibrary, OnsetDelayIsTheMeanTimeToTheFirstFastHandSample) {
  // at rest, then 0.5 m/s in y from sample 30 (0.3 s) and from sample 50 (0.5 s): onset delays 0.3 and 0.5 s
  std::vector<core::Motion> demos(2);
  for (int d = 0; d < 2; ++d) {
    const int onset = d == 0 ? 30 : 50;
    core::Trajectory& t = demos[static_cast<std::size_t>(d)].trajectory;
    t.source = "onset" + std::to_string(d);
    t.names = {"waist_z", "right_hand_x", "right_hand_y", "right_hand_z"};
    t.units = {"m", "m", "m", "m"};
    t.time_s = Eigen::VectorXd::LinSpaced(200, 10.0, 11.99);
    t.values = Eigen::MatrixXd::Constant(200, 4, 0.4);
    for (int i = onset + 1; i < 200; ++i) t.values(i, 2) = 0.4 + 0.5 * 0.01 * (i - onset);
  }
  TrainOptions options;
  options.onset_displacement = 0.0;  // the speed rule, onset_speed 0.1 m/s
  TaskModel task = train_task("o", {&demos[0], &demos[1]}, options);
  EXPECT_NEAR(task.onset_delay_s, 0.4, 1e-9);
  // faster than the hand moves: no onset is found, which counts as 0
  options.onset_speed = 0.6;
  task = train_task("o", {&demos[0], &demos[1]}, options);
  EXPECT_NEAR(task.onset_delay_s, 0.0, 1e-12);
  // no hand signals: 0
  for (core::Motion& m : demos) m.trajectory.names = {"a", "b", "c", "d"};
  task = train_task("o", {&demos[0], &demos[1]}, TrainOptions{});
  EXPECT_EQ(task.onset_delay_s, 0.0);
}

TEST(TaskLibrary, OnsetDelayByDisplacementIsBackDatedToWhereTheSlowMotionBegan) {
  // at rest, then 0.045 m/s in y (slower than the 0.1 m/s of the speed rule, which never fires) from sample 30
  // (0.3 s) and 50 (0.5 s), noise-free: the hand is 2 cm away at sample 75 / 95; the onset is back-dated to the
  // last sample where the hand had moved less than 4 mm in the 0.2 s before: 8 samples of 0.45 mm after the start,
  // sample 38 / 58 (0.38 / 0.58 s; mean 0.48 s). A demonstration that never moves 2 cm does not count (mean over
  // the others).
  std::vector<core::Motion> demos(3);
  for (int d = 0; d < 3; ++d) {
    const int onset = d == 0 ? 30 : 50;
    const double speed = d == 2 ? 0.001 : 0.045;  // the third: 1 mm/s, 1.5 mm in all
    core::Trajectory& t = demos[static_cast<std::size_t>(d)].trajectory;
    t.source = "slow" + std::to_string(d);
    t.names = {"waist_z", "right_hand_x", "right_hand_y", "right_hand_z"};
    t.units = {"m", "m", "m", "m"};
    t.time_s = Eigen::VectorXd::LinSpaced(200, 10.0, 11.99);
    t.values = Eigen::MatrixXd::Constant(200, 4, 0.4);
    for (int i = onset + 1; i < 200; ++i) t.values(i, 2) = 0.4 + speed * 0.01 * (i - onset);
  }
  TrainOptions options;  // onset_displacement 0.02 m over 1 s, back-dated to 4 mm in 0.2 s
  EXPECT_EQ(detect_onset(demos[0].trajectory, {1}, options), 38);
  EXPECT_EQ(detect_onset(demos[1].trajectory, {1}, options), 58);
  EXPECT_EQ(detect_onset(demos[2].trajectory, {1}, options), -1);
  TaskModel task = train_task("o", {&demos[0], &demos[1], &demos[2]}, options);
  EXPECT_NEAR(task.onset_delay_s, 0.48, 1e-9);
  // the speed rule misses all three
  options.onset_displacement = 0.0;
  EXPECT_EQ(detect_onset(demos[0].trajectory, {1}, options), -1);
  task = train_task("o", {&demos[0], &demos[1], &demos[2]}, options);
  EXPECT_EQ(task.onset_delay_s, 0.0);
}

TEST(TaskLibrary, OnsetByDisplacementIgnoresASlowDriftAndBackDatesAReachOnTopOfIt) {
  // a drift of 1 cm/s in x (2 cm take 2 s, longer than the 1 s window) never marks an onset; a reach of 0.5 m/s
  // in y on top of it from sample 100 does (2 cm from the pose 1 s earlier at sample 104), back-dated to sample
  // 100, the last one whose 0.2 s before saw less than 4 mm (the drift's 2 mm)
  core::Trajectory t;
  t.names = {"right_hand_x", "right_hand_y", "right_hand_z"};
  t.units = {"m", "m", "m"};
  t.time_s = Eigen::VectorXd::LinSpaced(300, 0.0, 2.99);
  t.values = Eigen::MatrixXd::Zero(300, 3);
  for (int i = 0; i < 300; ++i) t.values(i, 0) = 0.01 * 0.01 * i;
  TrainOptions options;
  EXPECT_EQ(detect_onset(t, {0}, options), -1);
  for (int i = 101; i < 300; ++i) t.values(i, 1) = 0.5 * 0.01 * (i - 100);
  EXPECT_EQ(detect_onset(t, {0}, options), 100);
  // from a row in the middle of the reach: the reference is not older than that row, and the back-dating stops
  // there; from the drift alone (rows 0-100 only): none
  EXPECT_EQ(detect_onset_displacement(t.time_s, t.values, t.n_samples(), {0}, options, 150), 150);
  EXPECT_EQ(detect_onset_displacement(t.time_s, t.values, 101, {0}, options, 20), -1);
}

}  // namespace
}  // namespace prescient::promp
