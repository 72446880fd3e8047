// wbc/qp_solver_test.cpp: the QP solver on hand-made problems, its statuses, allocation freedom, Ipopt agreement.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "counting_allocator.hpp"
#include "prescient/wbc/qp.hpp"
#include "prescient/wbc/qp_bench.hpp"
#include "prescient/wbc/qp_json.hpp"
#include "sanitizers.hpp"
#include "wbc/ipopt_reference.hpp"

namespace prescient::wbc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using tests::kSanitized;  // instrumented builds run shorter sequences and fewer Ipopt problems

// a problem from dense literals
QpProblem small_problem(const Eigen::MatrixXd& h, const Eigen::VectorXd& g, const Eigen::MatrixXd& a,
                        const Eigen::VectorXd& lba, const Eigen::VectorXd& uba, const Eigen::VectorXd& lb,
                        const Eigen::VectorXd& ub) {
  QpProblem p;
  p.n = static_cast<int>(g.size());
  p.m = static_cast<int>(a.rows());
  p.H = h;
  p.g = g;
  p.A = a;
  p.lbA = lba;
  p.ubA = uba;
  p.lb = lb;
  p.ub = ub;
  return p;
}

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double value : values) {
    v(i++) = value;
  }
  return v;
}

struct Solved {
  QpStatus status;
  QpResult result;
};

Solved solve(const QpProblem& p, QpOptions options = {}) {
  QpWorkspace ws = make_qp_workspace(p.n, p.m);
  QpResult result = make_qp_result(p.n, p.m);
  const QpStatus status = solve_qp(p, options, ws, result);
  return {status, result};
}

// max |H x + g - Aᵀ y_A - y_x|: the stationarity residual of a result
double stationarity_residual(const QpProblem& p, const QpResult& r) {
  const Eigen::VectorXd residual = p.H.selfadjointView<Eigen::Lower>() * r.x + p.g - p.A.transpose() * r.y_A - r.y_x;
  return residual.lpNorm<Eigen::Infinity>();
}

// the largest violation of any side at x, per unit row norm
double max_violation(const QpProblem& p, const Eigen::VectorXd& x) {
  double worst = 0.0;
  const Eigen::VectorXd ax = p.A * x;
  for (int i = 0; i < p.m; ++i) {
    const double norm = std::max(p.A.row(i).norm(), 1e-300);
    worst = std::max({worst, (p.lbA(i) - ax(i)) / norm, (ax(i) - p.ubA(i)) / norm});
  }
  for (int j = 0; j < p.n; ++j) {
    worst = std::max({worst, p.lb(j) - x(j), x(j) - p.ub(j)});
  }
  return worst;
}

// ---------------------------------------------------------------------------------------------------------------
// hand-made problems with known optima

TEST(QpSolver, UnconstrainedOptimumIsTheNewtonStep) {
  const Eigen::MatrixXd h = (Eigen::MatrixXd(2, 2) << 4.0, 1.0, 1.0, 3.0).finished();
  const Eigen::VectorXd g = vec({1.0, 2.0});
  const QpProblem p = small_problem(h, g, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0), Eigen::VectorXd(0),
                                    vec({-kInf, -kQpInfinity}), vec({kInf, kQpInfinity}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  const Eigen::VectorXd expected = -h.ldlt().solve(g);
  EXPECT_LT((s.result.x - expected).norm(), 1e-14);
  EXPECT_EQ(s.result.n_active, 0);
  EXPECT_NEAR(s.result.objective, 0.5 * expected.dot(h * expected) + g.dot(expected), 1e-14);
}

TEST(QpSolver, BoundsActiveAtBothSidesWithSignedMultipliers) {
  // min ½|x - (2, -3)|², -1 ≤ x ≤ 1  ->  x = (1, -1), y_x = x - c = (-1, 2)
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({-2.0, 3.0}), Eigen::MatrixXd(0, 2),
                                    Eigen::VectorXd(0), Eigen::VectorXd(0), vec({-1.0, -1.0}), vec({1.0, 1.0}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({1.0, -1.0})).norm(), 1e-14);
  EXPECT_EQ(s.result.active_x[0], QpActivity::kUpper);
  EXPECT_EQ(s.result.active_x[1], QpActivity::kLower);
  EXPECT_NEAR(s.result.y_x(0), -1.0, 1e-14);
  EXPECT_NEAR(s.result.y_x(1), 2.0, 1e-14);
  EXPECT_EQ(s.result.n_active, 2);
}

