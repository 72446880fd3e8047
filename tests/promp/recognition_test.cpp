// promp/recognition_test.cpp: tests of motion onset, task recognition (S17) and time modulation (S18 and the
// continuous speed-factor search) on synthetic 3-D hand tasks of known shape and speed.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "prescient/promp/recognition.hpp"
#include "promp_test_util.hpp"

namespace prescient::promp {
namespace {

class RecognitionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { library_ = new TaskLibrary(train(testing::make_dataset(6, 42), TrainOptions{})); }
  static void TearDownTestSuite() { delete library_; }
  static TaskLibrary* library_;
};
TaskLibrary* RecognitionTest::library_ = nullptr;

// the first `fraction` of a motion's rows (at least one)
int rows_of(const core::Trajectory& t, double fraction) {
  return std::max(1, static_cast<int>(std::floor(fraction * t.n_samples())));
}

TEST_F(RecognitionTest, RecognisesEachTaskFromTheFirstThirtyPercent) {
  std::mt19937 rng(2024);  // other draws than the training set
  const std::vector<testing::TaskShape> shapes = testing::task_shapes();
  for (int trial = 0; trial < 3; ++trial) {
    for (std::size_t k = 0; k < shapes.size(); ++k) {
      const core::Motion m = testing::make_motion(shapes[k], rng, "test" + std::to_string(trial));
      const core::Trajectory& t = m.trajectory;
      const Eigen::VectorXd t_rel = t.time_s.array() - t.time_s(0);
      const int n = rows_of(t, 0.3);
      for (AlphaCriterion criterion : {AlphaCriterion::kLikelihood, AlphaCriterion::kMeanDistance}) {
        RecognitionOptions options;
        options.criterion = criterion;
        const Recognition r = recognise(*library_, t_rel, t.values, n, options);
        EXPECT_EQ(r.task, static_cast<int>(k)) << m.task << " trial " << trial;
        EXPECT_GT(r.confidence, 0.0) << m.task;
        EXPECT_LE(r.confidence, 1.0) << m.task;
        ASSERT_EQ(r.task_costs.size(), 4u);
        for (std::size_t j = 0; j < 4; ++j)
          if (j != k) {
            EXPECT_GT(r.task_costs[j], r.task_costs[k]) << m.task << " vs " << shapes[j].name;
          }
        EXPECT_GE(r.phase, 0.0);
        EXPECT_LE(r.phase, 1.0);
        // the true speed factor is T / T_observed
        const double true_alpha = library_->tasks[k].mean_duration_s / t.duration_s();
        EXPECT_NEAR(r.alpha, true_alpha, 0.1 * true_alpha) << m.task;
        EXPECT_NEAR(r.duration_s, library_->tasks[k].mean_duration_s / r.alpha, 1e-12);
        EXPECT_NEAR(r.phase, phase_of(library_->tasks[k], r.alpha, t_rel(n - 1)), 1e-15);
        EXPECT_GT(r.cost, 0.0);
        EXPECT_LT(r.cost, 0.01);  // within 1 cm on average of the chosen task's mean
      }
    }
  }
}

TEST_F(RecognitionTest, ConfidenceIsTheMarginToTheRunnerUp) {
  std::mt19937 rng(5);
  const core::Motion m = testing::make_motion(testing::task_shapes()[1], rng, "c");
  const Eigen::VectorXd t_rel = m.trajectory.time_s;
  const Recognition r = recognise(*library_, t_rel, m.trajectory.values, rows_of(m.trajectory, 0.3), {});
  std::vector<double> costs = r.task_costs;
  std::sort(costs.begin(), costs.end());
  EXPECT_NEAR(r.confidence, (costs[1] - costs[0]) / costs[1], 1e-12);
  EXPECT_DOUBLE_EQ(r.task_costs[static_cast<std::size_t>(r.task)], costs[0]);
  // one task: confidence 1
  TaskLibrary one;
  one.options = library_->options;
  one.tasks = {library_->tasks[1]};
  const Recognition single = recognise(one, t_rel, m.trajectory.values, 50, {});
  EXPECT_EQ(single.task, 0);
  EXPECT_EQ(single.confidence, 1.0);
  // no observations: nothing recognised
  EXPECT_EQ(recognise(*library_, t_rel, m.trajectory.values, 0, {}).task, -1);
  EXPECT_EQ(recognise(TaskLibrary{}, t_rel, m.trajectory.values, 10, {}).task, -1);
}

// estimate_alpha on the task's own mean time-scaled by alpha
class TimeModulation : public RecognitionTest, public ::testing::WithParamInterface<double> {};

TEST_P(TimeModulation, ContinuousSearchFindsTheSpeedFactor) {
  const double alpha = GetParam();
  for (AlphaCriterion criterion : {AlphaCriterion::kLikelihood, AlphaCriterion::kMeanDistance}) {
    for (double fraction : {0.3, 0.5, 1.0}) {
      for (std::size_t k = 0; k < library_->tasks.size(); ++k) {
        const TaskModel& task = library_->tasks[k];
        Eigen::VectorXd t_rel;
        Eigen::MatrixXd values;
        testing::scaled_mean(task, alpha, t_rel, values);
        const int n = std::max(2, static_cast<int>(fraction * static_cast<double>(t_rel.size())));
        RecognitionOptions options;
        options.alpha_prior_scale = 0.0;  // the flat search (maximum likelihood); the prior is tested below
        options.criterion = criterion;
        bool at_bound = true;
        const double estimate = estimate_alpha(task, t_rel, values, n, options, &at_bound);
        EXPECT_NEAR(estimate, alpha, 0.02 * alpha)
            << task.name << " fraction " << fraction << " criterion " << static_cast<int>(criterion);
        EXPECT_FALSE(at_bound) << task.name;
        if (fraction == 0.3 && k == 0)
          testing::report(std::string("alpha_rel_error_") +
                              (criterion == AlphaCriterion::kLikelihood ? "lik_" : "dist_") + std::to_string(alpha),
                          std::abs(estimate - alpha) / alpha);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Promp, TimeModulation, ::testing::Values(0.8, 1.0, 1.25, 1.6));

TEST_F(RecognitionTest, DiscreteSearchPicksADemonstratedSpeedFactor) {
  // S18: alpha among S_alpha_k only; the one nearest the true factor
  const TaskModel& task = library_->tasks[2];
  RecognitionOptions options;
  options.continuous_alpha = false;
  for (double alpha : {0.8, 1.0, 1.25}) {
    Eigen::VectorXd t_rel;
    Eigen::MatrixXd values;
    testing::scaled_mean(task, alpha, t_rel, values);
    const int n = static_cast<int>(t_rel.size()) / 2;
    const double estimate = estimate_alpha(task, t_rel, values, n, options);
    double nearest = task.alphas.front();
    for (double a : task.alphas)
      if (std::abs(a - alpha) < std::abs(nearest - alpha)) nearest = a;
    bool found = false;
    for (double a : task.alphas) found = found || a == estimate;
    EXPECT_TRUE(found) << estimate;
    EXPECT_EQ(estimate, nearest) << alpha;
  }
}

TEST_F(RecognitionTest, SpeedFactorOutsideTheSearchRangeIsFlagged) {
  const TaskModel& task = library_->tasks[1];
  RecognitionOptions options;  // alpha in [0.5, 2]
  options.alpha_prior_scale = 0.0;  // the flat search (maximum likelihood); the prior is tested below
  for (double alpha : {3.0, 2.3, 0.45, 0.4}) {
    Eigen::VectorXd t_rel;
    Eigen::MatrixXd values;
    testing::scaled_mean(task, alpha, t_rel, values);
    const int n = static_cast<int>(t_rel.size()) / 2;
    for (AlphaCriterion criterion : {AlphaCriterion::kLikelihood, AlphaCriterion::kMeanDistance}) {
      options.criterion = criterion;
      bool at_bound = false;
      const double estimate = estimate_alpha(task, t_rel, values, n, options, &at_bound);
      EXPECT_TRUE(at_bound) << alpha;
      EXPECT_NEAR(estimate, alpha > 1.0 ? options.alpha_max : options.alpha_min, 0.02) << alpha;
    }
    // and recognise reports it
    const Recognition r = recognise(*library_, t_rel, values, n, options);
    EXPECT_EQ(r.task, 1);
    EXPECT_TRUE(r.alpha_at_bound) << alpha;
  }
  // a wider range contains it again
  options.alpha_max = 4.0;
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 3.0, t_rel, values);
  bool at_bound = true;
  const double estimate = estimate_alpha(task, t_rel, values, static_cast<int>(t_rel.size()) / 2, options, &at_bound);
  EXPECT_FALSE(at_bound);
  EXPECT_NEAR(estimate, 3.0, 0.06);
}

TEST_F(RecognitionTest, MuchSlowerMotionIsFlaggedByTheLikelihoodSearch) {
  RecognitionOptions options;
  options.alpha_prior_scale = 0.0;  // the flat search (maximum likelihood); the prior is tested below
  for (std::size_t k = 0; k < library_->tasks.size(); ++k) {
    for (double alpha : {0.3, 0.35}) {
      for (double fraction : {0.3, 0.5, 1.0}) {
        Eigen::VectorXd t_rel;
        Eigen::MatrixXd values;
        testing::scaled_mean(library_->tasks[k], alpha, t_rel, values);
        bool at_bound = false;
        const int n = static_cast<int>(fraction * static_cast<double>(t_rel.size()));
        const double estimate = estimate_alpha(library_->tasks[k], t_rel, values, n, options, &at_bound);
        EXPECT_TRUE(at_bound) << library_->tasks[k].name << " alpha " << alpha << " fraction " << fraction;
        EXPECT_NEAR(estimate, 0.5, 0.02) << library_->tasks[k].name << " alpha " << alpha << " fraction " << fraction;
      }
    }
  }
}

TEST_F(RecognitionTest, RefineAlphaSearchesLocally) {
  const TaskModel& task = library_->tasks[2];
  RecognitionWorkspace workspace = make_workspace(*library_);
  ASSERT_EQ(workspace.alphas.size(), 4u);
  ASSERT_EQ(workspace.phi.size(), 20);
  ASSERT_EQ(workspace.posterior.signals.size(), 3u);
  for (AlphaCriterion criterion : {AlphaCriterion::kLikelihood, AlphaCriterion::kMeanDistance}) {
    RecognitionOptions options;
    options.alpha_prior_scale = 0.0;  // the flat search (maximum likelihood); the prior is tested below
    options.criterion = criterion;
    for (double alpha : {0.9, 1.2}) {
      Eigen::VectorXd t_rel;
      Eigen::MatrixXd values;
      testing::scaled_mean(task, alpha, t_rel, values);
      const int n = static_cast<int>(t_rel.size()) / 2;
      // from 1.0 within [1/1.3, 1.3]: finds the true factor
      EXPECT_NEAR(refine_alpha(task, t_rel, values, n, 1.0, 0.3, 40, options, workspace), alpha, 0.02 * alpha);
      // a range that excludes the truth ends near its edge
      const double stuck = refine_alpha(task, t_rel, values, n, alpha * 1.5, 0.1, 40, options, workspace);
      EXPECT_NEAR(stuck, alpha * 1.5 / 1.1, 0.01) << alpha;
    }
    // the search range is clipped to [alpha_min, alpha_max]
    Eigen::VectorXd t_rel;
    Eigen::MatrixXd values;
    testing::scaled_mean(task, 3.0, t_rel, values);
    const double clipped =
        refine_alpha(task, t_rel, values, static_cast<int>(t_rel.size()) / 2, 1.9, 0.5, 40, options, workspace);
    EXPECT_LE(clipped, options.alpha_max);
    EXPECT_GT(clipped, 1.9);
    // an empty range returns the start
    EXPECT_EQ(refine_alpha(task, t_rel, values, 10, 2.5, 0.1, 40, options, workspace), 2.5);
  }
}

TEST_F(RecognitionTest, WorkspaceRecognitionEqualsTheAllocatingOne) {
  std::mt19937 rng(99);
  RecognitionWorkspace workspace = make_workspace(*library_);
  Recognition out;
  for (const testing::TaskShape& shape : testing::task_shapes()) {
    const core::Motion m = testing::make_motion(shape, rng, "w");
    const int n = rows_of(m.trajectory, 0.4);
    const Recognition a = recognise(*library_, m.trajectory.time_s, m.trajectory.values, n, {});
    recognise(*library_, m.trajectory.time_s, m.trajectory.values, n, {}, workspace, out);
    EXPECT_EQ(a.task, out.task);
    EXPECT_EQ(a.alpha, out.alpha);
    EXPECT_EQ(a.confidence, out.confidence);
    EXPECT_EQ(a.alpha_at_bound, out.alpha_at_bound);
    EXPECT_EQ(a.cost, out.cost);
    EXPECT_EQ(a.phase, out.phase);
    EXPECT_EQ(a.duration_s, out.duration_s);
    EXPECT_EQ(a.task_costs, out.task_costs);
    EXPECT_EQ(library_->tasks[static_cast<std::size_t>(out.task)].name, shape.name);
  }
  // no observations: the result is reset
  recognise(*library_, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Zero(1, 3), 0, {}, workspace, out);
  EXPECT_EQ(out.task, -1);
}

TEST_F(RecognitionTest, LikelihoodCostOfColumnsAndStride) {
  const TaskModel& task = library_->tasks[1];
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 1.1, t_rel, values);
  values.col(0).array() += 0.004;  // off the mean, so every term differs
  values.col(1).array() -= 0.002;
  TaskPosterior post = make_task_posterior(task);
  const int n = 120;
  // stride 3 = stride 1 on every third row
  const int n_sub = (n + 2) / 3;
  Eigen::VectorXd t_sub(n_sub);
  Eigen::MatrixXd v_sub(n_sub, 3);
  for (int i = 0; i < n_sub; ++i) t_sub(i) = t_rel(3 * i), v_sub.row(i) = values.row(3 * i);
  EXPECT_DOUBLE_EQ(likelihood_cost(task, 1.1, t_rel, values, n, post, 16.0, {}, 3),
                   likelihood_cost(task, 1.1, t_sub, v_sub, n_sub, post, 16.0));
  // columns {2}: the cost of a task holding that signal only
  TaskModel single = task;
  single.signals = {task.signals[2]};
  single.units = {task.units[2]};
  single.promps = {task.promps[2]};
  TaskPosterior single_post = make_task_posterior(single);
  const Eigen::MatrixXd v2 = values.col(2);
  EXPECT_DOUBLE_EQ(likelihood_cost(task, 1.1, t_rel, values, n, post, 16.0, {2}),
                   likelihood_cost(single, 1.1, t_rel, v2, n, single_post, 16.0));
  EXPECT_NE(likelihood_cost(task, 1.1, t_rel, values, n, post, 16.0, {0}),
            likelihood_cost(task, 1.1, t_rel, values, n, post, 16.0, {2}));
  // the speed search restricted to a column still finds the speed
  RecognitionOptions options;
  options.alpha_prior_scale = 0.0;  // the flat search (maximum likelihood); the prior is tested below
  options.alpha_columns = {2};  // z: lift moves mostly up
  options.alpha_stride = 4;
  EXPECT_NEAR(estimate_alpha(task, t_rel, values, n, options), 1.1, 0.022);
}

TEST_F(RecognitionTest, AlignmentCostIsTheMeanAbsoluteDistance) {
  const TaskModel& task = library_->tasks[0];
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 1.0, t_rel, values);
  Eigen::VectorXd scratch(20);
  const int n = 100;
  EXPECT_LT(alignment_cost(task, 1.0, t_rel, values, n, scratch), 1e-15);
  // shifted by 3 mm in every signal: the per-observation, per-signal cost is 3 mm
  const Eigen::MatrixXd shifted = values.array() + 0.003;
  EXPECT_NEAR(alignment_cost(task, 1.0, t_rel, shifted, n, scratch), 0.003, 1e-12);
  // minus 3 mm: the absolute value
  const Eigen::MatrixXd below = values.array() - 0.003;
  EXPECT_NEAR(alignment_cost(task, 1.0, t_rel, below, n, scratch), 0.003, 1e-12);
  EXPECT_EQ(alignment_cost(task, 1.0, t_rel, values, 0, scratch), 0.0);
  // a wrong speed costs more
  EXPECT_GT(alignment_cost(task, 1.3, t_rel, values, n, scratch), 1e-3);
}

TEST_F(RecognitionTest, LikelihoodCostPrefersTheTrueSpeedAndTask) {
  const TaskModel& task = library_->tasks[3];
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 1.0, t_rel, values);
  TaskPosterior post = make_task_posterior(task);
  const int n = static_cast<int>(t_rel.size()) / 2;
  const double at_true = likelihood_cost(task, 1.0, t_rel, values, n, post, 16.0);
  EXPECT_TRUE(std::isfinite(at_true));
  EXPECT_LT(at_true, likelihood_cost(task, 0.8, t_rel, values, n, post, 16.0));
  EXPECT_LT(at_true, likelihood_cost(task, 1.25, t_rel, values, n, post, 16.0));
  // the cost resets the posterior itself: the same value twice
  EXPECT_EQ(at_true, likelihood_cost(task, 1.0, t_rel, values, n, post, 16.0));
  // another task explains these observations worse
  TaskPosterior other = make_task_posterior(library_->tasks[0]);
  EXPECT_LT(at_true, likelihood_cost(library_->tasks[0], 1.0, t_rel, values, n, other, 16.0));
  EXPECT_EQ(likelihood_cost(task, 1.0, t_rel, values, 0, post, 16.0), 0.0);
}

