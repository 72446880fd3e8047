// apps/prescient/cmd_qp_solve.cpp: `prescient qp-solve` — re-solves a JSON Lines file of QPs, cold and warm.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/wbc/qp.hpp"
#include "prescient/wbc/qp_bench.hpp"
#include "prescient/wbc/qp_json.hpp"

namespace prescient::cli {

namespace {

// the most variables or rows of a generated QP
constexpr int kMaxQpSize = 2000;

struct QpSolveArgs {
  std::string file;
  int generate = 0;  // > 0: first write this many generated controller-like QPs to the file
  wbc::ControllerQpSpec spec;
  int ticks_per_keyframe = 100;
  unsigned long long seed = 1;
  int repetitions = 1;
  double time_budget_us = 0.0;
};

// worst |x - x_file|∞ (absolute and relative to max(1, |x_file|∞)) over the problems with a file solution
struct Deviation {
  int n_compared = 0;
  int n_not_optimal = 0;
  double max_abs = 0.0;
  double max_rel = 0.0;
};

void compare(const wbc::QpRecord& record, const wbc::QpResult& result, wbc::QpStatus status, Deviation& d) {
  if (!record.x) {
    return;
  }
  if (status != wbc::QpStatus::kOptimal) {
    ++d.n_not_optimal;
    return;
  }
  const double error = (result.x - *record.x).lpNorm<Eigen::Infinity>();
  d.max_abs = std::max(d.max_abs, error);
  d.max_rel = std::max(d.max_rel, error / std::max(1.0, record.x->lpNorm<Eigen::Infinity>()));
  ++d.n_compared;
}

void run_qp_solve(const QpSolveArgs& a) {
  if (a.generate > 0) {
    const std::vector<wbc::QpProblem> problems =
        wbc::make_controller_like_sequence(a.spec, a.generate, a.ticks_per_keyframe, a.seed);
    std::vector<wbc::QpRecord> records;
    records.reserve(problems.size());
    for (const wbc::QpProblem& p : problems) {
      records.push_back({p, std::nullopt, std::nullopt});
    }
    wbc::write_qp_jsonl(a.file, records);
    std::printf("qp-solve: wrote %d controller-like QPs (n %d, m %d, %d equalities, pull %.2f, seed %llu) to %s\n",
                a.generate, a.spec.n, a.spec.m, a.spec.n_equalities, a.spec.pull, a.seed, a.file.c_str());
  }
  const std::vector<wbc::QpRecord> records = wbc::read_qp_jsonl(a.file);
  std::vector<wbc::QpProblem> problems;
  problems.reserve(records.size());
  int n_min = 0, n_max = 0, m_min = 0, m_max = 0, n_with_x = 0;
  std::vector<double> file_us;
  for (const wbc::QpRecord& r : records) {
    problems.push_back(r.problem);
    n_min = problems.size() == 1 ? r.problem.n : std::min(n_min, r.problem.n);
    n_max = std::max(n_max, r.problem.n);
    m_min = problems.size() == 1 ? r.problem.m : std::min(m_min, r.problem.m);
    m_max = std::max(m_max, r.problem.m);
    n_with_x += r.x ? 1 : 0;
    if (r.solve_us) {
      file_us.push_back(*r.solve_us);
    }
  }
  std::printf("qp-solve: %s: %zu QPs, n %d..%d, m %d..%d, %d with a solution x\n", a.file.c_str(), records.size(),
              n_min, n_max, m_min, m_max, n_with_x);
  if (records.empty()) {
    return;
  }

  wbc::QpOptions options;
  options.time_budget_us = a.time_budget_us;
  const wbc::QpBenchResult bench = wbc::bench_qp_solver(problems, options, a.repetitions);

  // the solutions, cold and warm along the file's order, against the file's x
  wbc::QpWorkspace cold_ws = wbc::make_qp_workspace(std::max(n_max, 1), m_max);
  wbc::QpWorkspace warm_ws = wbc::make_qp_workspace(std::max(n_max, 1), m_max);
  wbc::QpResult cold = wbc::make_qp_result(n_max, m_max);
  wbc::QpResult warm = wbc::make_qp_result(n_max, m_max);
  wbc::QpOptions warm_options = options;
  warm_options.warm_start = true;
  Deviation cold_dev;
  Deviation warm_dev;
  std::vector<int> status_count(8, 0);
  for (const wbc::QpRecord& r : records) {
    const wbc::QpStatus cold_status = wbc::solve_qp(r.problem, options, cold_ws, cold);
    ++status_count[static_cast<int>(cold_status)];
    compare(r, cold, cold_status, cold_dev);
    compare(r, warm, wbc::solve_qp(r.problem, warm_options, warm_ws, warm), warm_dev);
  }

  std::printf("%-6s %12s %12s %12s %10s %12s  (over %d repetitions)\n", "", "median [us]", "p99 [us]", "max [us]",
              "changes", "optimal", bench.repetitions);
  for (const auto& [name, s] : {std::pair{"cold", bench.cold}, std::pair{"warm", bench.warm}}) {
    std::printf("%-6s %12.1f %12.1f %12.1f %10.1f %6d/%-6d\n", name, s.median_us, s.p99_us, s.max_us, s.mean_iterations,
                s.n_optimal, s.n_solves);
  }
  if (bench.repetitions > 1) {
    std::printf("best of %d per QP: cold median %.1f us p99 %.1f us; warm median %.1f us p99 %.1f us\n",
                bench.repetitions, bench.cold.best_median_us, bench.cold.best_p99_us, bench.warm.best_median_us,
                bench.warm.best_p99_us);
  }
  if (!file_us.empty()) {
    std::sort(file_us.begin(), file_us.end());
    std::printf(
        "file's solve_us: median %.1f us, p99 %.1f us (%zu values)\n", file_us[file_us.size() / 2],
        file_us[std::min(file_us.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(file_us.size())))],
        file_us.size());
  }
  if (n_with_x > 0) {
    for (const auto& [name, d] : {std::pair{"cold", cold_dev}, std::pair{"warm", warm_dev}}) {
      std::printf("max |x - x_file| %s: %.3e (relative to max(1, |x_file|): %.3e) over %d QPs%s\n", name, d.max_abs,
                  d.max_rel, d.n_compared,
                  d.n_not_optimal > 0 ? (", " + std::to_string(d.n_not_optimal) + " not optimal").c_str() : "");
    }
  }
  std::string statuses;
  for (int s = 0; s < static_cast<int>(status_count.size()); ++s) {
    if (status_count[s] > 0) {
      statuses += (statuses.empty() ? "" : ", ") + std::to_string(status_count[s]) + " " +
                  wbc::to_string(static_cast<wbc::QpStatus>(s));
    }
  }
  std::printf("statuses (cold): %s\n", statuses.c_str());
}

}  // namespace

