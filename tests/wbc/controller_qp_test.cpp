// wbc/controller_qp_test.cpp: the controller's own QPs of a shipped motion: Ipopt agrees, JSON Lines re-solve exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "prescient/wbc/bench_controller.hpp"
#include "prescient/wbc/qp_json.hpp"
#include "sanitizers.hpp"
#include "wbc/ipopt_reference.hpp"

namespace prescient::wbc {
namespace {

constexpr int kStride = tests::kSanitized ? 8 : 1;  // instrumented builds compare every 8th tick with Ipopt

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// the 684 QPs of box_place_container/1 (6.8 s with the supervisor's 1.5 s engage ramp and the hold), recorded once
const std::vector<QpProblem>& recorded() {
  static const std::vector<QpProblem> problems = record_controller_qps(benchmark_motion());
  return problems;
}

TEST(ControllerQp, IpoptFindsTheSameOptimaOnARecordedMotion) {
  const std::vector<QpProblem>& problems = recorded();
  ASSERT_EQ(problems.size(), 684u);
  testing::IpoptReferenceSolver ipopt;
  QpWorkspace ws = make_qp_workspace(problems.front().n, problems.front().m);
  QpResult ours = make_qp_result(problems.front().n, problems.front().m);
  QpOptions warm;
  warm.warm_start = true;
  std::vector<double> our_us, ipopt_us;
  double max_error = 0.0;
  int compared = 0, ipopt_short = 0;
  for (std::size_t k = 0; k < problems.size(); ++k) {
    ASSERT_EQ(solve_qp(problems[k], warm, ws, ours), QpStatus::kOptimal) << "tick " << k;
    our_us.push_back(ours.solve_us);
    if (k % kStride != 0) continue;
    const testing::IpoptReference ref = ipopt.solve(problems[k]);
    ASSERT_TRUE(ref.usable) << "tick " << k << ": Ipopt status " << ref.status;
    ipopt_us.push_back(ref.solve_us);
    const double error = (ours.x - ref.x).lpNorm<Eigen::Infinity>() / std::max(1.0, ref.x.lpNorm<Eigen::Infinity>());
    max_error = std::max(max_error, error);
    ++compared;
    if (error >= 1e-6) {
      // a joint resting exactly on a bound with a vanishing multiplier (the knees on their flexion bound, the neck
      // on its limit): Ipopt's interior point stops up to 1e-10 short in objective, which the ε = 1e-4 curvature
      // turns into up to ~1e-5 in x. Accepted only when our x is feasible and at least as good as Ipopt's (the QP
      // is strictly convex: the feasible point with the lower objective is the nearer one to the optimum).
      const QpProblem& p = problems[k];
      const Eigen::VectorXd ax = p.A * ours.x;
      const double violation = std::max({(p.lb - ours.x).maxCoeff(), (ours.x - p.ub).maxCoeff(),
                                         (p.lbA - ax).maxCoeff(), (ax - p.ubA).maxCoeff()});
      auto objective = [&](const Eigen::VectorXd& x) { return 0.5 * x.dot(p.H * x) + p.g.dot(x); };
      EXPECT_LT(violation, 1e-9) << "tick " << k;
      EXPECT_LE(objective(ours.x), objective(ref.x) + 1e-12) << "tick " << k << ": deviation " << error;
      EXPECT_LT(error, 1e-4) << "tick " << k;
      ++ipopt_short;
    }
  }
  std::printf("[ qp ] controller QPs of box_place_container/1 (n %d, m %d): %d compared with Ipopt, max |x - x_ipopt| "
              "%.2e (%d ticks >= 1e-6, where ours has the lower objective); ours warm median %.1f us p99 %.1f us, "
              "Ipopt median %.0f us p99 %.0f us\n",
              problems.front().n, problems.front().m, compared, max_error, ipopt_short, percentile(our_us, 0.5),
              percentile(our_us, 0.99), percentile(ipopt_us, 0.5), percentile(ipopt_us, 0.99));
  EXPECT_LE(ipopt_short, 5);
}

TEST(ControllerQp, DumpedQpsReSolveToTheSameX) {
  const std::vector<QpProblem>& problems = recorded();
  QpWorkspace ws = make_qp_workspace(problems.front().n, problems.front().m);
  QpResult result = make_qp_result(problems.front().n, problems.front().m);
  std::vector<QpRecord> records;
  for (std::size_t k = 0; k < problems.size(); k += 10) {
    ASSERT_EQ(solve_qp(problems[k], {}, ws, result), QpStatus::kOptimal);
    records.push_back({problems[k], result.x, result.solve_us});
  }
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "prescient_controller_qps.jsonl";
  write_qp_jsonl(file, records);
  const std::vector<QpRecord> back = read_qp_jsonl(file);
  std::filesystem::remove(file);
  ASSERT_EQ(back.size(), records.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    ASSERT_EQ(solve_qp(back[k].problem, {}, ws, result), QpStatus::kOptimal);
    ASSERT_TRUE(back[k].x.has_value());
    EXPECT_LT((result.x - *back[k].x).lpNorm<Eigen::Infinity>(), 1e-12) << "record " << k;
  }
}

}  // namespace
}  // namespace prescient::wbc
