// lstm/forecaster_test.cpp: a small LSTM learns a periodic signal, deterministically with a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "prescient/lstm/forecaster.hpp"

namespace prescient::lstm {
namespace {

// a 10 Hz sine of period 2 s and amplitude 0.3 around 0.5 (a hand coordinate's range), phase-shifted per motion
std::vector<Eigen::VectorXd> sines(int n_series, int n_samples) {
  std::vector<Eigen::VectorXd> out;
  for (int s = 0; s < n_series; ++s) {
    Eigen::VectorXd v(n_samples);
    for (int i = 0; i < n_samples; ++i)
      v(i) = 0.5 + 0.3 * std::sin(2.0 * std::numbers::pi * (0.1 * i / 2.0) + 0.7 * s);
    out.push_back(v);
  }
  return out;
}

ForecasterOptions small() {
  ForecasterOptions o;
  o.window = 5;
  o.hidden = 10;
  o.epochs = 40;
  o.seed = 7;
  o.learning_rate = 1e-2;
  return o;
}

TEST(Forecaster, LearnsASineWaveHalfAPeriodAhead) {
  TrainingLog log;
  const Forecaster f = Forecaster::train(sines(6, 60), small(), &log);
  EXPECT_EQ(log.n_windows, 6 * (60 - 5));
  ASSERT_EQ(log.epoch_loss.size(), 40u);
  EXPECT_LT(log.epoch_loss.back(), 0.1 * log.epoch_loss.front());
  // unseen phases: the sample 0.5 s ahead (a quarter period) within 0.03 of the truth, 10 % of the amplitude
  const std::vector<Eigen::VectorXd> test = sines(9, 60);
  Eigen::MatrixXd in(40, 5);
  Eigen::VectorXd truth(40);
  for (int j = 0; j < 40; ++j) {
    const Eigen::VectorXd& s = test[8];
    in.row(j) = past_window(s, j + 10, 5).transpose();
    truth(j) = s(j + 10 + 5);
  }
  const Eigen::MatrixXd out = f.predict(in);
  ASSERT_EQ(out.rows(), 40);
  ASSERT_EQ(out.cols(), 5);
  const double mae = (out.col(4) - truth).cwiseAbs().mean();
  EXPECT_LT(mae, 0.03) << "mean absolute error 0.5 s ahead";
  // holding the last value is far worse on this signal
  EXPECT_GT((in.col(4) - truth).cwiseAbs().mean(), 5.0 * mae);
}

TEST(Forecaster, SameSeedSamePredictionsOtherSeedOther) {
  ForecasterOptions o = small();
  o.epochs = 5;
  const std::vector<Eigen::VectorXd> data = sines(3, 40);
  const Forecaster a = Forecaster::train(data, o);
  const Forecaster b = Forecaster::train(data, o);
  o.seed = 8;
  const Forecaster c = Forecaster::train(data, o);
  Eigen::MatrixXd in(3, 5);
  for (int j = 0; j < 3; ++j) in.row(j) = past_window(data[0], 10 + j, 5).transpose();
  const Eigen::MatrixXd pa = a.predict(in), pb = b.predict(in), pc = c.predict(in);
  EXPECT_EQ(pa, pb);  // bit-identical
  EXPECT_GT((pa - pc).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Forecaster, ANetworkTrainedInAGroupIsTheNetworkTrainedAlone) {
  ForecasterOptions o = small();
  o.epochs = 5;
  const std::vector<Eigen::VectorXd> a = sines(3, 40), b = sines(6, 40);
  const std::vector<Eigen::VectorXd> b3(b.begin() + 3, b.end());  // other phases, same lengths
  o.seed = 11;
  const Forecaster alone = Forecaster::train(a, o);
  const std::vector<Forecaster> group = Forecaster::train_group({b3, a, a}, {5, 11, 12}, o);
  ASSERT_EQ(group.size(), 3u);
  Eigen::MatrixXd in(4, 5);
  for (int j = 0; j < 4; ++j) in.row(j) = past_window(a[1], 8 + j, 5).transpose();
  EXPECT_LT((alone.predict(in) - group[1].predict(in)).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((group[1].predict(in) - group[2].predict(in)).cwiseAbs().maxCoeff(), 1e-6);  // another seed
  // unequal window counts cannot share a group
  EXPECT_THROW(Forecaster::train_group({a, sines(3, 30)}, {1, 2}, o), std::invalid_argument);
}

TEST(Forecaster, PastWindowRestsAtTheFirstSampleAndBadInputThrows) {
  Eigen::VectorXd s(4);
  s << 1, 2, 3, 4;
  EXPECT_EQ(past_window(s, 1, 3), (Eigen::Vector3d(1, 1, 2)));
  EXPECT_EQ(past_window(s, 3, 3), (Eigen::Vector3d(2, 3, 4)));
  ForecasterOptions o = small();
  EXPECT_THROW(Forecaster::train({s}, o), std::invalid_argument);  // 4 samples, window 5: no example
  Eigen::VectorXd bad = Eigen::VectorXd::Constant(20, 1.0);
  bad(3) = std::nan("");
  EXPECT_THROW(Forecaster::train({bad}, o), std::invalid_argument);
  const Forecaster f = Forecaster::train(sines(1, 20), [] {
    ForecasterOptions q = small();
    q.epochs = 1;
    return q;
  }());
  EXPECT_THROW(f.predict(Eigen::MatrixXd::Zero(2, 4)), std::invalid_argument);
}

}  // namespace
}  // namespace prescient::lstm