TEST(QpSolver, EqualityRowGivesTheProjection) {
  // min ½|x|² subject to x1 + x2 = 1  ->  x = (½, ½), y = ½
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2),
                                    (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished(), vec({1.0}), vec({1.0}),
                                    vec({-kInf, -kInf}), vec({kInf, kInf}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({0.5, 0.5})).norm(), 1e-15);
  EXPECT_EQ(s.result.active_A[0], QpActivity::kEquality);
  EXPECT_NEAR(s.result.y_A(0), 0.5, 1e-15);
}

TEST(QpSolver, EqualityWithNegativeMultiplierStays) {
  // min ½|x - (1, 1)|² subject to x1 + x2 = 0  ->  x = 0, y = -1 (an equality multiplier may be negative)
  const QpProblem p =
      small_problem(Eigen::MatrixXd::Identity(2, 2), vec({-1.0, -1.0}), (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished(),
                    vec({0.0}), vec({0.0}), vec({-kInf, -kInf}), vec({kInf, kInf}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT(s.result.x.norm(), 1e-15);
  EXPECT_NEAR(s.result.y_A(0), -1.0, 1e-15);
}

TEST(QpSolver, TwoSidedRowActiveAtItsUpperSide) {
  // min ½|x - (3, 3)|² subject to -1 ≤ x1 + x2 ≤ 2, x2 ≤ 0.5  ->  x = (1.5, 0.5)
  const Eigen::MatrixXd a = (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished();
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({-3.0, -3.0}), a, vec({-1.0}), vec({2.0}),
                                    vec({-kInf, -kInf}), vec({kInf, 0.5}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({1.5, 0.5})).norm(), 1e-14);
  EXPECT_EQ(s.result.active_A[0], QpActivity::kUpper);
  EXPECT_EQ(s.result.active_x[1], QpActivity::kUpper);
  EXPECT_EQ(s.result.active_x[0], QpActivity::kInactive);
  EXPECT_NEAR(s.result.y_A(0), -1.5, 1e-14);
  EXPECT_NEAR(s.result.y_x(1), -1.0, 1e-14);
  EXPECT_LT(stationarity_residual(p, s.result), 1e-14);
}

TEST(QpSolver, FixedVariableIsAnEquality) {
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({-1.0, -1.0}), Eigen::MatrixXd(0, 2),
                                    Eigen::VectorXd(0), Eigen::VectorXd(0), vec({0.25, -kInf}), vec({0.25, kInf}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({0.25, 1.0})).norm(), 1e-15);
  EXPECT_EQ(s.result.active_x[0], QpActivity::kEquality);
  EXPECT_NEAR(s.result.y_x(0), -0.75, 1e-15);
}

TEST(QpSolver, DegenerateVertexWithRedundantConstraints) {
  // min ½|x - (2, 2)|² with x1 ≤ 1, x2 ≤ 1, x1 + x2 ≤ 2 (twice) and a redundant copy of an equality: all pass
  // through (1, 1), which is the optimum; the working set holds at most two of them
  Eigen::MatrixXd a(5, 3);
  a << 1.0, 0.0, 0.0,  //
      0.0, 1.0, 0.0,   //
      1.0, 1.0, 0.0,   //
      1.0, 1.0, 0.0,   //
      0.0, 0.0, 1.0;
  const QpProblem p =
      small_problem(Eigen::MatrixXd::Identity(3, 3), vec({-2.0, -2.0, 0.0}), a, vec({-kInf, -kInf, -kInf, -kInf, 0.0}),
                    vec({1.0, 1.0, 2.0, 2.0, 0.0}), vec({-kInf, -kInf, 0.0}), vec({kInf, kInf, 0.0}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({1.0, 1.0, 0.0})).norm(), 1e-14);
  EXPECT_LT(stationarity_residual(p, s.result), 1e-13);
  EXPECT_LE(s.result.n_active, 3);
  EXPECT_EQ(s.result.active_A[4], QpActivity::kEquality);
  EXPECT_EQ(s.result.active_x[2], QpActivity::kEquality);  // spanned by row 4, reported with multiplier 0
}

TEST(QpSolver, WeaklyActiveBoundHasZeroMultiplier) {
  // the unconstrained optimum (1, 0) lies exactly on x1 ≤ 1
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({-1.0, 0.0}), Eigen::MatrixXd(0, 2),
                                    Eigen::VectorXd(0), Eigen::VectorXd(0), vec({-1.0, -1.0}), vec({1.0, 1.0}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({1.0, 0.0})).norm(), 1e-15);
  EXPECT_NEAR(s.result.y_x(0), 0.0, 1e-15);
}

TEST(QpSolver, RedundantConsistentEqualitiesAreAccepted) {
  const Eigen::MatrixXd a = (Eigen::MatrixXd(2, 2) << 1.0, 1.0, 2.0, 2.0).finished();
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2), a, vec({1.0, 2.0}),
                                    vec({1.0, 2.0}), vec({-kInf, -kInf}), vec({kInf, kInf}));
  const Solved s = solve(p);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_LT((s.result.x - vec({0.5, 0.5})).norm(), 1e-15);
  EXPECT_EQ(s.result.n_active, 1);
  EXPECT_LT(stationarity_residual(p, s.result), 1e-15);
}

