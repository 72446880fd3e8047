// apps/prescient/cmd_eval.cpp: `prescient eval ...` — the paper's experiments regenerated (Table S1, Fig. 5).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/eval/compensation.hpp"
#include "prescient/eval/plot.hpp"
#include "prescient/eval/prediction.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/offline_robot.hpp"

namespace prescient::cli {
namespace {

struct PredictionArgs {
  std::vector<std::string> datasets;
  std::vector<std::string> train, test;
  std::string json, plot;
  std::string table = "full";
  DatasetArgs dataset;
  eval::PredictionOptions options;
};

void run_prediction(const PredictionArgs& a) {
  eval::PredictionReport report;
  if (!a.train.empty() || !a.test.empty()) {
    if (a.train.empty() || a.test.empty()) throw CLI::ValidationError("--train and --test go together");
    const auto train = load_all(a.train, a.dataset);
    const auto test = load_all(a.test, a.dataset);
    std::fprintf(stderr, "eval prediction: %zu training and %zu test motions\n", train.size(), test.size());
    report = eval::evaluate_prediction(train, test, a.options);
  } else {
    const std::vector<std::string> paths = a.datasets.empty() ? std::vector<std::string>{default_dataset()} : a.datasets;
    const auto motions = load_all(paths, a.dataset);
    std::fprintf(stderr, "eval prediction: leave-one-out over %zu motions\n", motions.size());
    report = eval::evaluate_prediction_loo(motions, a.options);
  }
  std::fputs((a.table == "s1" ? eval::format_table_s1(report) : eval::format_table(report)).c_str(), stdout);
  if (!a.json.empty()) {
    core::write_file_atomic(a.json, eval::to_json(report));
    std::fprintf(stderr, "wrote %s\n", a.json.c_str());
  }
  if (!a.plot.empty()) {
    eval::plot_prediction(report, a.plot);
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
}

struct CompensationArgs {
  std::vector<std::string> datasets;
  std::vector<std::string> train, test;
  std::string json, plot, blend = "bounded";
  bool sweep = false, per_motion = false, on_robot = false, anticipate_balance = false;
  DatasetArgs dataset;
  eval::CompensationOptions options;
};

// --on-robot plays robot references: a dataset of Xsens recordings (the operator's body, e.g. the shipped PutasideBox)
// is retargeted first, as `prescient sim` and the demo do; robot-layout datasets are read as they are
std::vector<core::Motion> load_robot_references(const std::vector<std::string>& paths, const DatasetArgs& args) {
  std::vector<core::Motion> all;
  for (const std::string& p : paths) {
    std::vector<core::Motion> m = load_all({p}, args);
    if (io::detect_format(std::filesystem::path(m.front().trajectory.source).parent_path()) ==
        io::DatasetFormat::kXsens) {
      std::fprintf(stderr, "eval compensation: %s holds Xsens recordings: retargeted to the robot first\n", p.c_str());
      m = retarget::load_retargeted_dataset(retarget::make_retarget_model(retarget::load_default_robot_home()), p,
                                            args.load_options());
    }
    all.insert(all.end(), std::make_move_iterator(m.begin()), std::make_move_iterator(m.end()));
  }
  return all;
}

void run_compensation(CompensationArgs& a) {
  a.options.config.blend = a.blend == "paper" ? compensate::BlendMode::kPaper : compensate::BlendMode::kBounded;
  if (a.sweep) a.options.round_trips_s = {0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0};
  if (a.anticipate_balance && !a.on_robot) throw CLI::ValidationError("--anticipate-balance needs --on-robot");
  if (a.on_robot) {
    a.options.on_robot = runtime::robot_in_the_loop(a.anticipate_balance);
    std::fprintf(stderr, "eval compensation: on the robot (whole-body controller and MuJoCo, %s)\n",
                 a.anticipate_balance ? "every signal anticipated" : "balance signals from the delayed command");
  }
  const auto load = [&a](const std::vector<std::string>& paths) {
    return a.on_robot ? load_robot_references(paths, a.dataset) : load_all(paths, a.dataset);
  };
  eval::CompensationReport report;
  if (!a.train.empty() || !a.test.empty()) {
    if (a.train.empty() || a.test.empty()) throw CLI::ValidationError("--train and --test go together");
    const auto train = load(a.train);
    const auto test = load(a.test);
    std::fprintf(stderr, "eval compensation: %zu training and %zu test motions, %zu round trips\n", train.size(),
                 test.size(), a.options.round_trips_s.size());
    report = eval::evaluate_compensation(train, test, a.options);
  } else {
    const std::vector<std::string> paths = a.datasets.empty() ? std::vector<std::string>{default_dataset()} : a.datasets;
    const auto motions = load(paths);
    std::fprintf(stderr, "eval compensation: leave-one-out over %zu motions, %zu round trips\n", motions.size(),
                 a.options.round_trips_s.size());
    report = eval::evaluate_compensation_loo(motions, a.options);
  }
  if (a.per_motion) std::fputs(eval::format_motions(report).c_str(), stdout);
  std::fputs(eval::format_table(report).c_str(), stdout);
  if (!a.json.empty()) {
    core::write_file_atomic(a.json, eval::to_json(report));
    std::fprintf(stderr, "wrote %s\n", a.json.c_str());
  }
  if (!a.plot.empty()) {
    eval::plot_compensation(report, a.plot);
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
}

}  // namespace

void add_compensator_options(CLI::App& cmd, compensate::CompensatorConfig& config, std::string& blend) {
  cmd.add_option("--blend", blend,
                 "transition from delayed to predicted: 'paper' (S28 literally, one step of i per tick: 20 cm take\n"
                 "2 s) or 'bounded' (the same sigmoid, never longer than --blend-max)")
      ->check(CLI::IsMember({"paper", "bounded"}))
      ->capture_default_str();
  cmd.add_option("--blend-max", config.blend_max_s, "longest bounded blend [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--recognition-window", config.recognition_window_s,
                 "seconds of motion observed after the onset before recognising")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--divergence-sigmas", config.divergence_sigmas,
                 "fallback when a hand leaves the learned band by this many sigma + --divergence-margin (paper: 1)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--divergence-margin", config.divergence_margin_m, "margin of the fallback band [m] (paper: 0.05)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--obs-noise-scale", config.obs_noise_scale,
                 "conditioning noise variance of the compensator, times the model's")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--jitter-buffer", config.jitter_buffer_s, "the operator's fixed jitter buffer d [s] (tau_b = tau_b,D + d)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
}

void register_eval(CLI::App& app) {
  CLI::App* eval = app.add_subcommand("eval", "regenerate the paper's experiments (tables and figures)");
  eval->require_subcommand(1);

  auto args = std::make_shared<PredictionArgs>();
  CLI::App* pred = eval->add_subcommand(
      "prediction",
      "Table S1 and Fig. 5: condition each held-out motion on its first part (nothing, the recognition window,\n"
      "1/4, 1/2), predict the rest, and report per signal the RMS error over the rest and the error 0.5-2 s\n"
      "after the last observation, next to holding the last observed value (what a delayed robot shows).\n"
      "Leave-one-out over DATASET... (default: the shipped PutasideBox recordings), or --train/--test.");
  pred->add_option("datasets", args->datasets, "dataset folders for leave-one-out (a task folder or a folder of tasks)");
  pred->add_option("--train", args->train, "training dataset folders (with --test)");
  pred->add_option("--test", args->test, "test dataset folders (with --train)");
  pred->add_option("--json", args->json, "write the records as JSON to this file");
  pred->add_option("--plot", args->plot, "draw Fig. 5 to this file (.png or .svg)");
  pred->add_option("--table", args->table, "what to print: 'full' (every signal, ProMP and hold-last, at every horizon) "
                   "or 's1' (the paper's Table S1 rows, mean +- std, and whether each falls)")
      ->check(CLI::IsMember({"full", "s1"}))
      ->capture_default_str();
  pred->add_option("--recognition-window", args->options.recognition_window_s,
                   "seconds of motion observed for the initial recognition")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_dataset_options(*pred, args->dataset);
  add_train_options(*pred, args->options.train);
  add_recognition_options(*pred, args->options.recognition);
  pred->callback([args] { run_prediction(*args); });

  auto c = std::make_shared<CompensationArgs>();
  CLI::App* comp = eval->add_subcommand(
      "compensation",
      "Table S2, Fig. 6 and Fig. 7: every held-out motion is sent as 100 Hz command packets through a link\n"
      "with tau_f = tau_f,D + N(0, sigma), compensated tick by tick, and compared with what the operator did:\n"
      "the RMS error between the operator's command and what the operator sees tau_b later, compensated and\n"
      "not, over every tick of the motion and over the ticks after the transition. Default: Table S2's 1.5 s\n"
      "round trip (tau_f ~ N(0.75 s, 0.1 s), tau_b = 0.75 s); --sweep: Fig. 7's round trips 0-4 s\n"
      "(tau_f,D = tau/2, sigma = 2/15 tau_f,D, tau_b = tau_f,D).");
  comp->add_option("datasets", c->datasets, "dataset folders for leave-one-out (default: the shipped PutasideBox)");
  comp->add_option("--train", c->train, "training dataset folders (with --test)");
  comp->add_option("--test", c->test, "test dataset folders (with --train)");
  comp->add_option("--round-trip", c->options.round_trips_s, "mean round trips [s] to replay")
      ->check(link_seconds())
      ->capture_default_str();
  comp->add_flag("--per-motion", c->per_motion,
                 "also print one line per replayed motion: recognised task, alpha, onset, end of the transition,\n"
                 "fallback ticks, right-hand RMS error (compensated / delayed) with and after the transition");
  comp->add_flag("--sweep", c->sweep, "the round trips of Fig. 7: 0, 0.5, 1, 1.5, 2, 3, 4 s");
  comp->add_flag("--on-robot", c->on_robot,
                 "measure on the simulated robot: both references of every replay played through the whole-body\n"
                 "controller and MuJoCo as `prescient robot` plays them (the balance signals, CoM, waist and legs,\n"
                 "from the delayed command), the errors taken on the robot's signals (about 25x real time); Xsens\n"
                 "recordings (e.g. the default PutasideBox) are retargeted to the robot first");
  comp->add_flag("--anticipate-balance", c->anticipate_balance,
                 "with --on-robot: anticipate the balance signals too, as `prescient robot --anticipate-balance`");
  comp->add_option("--seed", c->options.seed, "seed of the link's jitter")->capture_default_str();
  comp->add_option("--json", c->json, "write the records as JSON to this file");
  comp->add_option("--plot", c->plot, "draw Fig. 7a and Fig. 6 to this file (.png or .svg)");
  add_compensator_options(*comp, c->options.config, c->blend);
  add_dataset_options(*comp, c->dataset);
  add_train_options(*comp, c->options.train);
  comp->callback([c] { run_compensation(*c); });

  register_eval_lstm(*eval);
}

}  // namespace prescient::cli
