// lstm/forecaster.hpp: the paper's LSTM forecaster (Supplementary IV-H) — the previous k samples of one signal
// in, the next k out — trained with libtorch; no torch type in this header.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace prescient::lstm {

// the network and its training (defaults: the paper's Supplementary IV-H)
struct ForecasterOptions {
  int window = 10;              // k: samples in and samples out (10 at 10 Hz = 1 s, 20 = 2 s)
  int hidden = 10;              // hidden units of the single LSTM layer
  int epochs = 100;
  int batch_size = 16;
  double learning_rate = 1e-3;  // Adam's (PyTorch's default; the paper gives none)
  std::uint64_t seed = 1;       // initialisation and mini-batch order, both from core::PortableRandom(seed): not
                                // torch::manual_seed, whose generator is global and would couple the networks
                                // trained together (train_group) or concurrently
};

// what a training run measured
struct TrainingLog {
  std::vector<double> epoch_loss;  // (epochs) mean squared error per epoch, on the normalised signal
  int n_windows = 0;               // training examples (input window, output window)
  double train_time_s = 0.0;       // wall time (of the whole group with train_group)
};

// a trained forecaster of one signal; immutable after training, safe to share between threads for predict()
class Forecaster {
 public:
  // trains on series sampled at the forecaster's rate (each (n_i) values of one signal, one per motion). Every
  // window ending at sample j (0 <= j < n_i - k) is an example: input x[j-k+1..j] (indices below 0 take x[0]:
  // the signal rests at its first value before the motion starts), target x[j+1..j+k]. Values are normalised
  // by the training set's mean and standard deviation. Throws std::invalid_argument when no series is longer than
  // k samples, or a value is not finite. Thread-safe: concurrent calls train independent networks.
  static Forecaster train(const std::vector<Eigen::VectorXd>& series, const ForecasterOptions& options,
                          TrainingLog* log = nullptr);

  // trains independent networks at once, network g on series[g] with seeds[g] (options.seed ignored): the same
  // networks as one train() call each (own parameters, own normalisation, own mini-batch order, own Adam
  // moments), stacked into batched tensor operations, because at this size each libtorch operation costs far more
  // in overhead than in arithmetic. Every network must have the same number of training windows (the same
  // motions, another signal or seed); throws std::invalid_argument otherwise.
  static std::vector<Forecaster> train_group(const std::vector<std::vector<Eigen::VectorXd>>& series,
                                             const std::vector<std::uint64_t>& seeds,
                                             const ForecasterOptions& options,
                                             std::vector<TrainingLog>* logs = nullptr);

  // [in] inputs (n x k): n windows of the k newest samples, oldest first; returns (n x k): the next k samples of
  // each (column k - 1 is the sample k steps ahead)
  Eigen::MatrixXd predict(const Eigen::MatrixXd& inputs) const;

  int window() const;

 private:
  struct Impl;
  explicit Forecaster(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

// the past window ending at sample j of a series (indices below 0 take the first sample), (k)
Eigen::VectorXd past_window(const Eigen::VectorXd& series, int j, int k);

}  // namespace prescient::lstm
