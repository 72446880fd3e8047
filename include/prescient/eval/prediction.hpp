// eval/prediction.hpp: the prediction experiment of Table S1 and Fig. 5 — condition on the first part of each
// held-out motion, predict the rest, compare with the truth and with holding the last observed value.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/promp/recognition.hpp"
#include "prescient/promp/task_library.hpp"

namespace prescient::eval {

// the observed portions of Table S1
enum class Portion { kNoObs, kRecognition, kQuarter, kHalf };
const char* label(Portion portion);  // "no_obs", "recognition", "quarter", "half"

// how the experiment runs
struct PredictionOptions {
  promp::TrainOptions train;
  promp::RecognitionOptions recognition;
  double recognition_window_s = 1.0;          // (the paper: "about 1 s") seconds observed after the motion's onset for the initial recognition
  std::vector<double> horizons_s = {0.5, 1.0, 1.5, 2.0};
  int curve_points = 101;                      // samples of the error curves (normalised time of the motion)
};

// one row of the table: a signal, an observed portion, a horizon (none: the whole rest of the motion)
struct PredictionRecord {
  std::string signal;          // a column name, or a 3-D group ("right_hand": Euclidean error of _x/_y/_z)
  Portion portion = Portion::kNoObs;
  double fraction = 0.0;       // 0, the recognition window's mean fraction, 0.25, 0.5
  std::optional<double> horizon_s;
  double promp_error = 0.0;    // mean over motions (RMS over the rest, or the absolute error at the horizon)
  double promp_std = 0.0;      // std over motions
  double promp_min = 0.0, promp_max = 0.0;
  double hold_error = 0.0;     // the same for the hold-last-value baseline
  double hold_std = 0.0;
  std::string unit;
  int n_motions = 0;
};

// the error over the normalised time of each motion, for the Fig. 5 plot (one per signal group and portion)
struct ErrorCurve {
  std::string signal;
  Portion portion = Portion::kNoObs;
  std::vector<double> phase;                 // (curve_points) in [0, 1] of the true motion
  std::vector<std::vector<double>> errors;   // (n_motions x curve_points); NaN before the last observation
};

// what one held-out motion gave
struct MotionOutcome {
  std::string task, id;
  std::string recognised_task;  // at the recognition window
  double alpha = 1.0;           // at half motion
  double duration_s = 0.0;
  double onset_s = 0.0;          // detected motion onset (hand speed), where the recognition window starts
};

struct PredictionReport {
  std::vector<PredictionRecord> records;
  std::vector<ErrorCurve> curves;
  std::vector<MotionOutcome> motions;
  double recognition_accuracy = 0.0;   // share of motions whose task was recognised at the recognition window
  std::string split;                   // "leave-one-out" or "train/test"
};

// the experiment with an explicit split
PredictionReport evaluate_prediction(const std::vector<core::Motion>& train, const std::vector<core::Motion>& test,
                                     const PredictionOptions& options);
// leave-one-out over all motions (each motion predicted by a library trained on all the others)
PredictionReport evaluate_prediction_loo(const std::vector<core::Motion>& motions, const PredictionOptions& options);

// a readable table of the report (per signal and portion: RMS over the rest and each horizon, ProMP vs hold)
std::string format_table(const PredictionReport& report);
// the paper's Table S1 layout: its 13 trajectories (those present), the four portions as mean +- std of the RMS
// error over the rest of the motion, and whether each row falls from no obs to 1/2 motion
std::string format_table_s1(const PredictionReport& report);
// the report as JSON: split, recognition accuracy, every record (the rows of docs/prediction.md's tables) and
// every motion's outcome
std::string to_json(const PredictionReport& report);

}  // namespace prescient::eval