// ---------------------------------------------------------------------------------------------------------------
// statuses: never a wrong x

// a result holding a recognisable "last safe" solution, to check that failures leave it alone
QpResult result_with_sentinel(int n, int m) {
  QpResult r = make_qp_result(n, m);
  r.x.setConstant(42.0);
  r.objective = 42.0;
  return r;
}

void expect_status_keeps_x(const QpProblem& p, QpStatus expected, const QpOptions& options = {}) {
  QpWorkspace ws = make_qp_workspace(std::max(p.n, 1), std::max(p.m, 0));
  QpResult r = result_with_sentinel(std::max(p.n, 1), std::max(p.m, 0));
  EXPECT_EQ(solve_qp(p, options, ws, r), expected);
  EXPECT_EQ(r.status, expected);
  EXPECT_TRUE((r.x.array() == 42.0).all()) << "x changed on status " << to_string(r.status);
  EXPECT_EQ(r.objective, 42.0);
}

TEST(QpSolver, InfeasibleRowAgainstBoxIsReported) {
  // x1 + x2 ≥ 3 with 0 ≤ x ≤ 1: found by the dual method when no multiplier can block
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2),
                                    (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished(), vec({3.0}), vec({kInf}),
                                    vec({0.0, 0.0}), vec({1.0, 1.0}));
  expect_status_keeps_x(p, QpStatus::kInfeasible);
}

TEST(QpSolver, InconsistentEqualitiesAreInfeasible) {
  const Eigen::MatrixXd a = (Eigen::MatrixXd(2, 2) << 1.0, 1.0, 2.0, 2.0).finished();
  const QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2), a, vec({1.0, 3.0}),
                                    vec({1.0, 3.0}), vec({-kInf, -kInf}), vec({kInf, kInf}));
  expect_status_keeps_x(p, QpStatus::kInfeasible);
}

