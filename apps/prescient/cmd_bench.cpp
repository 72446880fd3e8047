// apps/prescient/cmd_bench.cpp: `prescient bench` — speed figures (median, p99) of the per-tick paths.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/eval/bench.hpp"
#include "prescient/eval/bench_compensate.hpp"
#include "prescient/net/bench.hpp"
#include "prescient/video/bench.hpp"
#include "prescient/wbc/bench_controller.hpp"

namespace prescient::cli {

void register_bench(CLI::App& app) {
  struct Args {
    std::string json;
    bool quick = false;
    std::string only;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "measure the per-tick paths: median and 99th percentile of each, in microseconds");
  cmd->add_option("--json", a->json, "also write the records (name, median_us, p99_us, n) to this file");
  cmd->add_flag("--quick", a->quick, "few repetitions (a smoke run)");
  cmd->add_option("--only", a->only,
                  "run one group: promp, compensate, net (link), wbc (controller and simulation) or video (VP8/RTP)")
      ->check(CLI::IsMember({"promp", "compensate", "net", "wbc", "video"}));
  cmd->callback([a] {
    const char* quick = a->quick ? " (quick)" : "";
    std::vector<core::BenchRecord> records;
    auto group = [&](const char* name, const char* what, auto run) {
      if (!a->only.empty() && a->only != name) return;
      std::fprintf(stderr, "bench: running the %s benchmarks%s...\n", what, quick);
      for (core::BenchRecord& r : run(a->quick)) records.push_back(std::move(r));
    };
    group("promp", "ProMP", eval::run_promp_benchmarks);
    group("compensate", "compensator", eval::run_compensator_benchmarks);
    group("net", "link", net::run_link_benchmarks);
    group("wbc", "whole-body controller and simulation", wbc::run_controller_benchmarks);
    group("video", "video stream (VP8 over RTP)", video::run_video_benchmarks);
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
