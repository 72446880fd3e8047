// lstm/forecaster.cpp: the LSTM (1 input, `hidden` units, linear head to k outputs) written with libtorch tensor
// operations, G independent networks per graph (batched matrix products), trained with Adam on the MSE.
#include "prescient/lstm/forecaster.hpp"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "prescient/core/random.hpp"

namespace prescient::lstm {
namespace {

// the parameters of G stacked networks, H hidden units, k outputs. The cell is PyTorch's LSTM (gates i, f, g, o;
// two biases), its last hidden state mapped to the k future samples by a linear layer. Not torch::nn::LSTM:
// that module holds one network, and training 60 of them one after the other is 60 times the per-operation
// overhead that dominates at this size.
struct Params {
  torch::Tensor w_ih;  // (G x 1 x 4H)
  torch::Tensor w_hh;  // (G x H x 4H)
  torch::Tensor b_ih;  // (G x 1 x 4H)
  torch::Tensor b_hh;  // (G x 1 x 4H)
  torch::Tensor w_out; // (G x H x k)
  torch::Tensor b_out; // (G x 1 x k)
  std::vector<torch::Tensor> all() const { return {w_ih, w_hh, b_ih, b_hh, w_out, b_out}; }
};

// x (G x B x k) normalised windows -> (G x B x k) normalised predictions
torch::Tensor forward(const Params& p, const torch::Tensor& x) {
  const std::int64_t g = x.size(0), b = x.size(1), k = x.size(2), hidden = p.w_hh.size(1);
  torch::Tensor h = torch::zeros({g, b, hidden}), c = torch::zeros({g, b, hidden});
  const torch::Tensor bias = p.b_ih + p.b_hh;
  for (std::int64_t t = 0; t < k; ++t) {
    const torch::Tensor gates = x.select(2, t).unsqueeze(2) * p.w_ih + torch::bmm(h, p.w_hh) + bias;
    const std::vector<torch::Tensor> q = gates.chunk(4, 2);
    c = torch::sigmoid(q[1]) * c + torch::sigmoid(q[0]) * torch::tanh(q[2]);
    h = torch::sigmoid(q[3]) * torch::tanh(c);
  }
  return torch::baddbmm(p.b_out, h, p.w_out);
}

// PyTorch's initialisation of nn::LSTM and nn::Linear(H, k): every parameter uniform in +-1/sqrt(H), here drawn
// from each network's own seed (portable stream), so that a network does not depend on the others of its group
Params init_params(const std::vector<std::uint64_t>& seeds, int hidden, int k) {
  const auto g = static_cast<std::int64_t>(seeds.size());
  const std::int64_t h4 = 4 * hidden;
  Params p{torch::empty({g, 1, h4}), torch::empty({g, hidden, h4}), torch::empty({g, 1, h4}),
           torch::empty({g, 1, h4}), torch::empty({g, hidden, k}),  torch::empty({g, 1, k})};
  const double bound = 1.0 / std::sqrt(static_cast<double>(hidden));
  std::vector<torch::Tensor> tensors = p.all();
  for (std::int64_t n = 0; n < g; ++n) {
    core::PortableRandom random(seeds[static_cast<std::size_t>(n)]);
    for (torch::Tensor& t : tensors) {
      const std::int64_t per = t.numel() / g;
      float* data = t.data_ptr<float>() + n * per;
      for (std::int64_t i = 0; i < per; ++i) data[i] = static_cast<float>(bound * (2.0 * random.uniform() - 1.0));
    }
  }
  for (torch::Tensor& t : tensors) t.set_requires_grad(true);
  return p;
}

// the training windows of one network: x (N x k) inputs, y (N x k) targets
void windows(const std::vector<Eigen::VectorXd>& series, int k, Eigen::MatrixXd& x, Eigen::MatrixXd& y) {
  long n = 0;
  for (const Eigen::VectorXd& s : series) n += std::max<long>(0, s.size() - k);
  x.resize(n, k), y.resize(n, k);
  long row = 0;
  for (const Eigen::VectorXd& s : series)
    for (int j = 0; j + k < s.size(); ++j, ++row) {
      x.row(row) = past_window(s, j, k).transpose();
      y.row(row) = s.segment(j + 1, k).transpose();
    }
}

}  // namespace

struct Forecaster::Impl {
  int window = 0;
  double mean = 0.0, scale = 1.0;
  Params params;  // G = 1, no gradient; read-only after training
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
  std::vector<TrainingLog> logs;
  std::vector<Forecaster> f = train_group({series}, {options.seed}, options, log ? &logs : nullptr);
  if (log) *log = std::move(logs.front());
  return f.front();
}

std::vector<Forecaster> Forecaster::train_group(const std::vector<std::vector<Eigen::VectorXd>>& series,
                                                const std::vector<std::uint64_t>& seeds,
                                                const ForecasterOptions& options, std::vector<TrainingLog>* logs) {
  const auto start = std::chrono::steady_clock::now();
  const int k = options.window;
  if (k < 1 || options.hidden < 1 || options.epochs < 0 || options.batch_size < 1)
    throw std::invalid_argument("lstm: window, hidden units and batch size must be positive");
  if (series.empty() || series.size() != seeds.size())
    throw std::invalid_argument("lstm: one seed per network, at least one network");
  const auto g = static_cast<std::int64_t>(series.size());

  // windows and normalisation (each network's training mean and standard deviation)
  std::vector<double> mean(series.size()), scale(series.size());
  long n_windows = -1;
  torch::Tensor xt, yt;  // (G x N x k)
  for (std::size_t net = 0; net < series.size(); ++net) {
    double sum = 0.0, sum_sq = 0.0;
    long count = 0;
    for (const Eigen::VectorXd& s : series[net]) {
      if (!s.allFinite()) throw std::invalid_argument("lstm: a training series holds a non-finite value");
      sum += s.sum(), sum_sq += s.squaredNorm(), count += s.size();
    }
    Eigen::MatrixXd x, y;
    windows(series[net], k, x, y);
    if (x.rows() == 0) throw std::invalid_argument("lstm: no training series is longer than the window");
    if (n_windows >= 0 && x.rows() != n_windows)
      throw std::invalid_argument("lstm: the networks of a group need the same number of training windows");
    if (n_windows < 0) {
      n_windows = x.rows();
      xt = torch::empty({g, n_windows, k});
      yt = torch::empty({g, n_windows, k});
    }
    mean[net] = sum / static_cast<double>(count);
    const double var = sum_sq / static_cast<double>(count) - mean[net] * mean[net];
    scale[net] = var > 1e-18 ? std::sqrt(var) : 1.0;
    float* px = xt.data_ptr<float>() + static_cast<long>(net) * n_windows * k;
    float* py = yt.data_ptr<float>() + static_cast<long>(net) * n_windows * k;
    for (long r = 0; r < n_windows; ++r)
      for (int c = 0; c < k; ++c) {
        px[r * k + c] = static_cast<float>((x(r, c) - mean[net]) / scale[net]);
        py[r * k + c] = static_cast<float>((y(r, c) - mean[net]) / scale[net]);
      }
  }

  Params p = init_params(seeds, options.hidden, k);
  // one Adam over the stacked parameters: its moments are per element, so each network's update is its own
  torch::optim::Adam optimizer(p.all(), torch::optim::AdamOptions(options.learning_rate));
  // each network's mini-batch order: a Fisher-Yates shuffle per epoch from its seed's portable stream
  std::vector<core::PortableRandom> random;
  for (std::uint64_t seed : seeds) random.emplace_back(seed ^ 0x9e3779b97f4a7c15ULL);
  torch::Tensor order = torch::arange(n_windows, torch::kInt64).repeat({g, 1}).contiguous();  // (G x N)
  std::vector<std::vector<double>> epoch_loss(series.size());
  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    std::int64_t* po = order.data_ptr<std::int64_t>();
    for (std::int64_t net = 0; net < g; ++net) {
      std::int64_t* row = po + net * n_windows;
      for (long i = n_windows - 1; i > 0; --i) {
        const auto j = static_cast<long>(random[static_cast<std::size_t>(net)].next() % static_cast<std::uint64_t>(i + 1));
        std::swap(row[i], row[j]);
      }
    }
    torch::Tensor total = torch::zeros({g});
    for (long b = 0; b < n_windows; b += options.batch_size) {
      const long e = std::min<long>(b + options.batch_size, n_windows);
      const torch::Tensor idx = order.slice(1, b, e).unsqueeze(2).expand({g, e - b, k});
      const torch::Tensor xb = xt.gather(1, idx), yb = yt.gather(1, idx);
      optimizer.zero_grad();
      const torch::Tensor per_net = (forward(p, xb) - yb).pow(2).mean({1, 2});  // (G) each network's MSE
      per_net.sum().backward();  // the sum's gradient w.r.t. a network's parameters is that network's own
      optimizer.step();
      total += per_net.detach() * static_cast<double>(e - b);
    }
    const float* pt = total.data_ptr<float>();
    for (std::int64_t net = 0; net < g; ++net)
      epoch_loss[static_cast<std::size_t>(net)].push_back(static_cast<double>(pt[net]) / static_cast<double>(n_windows));
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<Forecaster> out;
  if (logs) logs->clear();
  for (std::int64_t net = 0; net < g; ++net) {
    auto impl = std::make_shared<Impl>();
    impl->window = k;
    impl->mean = mean[static_cast<std::size_t>(net)];
    impl->scale = scale[static_cast<std::size_t>(net)];
    auto one = [&](const torch::Tensor& t) { return t.detach().slice(0, net, net + 1).clone(); };
    impl->params = Params{one(p.w_ih), one(p.w_hh), one(p.b_ih), one(p.b_hh), one(p.w_out), one(p.b_out)};
    out.push_back(Forecaster(std::move(impl)));
    if (logs) logs->push_back({std::move(epoch_loss[static_cast<std::size_t>(net)]), static_cast<int>(n_windows), wall_s});
  }
  return out;
}

Eigen::MatrixXd Forecaster::predict(const Eigen::MatrixXd& inputs) const {
  const int k = impl_->window;
  if (inputs.cols() != k) throw std::invalid_argument("lstm: predict needs windows of the network's length");
  Eigen::MatrixXd out(inputs.rows(), k);
  if (inputs.rows() == 0) return out;
  const torch::NoGradGuard no_grad;
  torch::Tensor x = torch::empty({1, inputs.rows(), k});
  float* px = x.data_ptr<float>();
  for (Eigen::Index r = 0; r < inputs.rows(); ++r)
    for (Eigen::Index c = 0; c < k; ++c) px[r * k + c] = static_cast<float>((inputs(r, c) - impl_->mean) / impl_->scale);
  const torch::Tensor y = forward(impl_->params, x).contiguous();
  const float* p = y.data_ptr<float>();
  for (Eigen::Index r = 0; r < out.rows(); ++r)
    for (Eigen::Index c = 0; c < k; ++c) out(r, c) = impl_->mean + impl_->scale * static_cast<double>(p[r * k + c]);
  return out;
}

}  // namespace prescient::lstm
