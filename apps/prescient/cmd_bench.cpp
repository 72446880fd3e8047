// apps/prescient/cmd_bench.cpp: `prescient bench` — speed figures (median, p99) of the per-tick paths.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prescient/core/csv.hpp"
#include "prescient/eval/bench.hpp"
#include "prescient/eval/bench_compensate.hpp"
#include "prescient/net/bench.hpp"

namespace prescient::cli {

void register_bench(CLI::App& app) {
  struct Args {
    std::string json;
    bool quick = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "measure the per-tick paths: median and 99th percentile of each, in microseconds");
  cmd->add_option("--json", a->json, "also write the records (name, median_us, p99_us, n) to this file");
  cmd->add_flag("--quick", a->quick, "few repetitions (a smoke run)");
  cmd->callback([a] {
    std::fprintf(stderr, "bench: running the ProMP benchmarks%s...\n", a->quick ? " (quick)" : "");
    std::vector<core::BenchRecord> records = eval::run_promp_benchmarks(a->quick);
    std::fprintf(stderr, "bench: running the compensator benchmarks%s...\n", a->quick ? " (quick)" : "");
    for (core::BenchRecord& r : eval::run_compensator_benchmarks(a->quick)) records.push_back(std::move(r));
    std::fprintf(stderr, "bench: running the link benchmarks%s...\n", a->quick ? " (quick)" : "");
    for (core::BenchRecord& r : net::run_link_benchmarks(a->quick)) records.push_back(std::move(r));
    std::printf("%-32s %12s %12s %8s  %s\n", "benchmark", "median [us]", "p99 [us]", "n", "what");
    nlohmann::json out = nlohmann::json::array();
    for (const core::BenchRecord& r : records) {
      std::printf("%-32s %12.2f %12.2f %8d  %s\n", r.name.c_str(), r.median_us, r.p99_us, r.n, r.note.c_str());
      out.push_back({{"name", r.name}, {"median_us", r.median_us}, {"p99_us", r.p99_us}, {"n", r.n}, {"note", r.note}});
    }
    if (!a->json.empty()) core::write_file_atomic(a->json, out.dump(1) + "\n");
  });
}

}  // namespace prescient::cli