// a trajectory at rest until `onset`, then moving at `speed` m/s along x in the columns [first, first + 3)
core::Trajectory onset_trajectory(int n, int onset, double speed, int first, int n_columns) {
  core::Trajectory t;
  t.source = "onset";
  t.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, 0.01 * (n - 1));
  t.values = Eigen::MatrixXd::Constant(n, n_columns, 0.2);
  for (int i = 0; i < n_columns; ++i) t.names.push_back("c" + std::to_string(i)), t.units.push_back("m");
  for (int i = onset + 1; i < n; ++i) t.values(i, first) = 0.2 + speed * 0.01 * (i - onset);
  return t;
}

TEST(DetectOnset, FindsTheFirstSampleAboveTheSpeedThreshold) {
  // at rest until sample 37, then 0.5 m/s: the speed (x_{i+1} - x_i) / dt exceeds 0.1 m/s from sample 37 on
  const core::Trajectory t = onset_trajectory(100, 37, 0.5, 0, 3);
  EXPECT_EQ(detect_onset(t, {0}, 0.1), 37);
  EXPECT_EQ(detect_onset(t, {0}, 0.49), 37);
  EXPECT_EQ(detect_onset(t, {0}, 0.51), -1);  // never that fast
  // a slow drift below the threshold before the onset is ignored
  core::Trajectory drift = t;
  for (int i = 0; i <= 37; ++i) drift.values(i, 1) = 0.2 + 0.05 * 0.01 * i;  // 5 cm/s in y
  EXPECT_EQ(detect_onset(drift, {0}, 0.1), 37);
  EXPECT_EQ(detect_onset(drift, {0}, 0.01), 0);  // but not below it
  // uneven time stamps: the speed uses the actual dt
  core::Trajectory uneven = t;
  for (int i = 0; i < 100; ++i) uneven.time_s(i) = 0.02 * i;  // same displacements, twice the dt: 0.25 m/s
  EXPECT_EQ(detect_onset(uneven, {0}, 0.2), 37);
  EXPECT_EQ(detect_onset(uneven, {0}, 0.3), -1);
}

