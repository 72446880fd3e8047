// lstm/comparison.hpp: Figs. S6-S7 — the error of the point predicted 1 s and 2 s ahead by the LSTM, the ProMP
// predictor and the delayed trajectory, per hand coordinate and test motion, with Mann-Whitney U tests.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/eval/prediction.hpp"
#include "prescient/eval/stats.hpp"
#include "prescient/lstm/forecaster.hpp"

namespace prescient::lstm {

// how the comparison runs. "The point predicted h ahead", the same for the three predictors: on the 10 Hz grid of
// each test motion, at every time t from the end of the ProMP's recognition window to T - h (t measured from the
// motion's first sample, T its duration), each predictor is given the motion up to t — what a robot with a delay
// h has received when the operator is at t + h — and predicts the position at t + h:
//   LSTM: the last of its k outputs from the k newest 10 Hz samples up to t (k = h x 10 Hz);
//   ProMP: recognition (S17, speed S18 + continuous search) and conditioning on every sample up to t at the
//          recording's rate, then the posterior mean at t + h (eval prediction's predictor);
//   delayed: the value at t (a robot without prediction shows at t + h the command of t).
// The error of a motion and coordinate is the mean over those t of |prediction - truth(t + h)|.
struct ComparisonOptions {
  std::vector<std::string> signals = {"right_hand_x", "right_hand_y", "right_hand_z",
                                      "left_hand_x",  "left_hand_y",  "left_hand_z"};
  std::vector<double> horizons_s = {1.0, 2.0};  // Fig. S6, Fig. S7
  double rate_hz = 10.0;                        // the LSTM's subsampling (from 100 Hz in the paper)
  int seeds = 10;                               // LSTMs trained per signal and horizon (seeds 1..seeds)
  ForecasterOptions lstm;                       // window set per horizon; seed set per replicate
  int threads = 2;                              // networks trained at once (torch itself runs single-threaded)
  eval::PredictionOptions promp;                // training, recognition and its window
};

// the per-motion errors of one coordinate at one horizon
struct CoordinateErrors {
  std::string signal;
  std::vector<double> lstm;     // (seeds x motions), seed-major: every replicate is a sample
  std::vector<double> promp;    // (motions)
  std::vector<double> delayed;  // (motions)
};

// one pairwise test
struct PairTest {
  std::string signal;  // a coordinate, or "all" (every coordinate pooled)
  std::string a, b;    // "lstm", "promp", "delayed"
  eval::MannWhitney test;
  double median_a = 0.0, median_b = 0.0;
};

// Fig. S6 (1 s) or Fig. S7 (2 s)
struct HorizonResult {
  double horizon_s = 0.0;
  int window = 0;                       // k
  std::vector<CoordinateErrors> coordinates;
  std::vector<PairTest> tests;
  int n_motions = 0;                    // test motions with at least one evaluation time
  std::vector<std::string> skipped;     // test motions shorter than the recognition window + h
  int n_networks = 0;
  double lstm_train_time_s = 0.0;       // wall time of training every network of this horizon
  double mean_final_loss = 0.0;         // mean over the networks of the last epoch's normalised MSE
};

struct ComparisonReport {
  std::string split;  // "train/test" or "leave-one-out"
  int seeds = 0, epochs = 0, n_train = 0;
  std::vector<HorizonResult> horizons;
};

// trains on `train`, evaluates on `test`
ComparisonReport compare(const std::vector<core::Motion>& train, const std::vector<core::Motion>& test,
                         const ComparisonOptions& options);
// leave-one-out: each motion evaluated by LSTMs and a ProMP library trained on all the others
ComparisonReport compare_loo(const std::vector<core::Motion>& motions, const ComparisonOptions& options);

// medians per coordinate and predictor, and every pair's p-value
std::string format_table(const ComparisonReport& report);
std::string to_json(const ComparisonReport& report);
// Figs. S6a / S7a: one box-plot panel per horizon, three boxes per coordinate
void plot_comparison(const ComparisonReport& report, const std::filesystem::path& out);

}  // namespace prescient::lstm