TEST(QpSolver, CrossedBoundsAndZeroRowsAreInfeasible) {
  QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Zero(1, 2),
                              vec({-1.0}), vec({1.0}), vec({0.0, 2.0}), vec({1.0, 1.0}));
  expect_status_keeps_x(p, QpStatus::kInfeasible);
  p.lb(1) = 0.0;
  p.lbA(0) = 0.5;  // 0 ≥ 0.5 cannot hold
  expect_status_keeps_x(p, QpStatus::kInfeasible);
  p.lbA(0) = -0.5;
  EXPECT_EQ(solve(p).status, QpStatus::kOptimal);
}

TEST(QpSolver, InfeasibleRandomControllerProblemIsReported) {
  // a feasible controller-sized problem made infeasible by a row demanding more than the box allows
  std::mt19937_64 rng(7);
  ControllerQpSpec spec;
  spec.n = 50;
  spec.m = 30;
  QpProblem p = make_controller_like_qp(spec, rng);
  p.A.row(spec.m - 1).setZero();
  p.A(spec.m - 1, spec.n - 1) = 1.0;
  p.A(spec.m - 1, spec.n - 2) = 1.0;
  p.lbA(spec.m - 1) = p.ub(spec.n - 1) + p.ub(spec.n - 2) + 0.1;
  p.ubA(spec.m - 1) = kInf;
  expect_status_keeps_x(p, QpStatus::kInfeasible);
}

TEST(QpSolver, NonFiniteDataIsRejected) {
  const QpProblem good =
      small_problem(Eigen::MatrixXd::Identity(2, 2), vec({1.0, 1.0}), (Eigen::MatrixXd(1, 2) << 1.0, 1.0).finished(),
                    vec({-1.0}), vec({1.0}), vec({-1.0, -1.0}), vec({1.0, 1.0}));
  ASSERT_EQ(solve(good).status, QpStatus::kOptimal);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  QpProblem p = good;
  p.H(1, 0) = nan;
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.g(0) = kInf;
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.A(0, 1) = -kInf;
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.lbA(0) = nan;
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.ub(1) = nan;
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.lb(0) = kInf;  // a lower side at +inf
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
  p = good;
  p.ubA(0) = -kInf;  // an upper side at -inf
  expect_status_keeps_x(p, QpStatus::kNonFiniteInput);
}

TEST(QpSolver, IndefiniteOrSingularHessianIsReported) {
  const QpProblem base = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({1.0, 1.0}), Eigen::MatrixXd(0, 2),
                                       Eigen::VectorXd(0), Eigen::VectorXd(0), vec({-1.0, -1.0}), vec({1.0, 1.0}));
  QpProblem p = base;
  p.H(1, 1) = -1.0;
  expect_status_keeps_x(p, QpStatus::kNotConvex);
  p = base;
  p.H(1, 1) = 0.0;  // semidefinite: not factorisable without regularisation
  expect_status_keeps_x(p, QpStatus::kNotConvex);
  p.H(1, 1) = 1e-15;  // numerically singular
  expect_status_keeps_x(p, QpStatus::kIllConditioned);
  p.H(1, 1) = 0.0;
  QpOptions regularised;
  regularised.hessian_regularisation = 1e-6;
  const Solved s = solve(p, regularised);
  ASSERT_EQ(s.status, QpStatus::kOptimal);
  EXPECT_NEAR(s.result.x(0), -1.0 / (1.0 + 1e-6), 1e-15);
  EXPECT_EQ(s.result.x(1), -1.0);  // the bound stops the regularised descent (exactly, after refinement)
  EXPECT_EQ(s.result.active_x[1], QpActivity::kLower);
}

TEST(QpSolver, WrongDimensionsAreReported) {
  QpProblem p = small_problem(Eigen::MatrixXd::Identity(2, 2), vec({1.0, 1.0}), Eigen::MatrixXd(0, 2),
                              Eigen::VectorXd(0), Eigen::VectorXd(0), vec({-1.0, -1.0}), vec({1.0, 1.0}));
  p.g.resize(3);
  p.g.setZero();
  expect_status_keeps_x(p, QpStatus::kInvalidDimensions);
  // too large for the workspace
  const QpProblem big = make_qp_problem(5, 0);
  QpWorkspace ws = make_qp_workspace(4, 0);
  QpResult r = make_qp_result(5, 0);
  EXPECT_EQ(solve_qp(big, {}, ws, r), QpStatus::kInvalidDimensions);
}

