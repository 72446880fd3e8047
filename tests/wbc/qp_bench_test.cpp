// wbc/qp_bench_test.cpp: benchmark statistics, generator guarantees, and the solver's speed on controller QPs.
#include "prescient/wbc/qp_bench.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "sanitizers.hpp"

namespace prescient::wbc {
namespace {

using tests::kSanitized;  // instrumented builds time shorter sequences and assert nothing on speed
#if defined(NDEBUG)
constexpr bool kOptimised = !kSanitized;
#else
constexpr bool kOptimised = false;
#endif

TEST(QpBench, StatisticsAreOrderedAndCountEverySolve) {
  ControllerQpSpec spec;
  spec.n = 40;
  spec.m = 20;
  const std::vector<QpProblem> problems = make_controller_like_sequence(spec, 30, 10, 1);
  const QpBenchResult bench = bench_qp_solver(problems, {}, 2);
  EXPECT_EQ(bench.n_problems, 30);
  EXPECT_EQ(bench.repetitions, 2);
  for (const QpTimingStats* stats : {&bench.cold, &bench.warm}) {
    EXPECT_EQ(stats->n_solves, 60);
    EXPECT_EQ(stats->n_optimal, 60);
    EXPECT_GT(stats->median_us, 0.0);
    EXPECT_LE(stats->median_us, stats->p99_us);
    EXPECT_LE(stats->p99_us, stats->max_us);
    EXPECT_LE(stats->best_median_us, stats->best_p99_us);
    EXPECT_LE(stats->best_p99_us, stats->max_us);
    EXPECT_GT(stats->mean_iterations, 0.0);
  }
  EXPECT_LT(bench.warm.mean_iterations, bench.cold.mean_iterations);
}

TEST(QpBench, KnownOptimumSatisfiesItsConstraintsAndActiveSet) {
  std::mt19937_64 rng(2);
  ControllerQpSpec spec;
  spec.n = 50;
  spec.m = 30;
  spec.n_equalities = 8;
  const QpWithOptimum q = make_qp_with_known_optimum(spec, 20, rng);
  const Eigen::VectorXd ax = q.problem.A * q.x;
  int active = 0;
  for (int i = 0; i < spec.m; ++i) {
    EXPECT_LE(q.problem.lbA(i), ax(i) + 1e-12);
    EXPECT_GE(q.problem.ubA(i), ax(i) - 1e-12);
    active += q.active_A[i] != QpActivity::kInactive ? 1 : 0;
  }
  for (int j = 0; j < spec.n; ++j) {
    EXPECT_LE(q.problem.lb(j), q.x(j));
    EXPECT_GE(q.problem.ub(j), q.x(j));
    active += q.active_x[j] != QpActivity::kInactive ? 1 : 0;
  }
  EXPECT_EQ(active, 28);
}

TEST(QpBench, SequenceKeepsItsShapeAndDriftsSmoothly) {
  ControllerQpSpec spec;
  spec.n = 38;
  spec.m = 12;
  const std::vector<QpProblem> seq = make_controller_like_sequence(spec, 40, 20, 4);
  ASSERT_EQ(seq.size(), 40U);
  for (std::size_t k = 1; k < seq.size(); ++k) {
    EXPECT_EQ(seq[k].n, 38);
    EXPECT_EQ(seq[k].m, 12);
    EXPECT_LT((seq[k].A - seq[k - 1].A).norm(), 0.2 * seq[k].A.norm());
    for (int i = 0; i < spec.m; ++i) {
      EXPECT_EQ(seq[k].lbA(i) == seq[k].ubA(i), i < spec.n_equalities);
    }
  }
}

// the controller-sized figures of the solver on this machine, best of 3 passes per QP so that a busy machine does
// not hide them (printed; the assertion is loose so that slow or instrumented builds pass: the target is a median
// of at most 100 us warm-started in a Release build). pull sets how many constraints end active.
TEST(QpBench, ControllerSizedSequenceTiming) {
  struct Case {
    int n, m, n_equalities;
    double pull;
  };
  for (const Case& c : {Case{38, 20, 13, 0.3}, Case{38, 20, 13, 1.0}, Case{70, 60, 13, 0.3}, Case{70, 60, 13, 0.5},
                        Case{70, 60, 13, 1.5}}) {
    ControllerQpSpec spec;
    spec.n = c.n;
    spec.m = c.m;
    spec.n_equalities = c.n_equalities;
    spec.hessian_condition = 1e5;
    spec.pull = c.pull;
    const int ticks = kSanitized ? 50 : 1000;
    const std::vector<QpProblem> seq = make_controller_like_sequence(spec, ticks, 100, 42);
    QpWorkspace ws = make_qp_workspace(c.n, c.m);
    QpResult r = make_qp_result(c.n, c.m);
    double active = 0.0;
    for (const QpProblem& p : seq) {
      ASSERT_EQ(solve_qp(p, {}, ws, r), QpStatus::kOptimal);
      active += r.n_active;
    }
    const QpBenchResult b = bench_qp_solver(seq, {}, kSanitized ? 1 : 3);
    std::printf(
        "[ qp ] n %d m %d, %d equalities, %.1f active on average, %d ticks: cold median %.1f us p99 %.1f us"
        " (%.1f changes), warm median %.1f us p99 %.1f us (%.1f changes)\n",
        c.n, c.m, c.n_equalities, active / ticks, ticks, b.cold.best_median_us, b.cold.best_p99_us,
        b.cold.mean_iterations, b.warm.best_median_us, b.warm.best_p99_us, b.warm.mean_iterations);
    EXPECT_EQ(b.cold.n_optimal, b.cold.n_solves);
    EXPECT_EQ(b.warm.n_optimal, b.warm.n_solves);
    if (kOptimised) {
      EXPECT_LT(b.warm.best_median_us, 5000.0);
    }
  }
}

}  // namespace
}  // namespace prescient::wbc