void register_qp_solve(CLI::App& app) {
  auto a = std::make_shared<QpSolveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "qp-solve",
      "re-solve every QP of a JSON Lines file (fields n, m, H, g, A, lbA, ubA, lb, ub, optional x, solve_us) with\n"
      "prescient's dense active-set solver, cold and warm-started along the file's order; print the median and p99\n"
      "solve times, how many were optimal and the largest deviation from the file's x");
  cmd->add_option("file", a->file, "the QP file (.jsonl), one problem per line")->required();
  cmd->add_option("--generate", a->generate,
                  "first write this many generated controller-like QPs (a smoothly drifting sequence) to the file")
      ->check(count(0, 10'000'000));
  // a dense QP of n variables holds n x n and m x n matrices: a few thousand is far above a humanoid's (38)
  cmd->add_option("--n", a->spec.n, "generated: variables (32 joints + 6 floating base = 38)")
      ->check(count(1, kMaxQpSize))
      ->capture_default_str();
  cmd->add_option("--m", a->spec.m, "generated: rows of A")->check(count(0, kMaxQpSize))->capture_default_str();
  cmd->add_option("--equalities", a->spec.n_equalities, "generated: equality rows")
      ->check(count(0, kMaxQpSize))
      ->capture_default_str();
  cmd->add_option("--pull", a->spec.pull, "generated: how far the unconstrained minimum is (more: more active)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--condition", a->spec.hessian_condition, "generated: condition number of H")
      ->check(CLI::Range(1.0, 1e12))
      ->capture_default_str();
  cmd->add_option("--ticks-per-keyframe", a->ticks_per_keyframe, "generated: ticks between random keyframes")
      ->check(count(1, 1'000'000))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "generated: random seed")->capture_default_str();
  cmd->add_option("--repetitions", a->repetitions, "timing passes over the file")
      ->check(count(1, 1'000'000))
      ->capture_default_str();
  cmd->add_option("--time-budget-us", a->time_budget_us, "per-solve time budget in microseconds (0 = none)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  cmd->callback([a] {
    if (a->spec.n_equalities > a->spec.m)
      throw CLI::ValidationError("--equalities", "more equality rows than --m rows (" +
                                                     std::to_string(a->spec.n_equalities) + " > " +
                                                     std::to_string(a->spec.m) + ")");
    run_qp_solve(*a);
  });
}

}  // namespace prescient::cli
