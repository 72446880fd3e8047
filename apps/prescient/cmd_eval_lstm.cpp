// apps/prescient/cmd_eval_lstm.cpp: `prescient eval lstm` — Figs. S6-S7, the LSTM baseline against the ProMPs
// (only in builds with libtorch; otherwise it says so).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#if PRESCIENT_HAVE_LSTM
#include "prescient/lstm/comparison.hpp"
#endif

namespace prescient::cli {
namespace {

struct LstmArgs {
  std::vector<std::string> datasets;
  std::vector<std::string> train, test;
  std::string json, plot;
  std::vector<double> horizons_s = {1.0, 2.0};
  int seeds = 10, epochs = 100, threads = 2, hidden = 10, batch = 16;
  double learning_rate = 1e-3, recognition_window_s = 0.5;
  DatasetArgs dataset;
  promp::TrainOptions train_options;
  promp::RecognitionOptions recognition;
};

void run_lstm(const LstmArgs& a) {
#if PRESCIENT_HAVE_LSTM
  lstm::ComparisonOptions o;
  o.horizons_s = a.horizons_s;
  o.seeds = a.seeds;
  o.threads = a.threads;
  o.lstm.epochs = a.epochs;
  o.lstm.hidden = a.hidden;
  o.lstm.batch_size = a.batch;
  o.lstm.learning_rate = a.learning_rate;
  o.promp.train = a.train_options;
  o.promp.recognition = a.recognition;
  o.promp.recognition_window_s = a.recognition_window_s;
  lstm::ComparisonReport report;
  if (!a.train.empty() || !a.test.empty()) {
    if (a.train.empty() || a.test.empty()) throw CLI::ValidationError("--train and --test go together");
    const auto train = load_all(a.train, a.dataset);
    const auto test = load_all(a.test, a.dataset);
    std::fprintf(stderr, "eval lstm: %zu training and %zu test motions\n", train.size(), test.size());
    report = lstm::compare(train, test, o);
  } else {
    const std::vector<std::string> paths = a.datasets.empty() ? std::vector<std::string>{default_dataset()} : a.datasets;
    const auto motions = load_all(paths, a.dataset);
    std::fprintf(stderr, "eval lstm: leave-one-out over %zu motions\n", motions.size());
    report = lstm::compare_loo(motions, o);
  }
  std::fputs(lstm::format_table(report).c_str(), stdout);
  if (!a.json.empty()) {
    core::write_file_atomic(a.json, lstm::to_json(report));
    std::fprintf(stderr, "wrote %s\n", a.json.c_str());
  }
  if (!a.plot.empty()) {
    lstm::plot_comparison(report, a.plot);
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
#else
  (void)a;
  throw std::runtime_error(
      "eval lstm: this build of prescient has no LSTM (libtorch was not found, or PRESCIENT_LSTM=OFF, when it was "
      "configured): install libtorch-dev (scripts/setup.sh) and reconfigure with -DPRESCIENT_LSTM=ON");
#endif
}

}  // namespace

void register_eval_lstm(CLI::App& eval) {
  auto a = std::make_shared<LstmArgs>();
  CLI::App* cmd = eval.add_subcommand(
      "lstm",
      "Figs. S6 and S7: LSTMs (one per hand coordinate and seed; 10 Hz, previous k samples in, next k out, 10\n"
      "hidden units, Adam, MSE, batches of 16) against the ProMP predictor and the delayed trajectory. At every\n"
      "0.1 s of each test motion from the recognition window to T - h, each predictor gets the motion up to t\n"
      "and predicts t + h; a motion's error is the mean |prediction - truth|. Box plots and Mann-Whitney U tests.\n"
      "Leave-one-out over --dataset DIR... (default: PutasideBox), or --train/--test (e.g. Multiple tasks).");
  cmd->add_option("--dataset,datasets", a->datasets, "dataset folders for leave-one-out");
  cmd->add_option("--train", a->train, "training dataset folders (with --test)");
  cmd->add_option("--test", a->test, "test dataset folders (with --train)");
  cmd->add_option("--json", a->json, "write the per-motion errors and the tests as JSON to this file");
  cmd->add_option("--plot", a->plot, "draw the box plots (Figs. S6a, S7a) to this file (.png or .svg)");
  cmd->add_option("--horizon", a->horizons_s, "prediction horizons [s] (Fig. S6: 1, Fig. S7: 2)")
      ->check(CLI::Range(0.1, 10.0))
      ->capture_default_str();
  cmd->add_option("--seeds", a->seeds, "LSTMs trained per coordinate and horizon (paper: 10)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--epochs", a->epochs, "training epochs (paper: 100)")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--hidden", a->hidden, "hidden units (paper: 10)")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--batch", a->batch, "mini-batch size (paper: 16)")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--learning-rate", a->learning_rate, "Adam's learning rate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "networks trained at once (at most 2)")->check(CLI::Range(1, 2))->capture_default_str();
  cmd->add_option("--recognition-window", a->recognition_window_s,
                  "seconds of motion the ProMP observes before its first prediction (the first evaluation time)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_dataset_options(*cmd, a->dataset);
  add_train_options(*cmd, a->train_options);
  add_recognition_options(*cmd, a->recognition);
  cmd->callback([a] { run_lstm(*a); });
}

}  // namespace prescient::cli
