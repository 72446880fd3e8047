// apps/prescient/cmd_replay.cpp: `prescient replay` — one motion through the offline link and the compensator.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"
#include "prescient/eval/compensation.hpp"
#include "prescient/promp/model_io.hpp"

namespace prescient::cli {

void register_replay(CLI::App& app) {
  struct Args {
    std::string model, input, out = "replay.csv", blend = "bounded";
    double round_trip_s = 1.5, jitter_s = -1.0, loss = 0.0;
    std::uint64_t seed = 1;
    DatasetArgs dataset;
    compensate::CompensatorConfig config;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "run the compensator at 100 Hz over one recorded or generated motion sent through the offline link\n"
      "(tau_f = round_trip/2 + N(0, sigma), loss, delivery in arrival order; tau_b = round_trip/2) and write per\n"
      "tick: t, the non-delayed reference (ideal_*), the delayed reference (delayed_*), the compensated reference\n"
      "(compensated_*) and the state (mode: 0 delayed, 1 recognising, 2 transition, 3 compensated, 4 fallback).");
  cmd->add_option("-m,--model", a->model, "model file written by 'prescient train'")->required();
  cmd->add_option("input", a->input, "the motion: a pN.csv of a dataset folder, or a time,<signal>... CSV")->required();
  cmd->add_option("--round-trip", a->round_trip_s, "mean round-trip delay [s]")->check(link_seconds())->capture_default_str();
  cmd->add_option("--jitter", a->jitter_s, "std of the forward jitter [s] (default 2/15 of the forward delay)")
      ->check(link_seconds());
  cmd->add_option("--loss", a->loss, "packet loss probability")->check(CLI::Range(0.0, 0.99))->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the link")->capture_default_str();
  cmd->add_option("-o,--out", a->out, "CSV to write")->capture_default_str();
  add_compensator_options(*cmd, a->config, a->blend);
  add_dataset_options(*cmd, a->dataset);
  cmd->callback([a] {
    const promp::TaskLibrary library = promp::load_library(a->model);
    // the input alone: its folder's other files are not read
    core::Trajectory motion = io::load_recording(a->input, a->dataset.load_options());
    motion = core::resample_uniform(core::select(motion, library.tasks.front().signals), 100.0);
    a->config.blend = a->blend == "paper" ? compensate::BlendMode::kPaper : compensate::BlendMode::kBounded;
    a->config.backward_delay_s = 0.5 * a->round_trip_s;
    eval::ReplayOptions options;
    options.config = a->config;
    options.link = compensate::LinkModel::for_round_trip(a->round_trip_s, a->seed);
    if (a->jitter_s >= 0.0) options.link.jitter_std_s = a->jitter_s;
    options.link.loss = a->loss;
    const compensate::Compensator compensator(library, options.config);
    const eval::ReplayLog log = eval::replay(compensator, motion, options);
    io::write_csv(a->out, eval::to_trajectory(log));
    const eval::ReplayErrors e = eval::replay_errors(log);
    std::printf("task=%s alpha=%.3f compensated_from_s=%.2f packets: %llu received, %llu reordered\n", log.task.c_str(),
                log.alpha, log.compensated_from_s, static_cast<unsigned long long>(log.stats.received),
                static_cast<unsigned long long>(log.stats.reordered));
    for (std::size_t k = 0; k < e.signals.size(); ++k)
      std::printf("%-16s all %.4f / %.4f  after %.4f / %.4f %s\n", e.signals[k].c_str(), e.compensated[k],
                  e.delayed[k], e.compensated_after[k], e.delayed_after[k], e.units[k].c_str());
    std::fprintf(stderr, "wrote %s (%lld ticks)\n", a->out.c_str(), static_cast<long long>(log.time_s.size()));
  });
}

}  // namespace prescient::cli
