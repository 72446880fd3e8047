// eval/prediction_test.cpp: tests of the Table S1 / Fig. 5 prediction experiment on the shipped real data
// (seven Xsens recordings of putting a box aside, leave-one-out) and of the error signals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/eval/prediction.hpp"
#include "prescient/eval/signals.hpp"

namespace prescient::eval {
namespace {

std::string data_dir() {
  std::string dir = PRESCIENT_SOURCE_DIR;
  dir += "/data/putaside_box";
  return dir;
}

class PredictionLoo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    motions_ = new std::vector<core::Motion>(io::load_dataset(data_dir()));
    report_ = new PredictionReport(evaluate_prediction_loo(*motions_, PredictionOptions{}));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete motions_;
  }
  static const PredictionRecord* find(const std::string& signal, Portion portion, std::optional<double> horizon) {
    for (const PredictionRecord& r : report_->records)
      if (r.signal == signal && r.portion == portion && r.horizon_s == horizon) return &r;
    return nullptr;
  }
  static std::vector<core::Motion>* motions_;
  static PredictionReport* report_;
};
std::vector<core::Motion>* PredictionLoo::motions_ = nullptr;
PredictionReport* PredictionLoo::report_ = nullptr;

TEST_F(PredictionLoo, TheShippedDataHoldsSevenMotionsOfOneTask) {
  ASSERT_EQ(motions_->size(), 7u);
  for (const core::Motion& m : *motions_) {
    EXPECT_EQ(m.task, motions_->front().task);
    EXPECT_GE(m.trajectory.find("right_hand_x"), 0);
  }
  EXPECT_EQ(report_->split, "leave-one-out");
  EXPECT_EQ(report_->motions.size(), 7u);
  EXPECT_EQ(report_->recognition_accuracy, 1.0);  // one task: always recognised
}

TEST_F(PredictionLoo, RightHandRecordsForEveryPortion) {
  const std::pair<Portion, const char*> portions[] = {{Portion::kNoObs, "no_obs"},
                                                      {Portion::kRecognition, "recognition"},
                                                      {Portion::kQuarter, "quarter"},
                                                      {Portion::kHalf, "half"}};
  for (const auto& [portion, name] : portions) {
    EXPECT_STREQ(label(portion), name);
    const PredictionRecord* r = find("right_hand", portion, std::nullopt);
    ASSERT_NE(r, nullptr) << name;
    EXPECT_EQ(r->n_motions, 7) << name;
    EXPECT_EQ(r->unit, "m");
    EXPECT_GT(r->promp_error, 0.0) << name;
    EXPECT_GT(r->hold_error, 0.0) << name;
    EXPECT_LE(r->promp_min, r->promp_error);
    EXPECT_GE(r->promp_max, r->promp_error);
    EXPECT_GE(r->promp_std, 0.0);
    EXPECT_LT(r->promp_error, 0.5) << name;  // below half a metre RMS: a sane prediction
  }
  EXPECT_EQ(find("right_hand", Portion::kNoObs, std::nullopt)->fraction, 0.0);
  const double rec = find("right_hand", Portion::kRecognition, std::nullopt)->fraction;
  EXPECT_GT(rec, 0.0);
  EXPECT_LT(rec, 0.5);
  // the 1 s window after the onset, as a fraction of the motion from its onset (3.4-4.5 s motions)
  EXPECT_NEAR(rec, 1.0 / 3.9, 0.04);
  EXPECT_EQ(find("right_hand", Portion::kQuarter, std::nullopt)->fraction, 0.25);
  EXPECT_EQ(find("right_hand", Portion::kHalf, std::nullopt)->fraction, 0.5);
  // every record over the rest of the motion covers the seven motions; horizons may be fewer
  for (const PredictionRecord& r : report_->records) {
    if (!r.horizon_s) {
      EXPECT_EQ(r.n_motions, 7) << r.signal << " " << label(r.portion);
    } else {
      EXPECT_LE(r.n_motions, 7);
    }
    EXPECT_TRUE(std::isfinite(r.promp_error)) << r.signal;
    EXPECT_TRUE(std::isfinite(r.hold_error)) << r.signal;
  }
}

