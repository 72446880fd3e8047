// lstm/forecaster.cpp: the LSTM (1 input, `hidden` units, linear head to k outputs), trained with Adam on MSE.
#include "prescient/lstm/forecaster.hpp"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "prescient/core/random.hpp"

namespace prescient::lstm {
namespace {

// the network: an LSTM over the k input samples (one feature each), its last hidden state mapped to the k
// future samples by a linear layer: k inputs, k outputs, `hidden` hidden nodes (Supplementary IV-H)
struct NetImpl : torch::nn::Module {
  NetImpl(int hidden, int window)
      : lstm(register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(1, hidden).batch_first(true)))),
        head(register_module("head", torch::nn::Linear(hidden, window))) {}
  // x (B x k x 1) -> (B x k)
  torch::Tensor forward(const torch::Tensor& x) {
    const torch::Tensor out = std::get<0>(lstm->forward(x));  // (B x k x hidden)
    return head->forward(out.select(1, out.size(1) - 1));
  }
  torch::nn::LSTM lstm;
  torch::nn::Linear head;
};
TORCH_MODULE(Net);

// torch's default generator (used by the parameters' initialisation) is global: seeding and initialising are
// done under this lock, so that concurrent trainings each get the initialisation of their own seed
std::mutex& init_mutex() {
  static std::mutex m;
  return m;
}

torch::Tensor to_tensor(const Eigen::MatrixXd& m) {  // (rows x cols), row-major float
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) p[r * m.cols() + c] = static_cast<float>(m(r, c));
  return t;
}

}  // namespace

struct Forecaster::Impl {
  int window = 0;
  double mean = 0.0, scale = 1.0;
  mutable Net net{nullptr};  // forward only after training (under NoGradGuard), read-only
};

Forecaster::Forecaster(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

int Forecaster::window() const { return impl_->window; }

Eigen::VectorXd past_window(const Eigen::VectorXd& series, int j, int k) {
  Eigen::VectorXd w(k);
  for (int i = 0; i < k; ++i) {
    const int src = j - k + 1 + i;
    w(i) = series(std::clamp(src, 0, static_cast<int>(series.size()) - 1));
  }
  return w;
}

Forecaster Forecaster::train(const std::vector<Eigen::VectorXd>& series, const ForecasterOptions& options,
                             TrainingLog* log) {
  const auto start = std::chrono::steady_clock::now();
  const int k = options.window;
  if (k < 1 || options.hidden < 1 || options.epochs < 0 || options.batch_size < 1)
    throw std::invalid_argument("lstm: window, hidden units and batch size must be positive");
  // normalisation over every training value
  double sum = 0.0, sum_sq = 0.0;
  long count = 0, n_windows = 0;
  for (const Eigen::VectorXd& s : series) {
    if (!s.allFinite()) throw std::invalid_argument("lstm: a training series holds a non-finite value");
    sum += s.sum(), sum_sq += s.squaredNorm(), count += s.size();
    n_windows += std::max<long>(0, s.size() - k);
  }
  if (n_windows == 0) throw std::invalid_argument("lstm: no training series is longer than the window");
  auto impl = std::make_shared<Impl>();
  impl->window = k;
  impl->mean = sum / static_cast<double>(count);
  const double var = sum_sq / static_cast<double>(count) - impl->mean * impl->mean;
  impl->scale = var > 1e-18 ? std::sqrt(var) : 1.0;

  Eigen::MatrixXd x(n_windows, k), y(n_windows, k);
  long row = 0;
  for (const Eigen::VectorXd& s : series)
    for (int j = 0; j + k < s.size(); ++j, ++row) {
      x.row(row) = past_window(s, j, k).transpose();
      y.row(row) = s.segment(j + 1, k).transpose();
    }
  x = (x.array() - impl->mean) / impl->scale;
  y = (y.array() - impl->mean) / impl->scale;
  const torch::Tensor xt = to_tensor(x).unsqueeze(2);  // (N x k x 1)
  const torch::Tensor yt = to_tensor(y);               // (N x k)

  {
    const std::lock_guard<std::mutex> lock(init_mutex());
    torch::manual_seed(options.seed);
    impl->net = Net(options.hidden, k);
  }
  Net& net = impl->net;
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(options.learning_rate));
  // the mini-batch order: a Fisher-Yates shuffle per epoch from the seed's portable stream (not torch's global
  // generator, which concurrent trainings share)
  core::PortableRandom random(options.seed ^ 0x9e3779b97f4a7c15ULL);
  std::vector<std::int64_t> order(static_cast<std::size_t>(n_windows));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::int64_t>(i);
  TrainingLog local;
  local.n_windows = static_cast<int>(n_windows);
  net->train();
  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    for (std::size_t i = order.size() - 1; i > 0; --i) {
      const auto j = static_cast<std::size_t>(random.next() % (i + 1));
      std::swap(order[i], order[j]);
    }
    const torch::Tensor perm = torch::from_blob(order.data(), {n_windows}, torch::kInt64);
    double epoch_loss = 0.0;
    for (long b = 0; b < n_windows; b += options.batch_size) {
      const long e = std::min<long>(b + options.batch_size, n_windows);
      const torch::Tensor idx = perm.slice(0, b, e);
      optimizer.zero_grad();
      const torch::Tensor loss = torch::mse_loss(net->forward(xt.index_select(0, idx)), yt.index_select(0, idx));
      loss.backward();
      optimizer.step();
      epoch_loss += loss.item<double>() * static_cast<double>(e - b);
    }
    local.epoch_loss.push_back(epoch_loss / static_cast<double>(n_windows));
  }
  net->eval();
  local.train_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (log) *log = std::move(local);
  return Forecaster(std::move(impl));
}

Eigen::MatrixXd Forecaster::predict(const Eigen::MatrixXd& inputs) const {
  const int k = impl_->window;
  if (inputs.cols() != k) throw std::invalid_argument("lstm: predict needs windows of the network's length");
  Eigen::MatrixXd out(inputs.rows(), k);
  if (inputs.rows() == 0) return out;
  const torch::NoGradGuard no_grad;
  const Eigen::MatrixXd normalised = (inputs.array() - impl_->mean) / impl_->scale;
  const torch::Tensor y = impl_->net->forward(to_tensor(normalised).unsqueeze(2)).contiguous();
  const float* p = y.data_ptr<float>();
  for (Eigen::Index r = 0; r < out.rows(); ++r)
    for (Eigen::Index c = 0; c < k; ++c) out(r, c) = impl_->mean + impl_->scale * static_cast<double>(p[r * k + c]);
  return out;
}

}  // namespace prescient::lstm