TEST(DetectOnset, AnyOfSeveralGroups) {
  // the second group (columns 3..5) moves first, at sample 20
  core::Trajectory t = onset_trajectory(80, 50, 1.0, 0, 6);
  for (int i = 21; i < 80; ++i) t.values(i, 5) = 0.2 - 0.8 * 0.01 * (i - 20);  // 0.8 m/s in z
  EXPECT_EQ(detect_onset(t, {0, 3}, 0.3), 20);
  EXPECT_EQ(detect_onset(t, {0}, 0.3), 50);
  EXPECT_EQ(detect_onset(t, {3}, 0.3), 20);
  EXPECT_EQ(detect_onset(t, {3}, 0.9), -1);
  EXPECT_EQ(detect_onset(t, {0, 3}, 0.9), 50);
  EXPECT_EQ(detect_onset(t, {}, 0.1), -1);
  // a trajectory with one sample has no speed
  EXPECT_EQ(detect_onset(core::slice(t, 0, 1), {0}, 0.0), -1);
}

TEST_F(RecognitionTest, OnsetOfASyntheticMotion) {
  // a motion preceded by 0.5 s at rest at the start point: the onset lies at the end of the rest
  std::mt19937 rng(8);
  const core::Motion m = testing::make_motion(testing::task_shapes()[0], rng, "o");
  core::Trajectory t;
  const int rest = 50, n = m.trajectory.n_samples();
  t.time_s = Eigen::VectorXd::LinSpaced(rest + n, 0.0, 0.01 * (rest + n - 1));
  t.values.resize(rest + n, 3);
  for (int i = 0; i < rest; ++i) t.values.row(i) = m.trajectory.values.row(0);
  t.values.bottomRows(n) = m.trajectory.values;
  t.names = m.trajectory.names;
  t.units = m.trajectory.units;
  const int onset = detect_onset(t, {0}, 0.05);
  // minimum jerk starts with zero speed: the threshold is crossed a little after the rest ends
  EXPECT_GE(onset, rest);
  EXPECT_LT(onset, rest + 40);
  // and the speed there exceeds the threshold, the one before does not
  const double speed_after = (t.values.row(onset + 1) - t.values.row(onset)).norm() / 0.01;
  const double speed_before = (t.values.row(onset) - t.values.row(onset - 1)).norm() / 0.01;
  EXPECT_GT(speed_after, 0.05);
  EXPECT_LE(speed_before, 0.05);
}

}  // namespace
}  // namespace prescient::promp

