// promp/allocation_test.cpp: the real-time path (condition, reset, mean_at/std_at with scratch) allocates nothing.
// The counters: tests/counting_allocator.hpp (operator new always, malloc outside the sanitizer builds; Eigen's heap
// goes through malloc).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <new>
#include <random>
#include <vector>

#include "counting_allocator.hpp"
#include "prescient/promp/promp.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"
#include "promp_test_util.hpp"

namespace prescient::promp {
namespace {

using tests::AllocationCount;
using tests::sink;

TEST(Allocation, TheCountersSeeAllocations) {
  // the counting itself works, or the zero deltas below mean nothing
  {
    const AllocationCount count;
    auto* p = new double(3.0);
    sink(p);
    auto* a = new double[10];
    sink(a);
    delete p;
    delete[] a;
    EXPECT_EQ(count.news(), 2);
  }
  {
    const AllocationCount count;
    std::vector<double> v(100, 1.0);
    sink(v.data());
    EXPECT_EQ(count.news(), 1);
    EXPECT_GT(v[3], 0.0);
  }
  {
    struct alignas(64) Wide {
      double x[8];
    };
    const AllocationCount count;
    auto* w = new Wide;
    sink(w);
    auto* n = new (std::nothrow) double;
    sink(n);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(w) % 64, 0u);
    delete w;
    delete n;
    EXPECT_EQ(count.news(), 2);
  }
  if (tests::counts_malloc()) {
    const AllocationCount count;
    Eigen::VectorXd v = Eigen::VectorXd::Random(64);
    Eigen::MatrixXd m(30, 30);
    m.setZero();
    sink(v.data());
    sink(m.data());
    EXPECT_GE(count.mallocs(), 2);  // Eigen's heap goes through malloc
    EXPECT_GT(v.size() + m.size(), 0);
  }
}

TEST(Allocation, ConditioningTwentySignalsTenThousandTimesAllocatesNothing) {
  const Basis basis{30, 0.035};
  std::vector<ProMP> priors;
  for (unsigned s = 0; s < 20; ++s) priors.push_back(testing::random_prior(basis, 40, 50 + s));
  std::vector<Posterior> posts;
  for (const ProMP& p : priors) posts.push_back(make_posterior(p));
  // observations prepared beforehand
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> phase(0.0, 1.0), value(-1.0, 1.0);
  std::vector<Observation> obs(10000);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    obs[i].phase = phase(rng);
    obs[i].value = value(rng);
    obs[i].derivative_order = i % 3 == 0 ? 1 : 0;
    obs[i].phase_rate = 0.4;
  }
  Eigen::VectorXd s1(30), s2(30);
  double checksum = 0.0;
  int ok = 0;

  const AllocationCount count;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const std::size_t s = i % 20;
    if (i % 2000 == 1999) reset(priors[s], posts[s]);
    ok += condition(priors[s], posts[s], obs[i]) == ConditionStatus::kOk;
    checksum += mean_at(posts[s], basis, obs[i].phase, s1) + std_at(posts[s], basis, obs[i].phase, s1, s2);
  }
  const long news = count.news(), mallocs = count.mallocs();

  EXPECT_EQ(news, 0);
  EXPECT_EQ(mallocs, 0);
  EXPECT_EQ(ok, 10000);
  EXPECT_TRUE(std::isfinite(checksum));
  for (const Posterior& p : posts) EXPECT_GT(p.n_observations, 0);
}

TEST(Allocation, TaskPosteriorResetAndRecognitionCostsAllocateNothing) {
  const TaskLibrary lib = train(testing::make_dataset(4, 3), TrainOptions{});
  const TaskModel& task = lib.tasks[0];
  TaskPosterior post = make_task_posterior(task);
  Eigen::VectorXd t_rel;
  Eigen::MatrixXd values;
  testing::scaled_mean(task, 1.1, t_rel, values);
  Eigen::VectorXd scratch(task.promps.front().basis.n_basis);
  double total = 0.0;

  const AllocationCount count;
  for (int rep = 0; rep < 20; ++rep) {
    reset(task, post);
    total += alignment_cost(task, 1.1, t_rel, values, 100, scratch);
    total += likelihood_cost(task, 1.1, t_rel, values, 100, post, 16.0);
  }
  EXPECT_EQ(count.news(), 0);
  EXPECT_EQ(count.mallocs(), 0);
  EXPECT_TRUE(std::isfinite(total));
}

TEST(Allocation, RecognitionWithAWorkspaceAllocatesNothing) {
  // "no heap allocation once out.task_costs has the library's size"
  const TaskLibrary lib = train(testing::make_dataset(4, 3), TrainOptions{});
  RecognitionWorkspace workspace = make_workspace(lib);
  std::mt19937 rng(4);
  const core::Motion m = testing::make_motion(testing::task_shapes()[3], rng, "a");
  Recognition out;
  out.task_costs.resize(lib.tasks.size());
  RecognitionOptions options;
  options.alpha_stride = 2;
  options.criterion = AlphaCriterion::kMeanDistance;
  const std::vector<RecognitionOptions> all = {RecognitionOptions{}, options};

  const AllocationCount count;
  int correct = 0;
  for (const RecognitionOptions& o : all) {
    for (int n : {30, 60, 90}) {
      recognise(lib, m.trajectory.time_s, m.trajectory.values, n, o, workspace, out);
      correct += out.task == 3;
      const double refined =
          refine_alpha(lib.tasks[3], m.trajectory.time_s, m.trajectory.values, n, out.alpha, 0.1, 20, o, workspace);
      correct += std::isfinite(refined);
    }
  }
  const long news = count.news(), mallocs = count.mallocs();
  EXPECT_EQ(news, 0);
  EXPECT_EQ(mallocs, 0);
  EXPECT_EQ(correct, 12);
}

TEST(Allocation, RecognitionWithSpeedColumnsAndAWorkspaceAllocatesNothing) {
  const TaskLibrary lib = train(testing::make_dataset(4, 3), TrainOptions{});
  RecognitionWorkspace workspace = make_workspace(lib);
  std::mt19937 rng(4);
  const core::Motion m = testing::make_motion(testing::task_shapes()[3], rng, "a");
  Recognition out;
  out.task_costs.resize(lib.tasks.size());
  RecognitionOptions options;
  options.alpha_columns = {0, 1, 2};
  const AllocationCount count;
  for (int n : {30, 60, 90}) recognise(lib, m.trajectory.time_s, m.trajectory.values, n, options, workspace, out);
  EXPECT_EQ(count.news(), 0);
  EXPECT_EQ(count.mallocs(), 0);
}

}  // namespace
}  // namespace prescient::promp