TEST_F(PredictionLoo, HalfMotionPredictionBeatsHoldingTheLastValue) {
  const PredictionRecord* r = find("right_hand", Portion::kHalf, 1.0);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->n_motions, 7);
  const double ratio = r->promp_error / r->hold_error;
  ::testing::Test::RecordProperty("half_1s_ratio", std::to_string(ratio));
  std::printf("[ measured ] right_hand half +1.0 s: promp %.4f m, hold %.4f m, ratio %.3f\n", r->promp_error,
              r->hold_error, ratio);
  EXPECT_LT(r->promp_error, 0.6 * r->hold_error);
}

TEST_F(PredictionLoo, ErrorFallsFromQuarterToHalf) {
  const PredictionRecord* quarter = find("right_hand", Portion::kQuarter, std::nullopt);
  const PredictionRecord* half = find("right_hand", Portion::kHalf, std::nullopt);
  ASSERT_NE(quarter, nullptr);
  ASSERT_NE(half, nullptr);
  std::printf("[ measured ] right_hand rest RMS: no_obs %.4f, recognition %.4f, quarter %.4f, half %.4f m\n",
              find("right_hand", Portion::kNoObs, std::nullopt)->promp_error,
              find("right_hand", Portion::kRecognition, std::nullopt)->promp_error, quarter->promp_error,
              half->promp_error);
  EXPECT_LT(half->promp_error, quarter->promp_error);
}

TEST_F(PredictionLoo, CurvesCoverEverySignalAndPortion) {
  // groups first, then every column: right_hand, left_hand, then the 7 columns
  const std::vector<ErrorSignal> signals = error_signals(motions_->front().trajectory);
  ASSERT_EQ(report_->curves.size(), 4 * signals.size());
  for (const ErrorCurve& c : report_->curves) {
    ASSERT_EQ(c.phase.size(), 101u);
    EXPECT_EQ(c.phase.front(), 0.0);
    EXPECT_EQ(c.phase.back(), 1.0);
    ASSERT_EQ(c.errors.size(), 7u);
    for (const std::vector<double>& e : c.errors) {
      ASSERT_EQ(e.size(), 101u);
      // NaN before the last observation, finite after it
      EXPECT_TRUE(std::isfinite(e.back())) << c.signal;
      if (c.portion == Portion::kNoObs) {
        EXPECT_TRUE(std::isfinite(e.front()));
      }
      if (c.portion == Portion::kHalf) {
        EXPECT_TRUE(std::isnan(e[10])) << c.signal;
        EXPECT_TRUE(std::isfinite(e[60])) << c.signal;
      }
    }
  }
  for (const MotionOutcome& m : report_->motions) {
    EXPECT_EQ(m.recognised_task, m.task);
    EXPECT_GT(m.alpha, 0.5);
    EXPECT_LT(m.alpha, 2.0);
    EXPECT_GT(m.duration_s, 3.0);
    EXPECT_LT(m.duration_s, 5.0);
  }
}

