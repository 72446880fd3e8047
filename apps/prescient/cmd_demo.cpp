// apps/prescient/cmd_demo.cpp: `prescient demo` — the whole system end to end, with its report.
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/runtime/demo.hpp"

namespace prescient::cli {

void register_demo(CLI::App& app) {
  auto a = std::make_shared<runtime::DemoConfig>();
  auto quick = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "the whole system on loopback: for each dataset (the generated Multiple tasks test motions, and the real\n"
      "PutasideBox recordings retargeted, trained on 1-5 and played 6-7), two sessions of three processes\n"
      "(prescient relay, robot, operator) through a real UDP link with a --round-trip mean delay, compensated and\n"
      "not; then a fault run (20 % loss, 300 ms jitter, a 3 s outage, about 1000 forged packets). Writes\n"
      "OUT/report.html (readable offline: tables, plots, the operator's view as video), OUT/report.json and every\n"
      "process's logs. The full run takes about 20 minutes (it plays every motion in real time); --quick plays\n"
      "one motion per task.");
  cmd->add_option("--out", a->out_dir, "output folder")->capture_default_str();
  cmd->add_option("--round-trip", a->round_trip_s, "mean round trip tau_f,D + tau_b,D + d [s]")
      ->check(CLI::Range(0.3, 20.0))
      ->capture_default_str();
  cmd->add_option("--jitter-buffer", a->jitter_buffer_s, "the operator's jitter buffer d [s]")
      ->check(CLI::Range(0.0, 2.0))
      ->capture_default_str();
  cmd->add_option("--sigma", a->forward_jitter_s, "forward jitter std [s]; < 0: 2/15 tau_f,D (S6)")
      ->check(CLI::Range(-kMaxLinkDelayS, kMaxLinkDelayS))
      ->capture_default_str();
  cmd->add_option("--motions-per-task", a->max_motions_per_task, "play at most this many test motions per task (0: all)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--max-motions", a->max_motions, "play at most this many test motions per dataset (0: all)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--motions", a->generated_motions, "only these generated test motions, task/id (comma separated)")
      ->delimiter(',');
  cmd->add_flag("--quick", *quick, "one motion per task (about 6 minutes)");
  cmd->add_flag("!--no-generated", a->generated, "skip the generated dataset");
  cmd->add_flag("!--no-putaside", a->putaside, "skip PutasideBox");
  cmd->add_flag("!--no-fault", a->fault, "skip the fault run");
  cmd->add_flag("!--no-video", a->video, "no cameras (faster; no operator video)");
  cmd->add_option("--seed", a->seed, "seed of the relay's draws")->capture_default_str();
  cmd->add_option("--base-port", a->base_port, "UDP ports base .. base + 3 on 127.0.0.1")
      ->check(CLI::Range(1024, 65000))
      ->capture_default_str();
  cmd->callback([a, quick] {
    runtime::DemoConfig cfg = *a;
    if (*quick && cfg.max_motions_per_task == 0) cfg.max_motions_per_task = 1;
    const nlohmann::json summary = runtime::run_demo(cfg, [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
    });
    auto num = [](const nlohmann::json& j, const char* k) {
      return j.contains(k) && j[k].is_number() ? j[k].get<double>() : std::nan("");
    };
    for (const nlohmann::json& d : summary["datasets"]) {
      std::printf("%-32s right hand after transition: compensated %.2f cm, delayed %.2f cm, ratio %.2f (offline %.2f; "
                  "offline on the robot %.2f cm / %.2f cm = %.2f)\n",
                  d.value("title", "").c_str(), num(d, "compensated_after_cm"), num(d, "delayed_after_cm"),
                  num(d, "ratio_after"), num(d, "offline_ratio_after"), num(d, "offline_robot_compensated_after_cm"),
                  num(d, "offline_robot_delayed_after_cm"), num(d, "offline_robot_ratio_after"));
    }
    std::printf("report: %s/report.html\n", cfg.out_dir.c_str());
  });
}

}  // namespace prescient::cli