namespace prescient::promp {
namespace {
// the MAP speed search shrinks the flat estimate towards the demonstrations' speeds, more with more weight
TEST_F(RecognitionTest, SpeedPriorShrinksTowardsTheDemonstratedSpeeds) {
  const TaskModel& task = library_->tasks[0];
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 1.5, t_rel, values);  // faster than every demonstration
  const int n = static_cast<int>(0.2 * static_cast<double>(t_rel.size()));
  double prior_mean = 0.0;
  for (double a : task.alphas) prior_mean += std::log(a);
  prior_mean = std::exp(prior_mean / static_cast<double>(task.alphas.size()));
  RecognitionOptions options;
  options.alpha_prior_scale = 0.0;
  const double flat = estimate_alpha(task, t_rel, values, n, options);
  EXPECT_NEAR(flat, 1.5, 0.03);
  options.alpha_prior_scale = 1.0;
  double previous = flat;
  for (double weight : {10.0, 100.0, 1000.0, 10000.0}) {
    options.alpha_prior_weight = weight;
    const double map = estimate_alpha(task, t_rel, values, n, options);
    EXPECT_LT(map, previous + 1e-6) << "weight " << weight;  // monotone towards the prior
    EXPECT_GT(map, prior_mean - 1e-6) << "weight " << weight;  // never past it
    previous = map;
  }
  EXPECT_LT(previous, 0.5 * (flat + prior_mean));  // a heavy prior wins
}
}  // namespace
}  // namespace prescient::promp