// a controller-sized problem needing many active-set changes
QpProblem busy_problem() {
  std::mt19937_64 rng(11);
  ControllerQpSpec spec;
  spec.n = 60;
  spec.m = 40;
  spec.n_equalities = 8;
  spec.pull = 3.0;
  return make_controller_like_qp(spec, rng);
}

TEST(QpSolver, IterationLimitIsReported) {
  const QpProblem p = busy_problem();
  const Solved full = solve(p);
  ASSERT_EQ(full.status, QpStatus::kOptimal);
  ASSERT_GT(full.result.iterations, 5);
  QpOptions limited;
  limited.max_iterations = 3;
  expect_status_keeps_x(p, QpStatus::kMaxIterations, limited);
}

// a clock that advances one millisecond per reading
std::int64_t g_fake_clock_ns = 0;
std::int64_t fake_clock_ns() { return g_fake_clock_ns += 1'000'000; }

TEST(QpSolver, TimeBudgetIsReported) {
  const QpProblem p = busy_problem();
  QpOptions budgeted;
  budgeted.clock_ns = &fake_clock_ns;
  budgeted.time_budget_us = 2500.0;  // two clock readings into the solve
  expect_status_keeps_x(p, QpStatus::kTimeBudgetExceeded, budgeted);
  budgeted.time_budget_us = 1e9;
  EXPECT_EQ(solve(p, budgeted).status, QpStatus::kOptimal);
}

TEST(QpSolver, FailedSolveKeepsThePreviousOptimum) {
  const QpProblem p = busy_problem();
  QpWorkspace ws = make_qp_workspace(p.n, p.m);
  QpResult r = make_qp_result(p.n, p.m);
  ASSERT_EQ(solve_qp(p, {}, ws, r), QpStatus::kOptimal);
  const Eigen::VectorXd previous = r.x;
  QpProblem broken = p;
  broken.g(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_qp(broken, {}, ws, r), QpStatus::kNonFiniteInput);
  EXPECT_EQ(r.x, previous);
}

// ---------------------------------------------------------------------------------------------------------------
// warm start