TEST_F(PredictionLoo, JsonHasTheDocumentedFields) {
  const nlohmann::json j = nlohmann::json::parse(to_json(*report_));
  EXPECT_EQ(j.at("experiment"), "prediction");
  EXPECT_EQ(j.at("split"), "leave-one-out");
  EXPECT_EQ(j.at("recognition_accuracy"), 1.0);
  ASSERT_EQ(j.at("records").size(), report_->records.size());
  std::set<std::string> labels;
  int n_rest = 0, n_horizon = 0;
  for (const nlohmann::json& r : j.at("records")) {
    for (const char* key :
         {"signal", "fraction", "label", "horizon_s", "promp_error", "hold_error", "unit", "n_motions"})
      EXPECT_TRUE(r.contains(key)) << key;
    EXPECT_TRUE(r.at("signal").is_string());
    EXPECT_TRUE(r.at("fraction").is_number());
    EXPECT_TRUE(r.at("promp_error").is_number());
    EXPECT_TRUE(r.at("hold_error").is_number());
    EXPECT_TRUE(r.at("unit").is_string());
    EXPECT_TRUE(r.at("n_motions").is_number_integer());
    labels.insert(r.at("label").get<std::string>());
    if (r.at("horizon_s").is_null()) {
      ++n_rest;
      EXPECT_EQ(r.at("n_motions"), 7);
    } else {
      ++n_horizon;
      EXPECT_TRUE(r.at("horizon_s").is_number());
    }
  }
  EXPECT_EQ(labels, (std::set<std::string>{"no_obs", "recognition", "quarter", "half"}));
  EXPECT_GT(n_rest, 0);
  EXPECT_GT(n_horizon, 0);
  // the record of right_hand, half, +1.0 s carries the report's numbers
  const PredictionRecord* half = find("right_hand", Portion::kHalf, 1.0);
  ASSERT_NE(half, nullptr);
  bool found = false;
  for (const nlohmann::json& r : j.at("records"))
    if (r.at("signal") == "right_hand" && r.at("label") == "half" && r.at("horizon_s") == 1.0) {
      found = true;
      EXPECT_DOUBLE_EQ(r.at("promp_error").get<double>(), half->promp_error);
      EXPECT_DOUBLE_EQ(r.at("hold_error").get<double>(), half->hold_error);
      EXPECT_EQ(r.at("unit"), "m");
      EXPECT_EQ(r.at("fraction"), 0.5);
    }
  EXPECT_TRUE(found);
  ASSERT_EQ(j.at("motions").size(), 7u);
  for (const nlohmann::json& m : j.at("motions"))
    for (const char* key : {"task", "id", "recognised_task", "alpha_at_half", "duration_s"})
      EXPECT_TRUE(m.contains(key)) << key;
  // the table names the signals and the portions
  const std::string table = format_table(*report_);
  EXPECT_NE(table.find("right_hand"), std::string::npos);
  EXPECT_NE(table.find("[half]"), std::string::npos);
  EXPECT_NE(table.find("leave-one-out, 7 motions"), std::string::npos);
}

TEST(Prediction, RejectsTooFewMotionsAndUnknownTasks) {
  const std::vector<core::Motion> motions = io::load_dataset(data_dir());
  EXPECT_THROW(evaluate_prediction_loo({motions[0], motions[1]}, PredictionOptions{}), std::invalid_argument);
  EXPECT_THROW(evaluate_prediction(motions, {}, PredictionOptions{}), std::invalid_argument);
  core::Motion other = motions[6];
  other.task = "juggle";
  const std::vector<core::Motion> train(motions.begin(), motions.begin() + 6);
  EXPECT_THROW(evaluate_prediction(train, {other}, PredictionOptions{}), core::InputError);
}

// issue 19: a one-row test recording left nothing to observe (an index of -1 into the tasks, std::bad_alloc)
TEST(Prediction, RefusesAOneSampleTestRecordingNamingIt) {
  const std::vector<core::Motion> motions = io::load_dataset(data_dir());
  const std::vector<core::Motion> train(motions.begin(), motions.begin() + 6);
  core::Motion one = motions[6];
  one.trajectory = core::slice(one.trajectory, 0, 1);
  try {
    (void)evaluate_prediction(train, {one}, PredictionOptions{});
    FAIL() << "a one-sample test recording was evaluated";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), one.trajectory.source);
    EXPECT_NE(std::string(e.what()).find("at least 2 samples"), std::string::npos) << e.what();
  }
}

TEST(Prediction, ExplicitSplitPredictsTheHeldOutMotion) {
  const std::vector<core::Motion> motions = io::load_dataset(data_dir());
  const std::vector<core::Motion> train(motions.begin(), motions.begin() + 6);
  PredictionOptions options;
  options.horizons_s = {1.0};
  options.curve_points = 11;
  const PredictionReport report = evaluate_prediction(train, {motions[6]}, options);
  EXPECT_EQ(report.split, "train/test");
  ASSERT_EQ(report.motions.size(), 1u);
  EXPECT_EQ(report.motions[0].id, motions[6].id);
  for (const PredictionRecord& r : report.records) {
    EXPECT_EQ(r.n_motions, 1);
    EXPECT_EQ(r.promp_std, 0.0);  // one motion
    EXPECT_EQ(r.promp_min, r.promp_error);
    if (r.horizon_s) {
      EXPECT_EQ(*r.horizon_s, 1.0);
    }
  }
  EXPECT_EQ(report.curves.front().phase.size(), 11u);
}

// ------------------------------------------------------------------------------------------------ error signals

core::Trajectory example_trajectory() {
  core::Trajectory t;
  t.names = {"waist_z", "right_hand_x", "right_hand_y", "right_hand_z", "left_hand_x", "left_hand_z", "q_x"};
  t.units = {"m", "m", "m", "m", "m", "m", "rad"};
  t.time_s = Eigen::VectorXd::LinSpaced(2, 0.0, 1.0);
  t.values = Eigen::MatrixXd::Zero(2, 7);
  return t;
}

TEST(ErrorSignals, GroupsFirstThenEveryColumn) {
  const std::vector<ErrorSignal> s = error_signals(example_trajectory());
  // left_hand has no _y and q_x neither: no group for them
  ASSERT_EQ(s.size(), 8u);
  EXPECT_EQ(s[0].name, "right_hand");
  EXPECT_EQ(s[0].unit, "m");
  EXPECT_EQ(s[0].columns, (std::vector<int>{1, 2, 3}));
  const char* names[] = {"waist_z",     "right_hand_x", "right_hand_y", "right_hand_z",
                         "left_hand_x", "left_hand_z",  "q_x"};
  for (int c = 0; c < 7; ++c) {
    EXPECT_EQ(s[static_cast<std::size_t>(c + 1)].name, names[c]);
    EXPECT_EQ(s[static_cast<std::size_t>(c + 1)].columns, std::vector<int>{c});
  }
  EXPECT_EQ(s[7].unit, "rad");
}

TEST(ErrorSignals, GroupErrorIsEuclidean) {
  const std::vector<ErrorSignal> s = error_signals(example_trajectory());
  Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(7), b = Eigen::RowVectorXd::Zero(7);
  b << 9.0, 3.0, -4.0, 12.0, 1.0, 1.0, -2.5;  // right hand off by (3, -4, 12): 13
  EXPECT_DOUBLE_EQ(signal_error(s[0], a, b), 13.0);
  EXPECT_DOUBLE_EQ(signal_error(s[0], b, a), 13.0);
  EXPECT_DOUBLE_EQ(signal_error(s[1], a, b), 9.0);  // waist_z
  EXPECT_DOUBLE_EQ(signal_error(s[3], a, b), 4.0);  // right_hand_y, absolute
  EXPECT_DOUBLE_EQ(signal_error(s[7], a, b), 2.5);  // q_x
  EXPECT_EQ(signal_error(s[0], b, b), 0.0);
}

TEST(ErrorSignals, ShippedDataHasBothHands) {
  const std::vector<core::Motion> motions = io::load_dataset(data_dir());
  const core::Trajectory& t = motions.front().trajectory;
  const std::vector<ErrorSignal> s = error_signals(t);
  ASSERT_GE(s.size(), 2u);
  EXPECT_EQ(s[0].name, "right_hand");
  EXPECT_EQ(s[1].name, "left_hand");
  EXPECT_EQ(s[0].columns, (std::vector<int>{t.find("right_hand_x"), t.find("right_hand_y"), t.find("right_hand_z")}));
  EXPECT_EQ(s.size(), 2u + static_cast<std::size_t>(t.n_signals()));
}

}  // namespace
}  // namespace prescient::eval