TEST(QpSolver, WarmStartAlongASequenceMatchesColdWithFewerIterations) {
  ControllerQpSpec spec;
  spec.n = 70;
  spec.m = 60;
  spec.n_equalities = 13;
  spec.hessian_condition = 1e5;
  spec.pull = 2.0;
  const std::vector<QpProblem> sequence = make_controller_like_sequence(spec, kSanitized ? 50 : 200, 50, 3);
  QpWorkspace cold_ws = make_qp_workspace(spec.n, spec.m);
  QpWorkspace warm_ws = make_qp_workspace(spec.n, spec.m);
  QpResult cold = make_qp_result(spec.n, spec.m);
  QpResult warm = make_qp_result(spec.n, spec.m);
  QpOptions warm_options;
  warm_options.warm_start = true;
  long cold_iterations = 0;
  long warm_iterations = 0;
  for (const QpProblem& p : sequence) {
    ASSERT_EQ(solve_qp(p, {}, cold_ws, cold), QpStatus::kOptimal);
    ASSERT_EQ(solve_qp(p, warm_options, warm_ws, warm), QpStatus::kOptimal);
    EXPECT_LT((cold.x - warm.x).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_EQ(cold.active_A, warm.active_A);
    EXPECT_EQ(cold.active_x, warm.active_x);
    cold_iterations += cold.iterations;
    warm_iterations += warm.iterations;
  }
  std::printf("[ qp ] sequence of %zu (n %d, m %d): mean active-set changes cold %.1f, warm %.1f\n", sequence.size(),
              spec.n, spec.m, static_cast<double>(cold_iterations) / static_cast<double>(sequence.size()),
              static_cast<double>(warm_iterations) / static_cast<double>(sequence.size()));
  EXPECT_LT(warm_iterations * 3, cold_iterations);
}

TEST(QpSolver, WarmStartFromAnUnrelatedWorkingSetStillFindsTheOptimum) {
  std::mt19937_64 rng(5);
  ControllerQpSpec spec;
  spec.n = 45;
  spec.m = 25;
  QpWorkspace ws = make_qp_workspace(spec.n, spec.m);
  QpResult warm = make_qp_result(spec.n, spec.m);
  QpOptions warm_options;
  warm_options.warm_start = true;
  for (int k = 0; k < (kSanitized ? 15 : 50); ++k) {
    spec.pull = 0.5 + 0.1 * k;
    const QpProblem p = make_controller_like_qp(spec, rng);
    const Solved cold = solve(p);
    ASSERT_EQ(cold.status, QpStatus::kOptimal);
    ASSERT_EQ(solve_qp(p, warm_options, ws, warm), QpStatus::kOptimal);
    EXPECT_LT((cold.result.x - warm.x).lpNorm<Eigen::Infinity>(), 1e-9) << "problem " << k;
  }
}

TEST(QpSolver, WarmStartIgnoresAWorkingSetOfAnotherSize) {
  std::mt19937_64 rng(9);
  ControllerQpSpec spec;
  spec.n = 40;
  spec.m = 20;
  QpWorkspace ws = make_qp_workspace(70, 60);
  QpResult r = make_qp_result(40, 20);
  QpOptions warm_options;
  warm_options.warm_start = true;
  ASSERT_EQ(solve_qp(make_controller_like_qp(spec, rng), warm_options, ws, r), QpStatus::kOptimal);
  spec.n = 50;
  spec.m = 30;
  const QpProblem p = make_controller_like_qp(spec, rng);
  ASSERT_EQ(solve_qp(p, warm_options, ws, r), QpStatus::kOptimal);
  EXPECT_LT((r.x - solve(p).result.x).lpNorm<Eigen::Infinity>(), 1e-10);
}

// ---------------------------------------------------------------------------------------------------------------
// no heap memory after the first solve

TEST(QpSolver, SolvesOfOneSizeAllocateNothingAfterTheFirst) {
  ControllerQpSpec spec;
  spec.n = 70;
  spec.m = 60;
  spec.n_equalities = 13;
  spec.pull = 2.0;
  const std::vector<QpProblem> sequence = make_controller_like_sequence(spec, kSanitized ? 20 : 60, 20, 17);
  QpWorkspace ws = make_qp_workspace(spec.n, spec.m);
  QpResult r = make_qp_result(spec.n, spec.m);
  QpOptions cold_options;
  QpOptions warm_options;
  warm_options.warm_start = true;
  ASSERT_EQ(solve_qp(sequence[0], cold_options, ws, r), QpStatus::kOptimal);
  QpProblem broken = sequence[1];
  broken.lb(10) = broken.ub(10) + 1.0;
  const tests::AllocationCount count;
  int optimal = 0;
  for (const QpProblem& p : sequence) {
    optimal += solve_qp(p, warm_options, ws, r) == QpStatus::kOptimal ? 1 : 0;
    optimal += solve_qp(p, cold_options, ws, r) == QpStatus::kOptimal ? 1 : 0;
  }
  // failures take the same path: they must not allocate either
  solve_qp(broken, warm_options, ws, r);
  const long new_calls = count.news(), malloc_calls = count.mallocs();
  EXPECT_EQ(optimal, 2 * static_cast<int>(sequence.size()));
  EXPECT_EQ(new_calls, 0);
  if (tests::counts_malloc()) {
    EXPECT_EQ(malloc_calls, 0);  // Eigen allocates with malloc, not operator new
  }
}

// ---------------------------------------------------------------------------------------------------------------
// validation against Ipopt on random controller-sized problems

// the number of random problems: 1000, fewer under sanitizers; PRESCIENT_QP_VALIDATION_PROBLEMS overrides
int validation_problem_count() {
  if (const char* env = std::getenv("PRESCIENT_QP_VALIDATION_PROBLEMS")) {
    return std::max(1, std::atoi(env));
  }
  return kSanitized ? 60 : 1000;
}

TEST(QpSolverVsIpopt, RandomControllerSizedProblemsAgree) {
  const int count = validation_problem_count();
  std::mt19937_64 rng(20230917);
  std::uniform_int_distribution<int> n_dist(38, 70);
  std::uniform_int_distribution<int> m_dist(10, 60);
  std::uniform_real_distribution<double> log_condition(0.0, std::log(1e6));
  std::uniform_real_distribution<double> pull_dist(0.3, 3.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  testing::IpoptReferenceSolver ipopt;
  QpWorkspace ws = make_qp_workspace(70, 60);
  QpResult ours = make_qp_result(70, 60);

  double max_x_error = 0.0;        // vs Ipopt, relative to max(1, |x|∞)
  double max_known_error = 0.0;    // vs the constructed optimum, same scale
  double max_objective_gap = 0.0;  // (ours - Ipopt) / max(1, |f|): ours must not be worse
  double max_stationarity = 0.0;
  double max_violation_seen = 0.0;
  long active_sides = 0;
  long degenerate_mismatches = 0;    // weakly active sides classified differently (zero multiplier and slack)
  long strict_mismatches = 0;        // any other difference
  long known_active_mismatches = 0;  // vs the constructed active set
  int ipopt_failures = 0;            // no usable reference
  int ipopt_inexact = 0;             // Ipopt stopped at its numerical limit, not at Solve_Succeeded
  std::vector<double> our_us;
  std::vector<double> ipopt_us;
  std::vector<QpRecord> dump;
  const char* dump_path = std::getenv("PRESCIENT_QP_DUMP");

  for (int k = 0; k < count; ++k) {
    ControllerQpSpec spec;
    spec.n = n_dist(rng);
    spec.m = m_dist(rng);
    spec.n_equalities = std::uniform_int_distribution<int>(0, std::min(15, spec.m / 2))(rng);
    spec.hessian_condition = std::exp(log_condition(rng));
    spec.pull = pull_dist(rng);
    const bool known = k % 2 == 1;
    QpWithOptimum constructed;
    if (known) {
      const int n_active = std::uniform_int_distribution<int>(0, spec.n - spec.n_equalities)(rng);
      constructed = make_qp_with_known_optimum(spec, n_active, rng);
    } else {
      constructed.problem = make_controller_like_qp(spec, rng);
    }
    const QpProblem& p = constructed.problem;
    SCOPED_TRACE("problem " + std::to_string(k) + " n " + std::to_string(p.n) + " m " + std::to_string(p.m));

    ASSERT_EQ(solve_qp(p, {}, ws, ours), QpStatus::kOptimal);
    our_us.push_back(ours.solve_us);
    const testing::IpoptReference ref = ipopt.solve(p);
    if (!ref.solved) {
      std::printf("[ qp ] Ipopt status %d on problem %d (n %d, m %d, cond(H) %.1e)%s\n", ref.status, k, p.n, p.m,
                  spec.hessian_condition, ref.usable ? ": compared with its last iterate" : "");
      ++(ref.usable ? ipopt_inexact : ipopt_failures);
      if (!ref.usable) {
        continue;
      }
    }
    ipopt_us.push_back(ref.solve_us);
    if (dump_path != nullptr) {
      dump.push_back({p, ref.x, ref.solve_us});
    }

    const double scale = std::max(1.0, ref.x.lpNorm<Eigen::Infinity>());
    const double x_error = (ours.x - ref.x).lpNorm<Eigen::Infinity>() / scale;
    max_x_error = std::max(max_x_error, x_error);
    EXPECT_LE(x_error, 1e-6);
    max_objective_gap =
        std::max(max_objective_gap, (ours.objective - ref.objective) / std::max(1.0, std::abs(ref.objective)));
    max_stationarity =
        std::max(max_stationarity, stationarity_residual(p, ours) / std::max(1.0, p.g.lpNorm<Eigen::Infinity>()));
    max_violation_seen = std::max(max_violation_seen, max_violation(p, ours.x));
    if (known) {
      max_known_error = std::max(max_known_error, (ours.x - constructed.x).lpNorm<Eigen::Infinity>() / scale);
      known_active_mismatches += static_cast<long>(ours.active_A != constructed.active_A) +
                                 static_cast<long>(ours.active_x != constructed.active_x);
    }

    // active sets: Ipopt's sides with slack below 1e-6 (relative) are active; equalities excluded
    const Eigen::VectorXd ax = p.A * ref.x;
    const Eigen::VectorXd our_ax = p.A * ours.x;
    const auto compare = [&](QpActivity mine, double value, double our_value, double lo, double up, double norm,
                             double y_ours) {
      if (mine == QpActivity::kEquality) {
        return;
      }
      const double tol = 1e-6 * norm *
                         std::max(1.0, std::max(std::abs(lo) < kQpInfinity ? std::abs(lo) : 0.0,
                                                std::abs(up) < kQpInfinity ? std::abs(up) : 0.0));
      QpActivity theirs = QpActivity::kInactive;
      if (lo > -kQpInfinity && value - lo <= tol) {
        theirs = QpActivity::kLower;
      } else if (up < kQpInfinity && up - value <= tol) {
        theirs = QpActivity::kUpper;
      }
      active_sides += mine != QpActivity::kInactive ? 1 : 0;
      if (theirs == mine) {
        return;
      }
      const bool weak = std::abs(y_ours) <= 1e-6 * std::max(1.0, p.g.lpNorm<Eigen::Infinity>()) &&
                        std::min(std::abs(our_value - lo), std::abs(up - our_value)) <= tol;
      (weak ? degenerate_mismatches : strict_mismatches) += 1;
    };
    for (int i = 0; i < p.m; ++i) {
      compare(ours.active_A[i], ax(i), our_ax(i), p.lbA(i), p.ubA(i), p.A.row(i).norm(), ours.y_A(i));
    }
    for (int j = 0; j < p.n; ++j) {
      compare(ours.active_x[j], ref.x(j), ours.x(j), p.lb(j), p.ub(j), 1.0, ours.y_x(j));
    }
  }
  if (dump_path != nullptr) {
    write_qp_jsonl(dump_path, dump);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  std::printf(
      "[ qp ] %d random QPs (n 38-70, m 10-60, cond(H) up to 1e6) vs Ipopt: max |x - x_ipopt|/max(1,|x|) %.2e,"
      " vs constructed optimum %.2e; max objective excess %.2e; max stationarity %.2e; max violation %.2e\n",
      count, max_x_error, max_known_error, max_objective_gap, max_stationarity, max_violation_seen);
  std::printf(
      "[ qp ] active sides %ld: strict mismatches %ld, weakly-active mismatches %ld, vs constructed %ld;"
      " Ipopt not succeeded %d (of which unusable %d); median solve ours %.1f us, Ipopt %.1f us\n",
      active_sides, strict_mismatches, degenerate_mismatches, known_active_mismatches, ipopt_inexact + ipopt_failures,
      ipopt_failures, median(our_us), median(ipopt_us));
  EXPECT_EQ(ipopt_failures, 0);
  EXPECT_EQ(strict_mismatches, 0);
  EXPECT_EQ(known_active_mismatches, 0);
  EXPECT_LE(max_known_error, 1e-8);
  EXPECT_LE(max_objective_gap, 1e-9);
  EXPECT_LE(max_stationarity, 1e-8);
  EXPECT_LE(max_violation_seen, 1e-8);
}

}  // namespace
}  // namespace prescient::wbc
