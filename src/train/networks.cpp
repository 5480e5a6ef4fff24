// Hypernetwork, per-frame network and baseline MLP in libtorch, and their training loop.
// The only translation unit of softdeca that includes <torch/torch.h>.
#include "train/networks.hpp"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <limits>

namespace softdeca::train {
namespace {

const auto kOpts = torch::TensorOptions().dtype(torch::kFloat64);

torch::Tensor to_tensor(const MatXd& m) {
  return torch::from_blob(const_cast<double*>(m.data()), {m.rows(), m.cols()}, kOpts).clone();
}
MatXd to_matrix(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous().to(torch::kFloat64);
  MatXd m(c.size(0), c.size(1));
  std::memcpy(m.data(), c.data_ptr<double>(), sizeof(double) * m.size());
  return m;
}

torch::Tensor apply(Activation a, const torch::Tensor& x) {
  switch (a) {
    case Activation::identity: return x;
    case Activation::relu: return torch::relu(x);
    case Activation::tanh: return torch::tanh(x);
    case Activation::silu: return torch::silu(x);
  }
  return x;
}

/// A dense stack: x <- act_l(x W_l^T + b_l); hidden layers use `hidden`, the last is linear.
struct Mlp {
  std::vector<torch::Tensor> W, b;
  std::vector<Activation> act;

  /// sizes = {in, h1, ..., out}; weights and biases ~ U(-1/sqrt(in), 1/sqrt(in)) (torch's default).
  Mlp(const std::vector<int>& sizes, Activation hidden) {
    for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
      const double bound = 1.0 / std::sqrt(std::max(sizes[l], 1));
      W.push_back((torch::rand({sizes[l + 1], sizes[l]}, kOpts) * 2 - 1) * bound);
      b.push_back((torch::rand({sizes[l + 1]}, kOpts) * 2 - 1) * bound);
      act.push_back(l + 2 < sizes.size() ? hidden : Activation::identity);
    }
    for (auto& t : params()) t.get().set_requires_grad(true);
  }
  std::vector<std::reference_wrapper<torch::Tensor>> params() {
    std::vector<std::reference_wrapper<torch::Tensor>> p;
    for (std::size_t l = 0; l < W.size(); ++l) { p.push_back(W[l]); p.push_back(b[l]); }
    return p;
  }
  std::vector<torch::Tensor> param_list() {
    std::vector<torch::Tensor> p;
    for (auto& t : params()) p.push_back(t.get());
    return p;
  }
  /// sum_l |W_l|^2 (biases excluded: the hypernetwork's last bias is f_theta's shared weights).
  torch::Tensor weight_norm2() const {
    torch::Tensor sum = torch::zeros({}, kOpts);
    for (const auto& w : W) sum = sum + w.square().sum();
    return sum;
  }
  torch::Tensor forward(torch::Tensor x) const {
    for (std::size_t l = 0; l < W.size(); ++l) x = apply(act[l], torch::addmm(b[l], x, W[l].t()));
    return x;
  }
};

/// Per-frame network f_theta(w), batched: row r of theta holds, layer after layer, W (out*in,
/// row-major) then b (out) for row r of w:  h <- act(W_r h + b_r).
torch::Tensor forward_main(const std::vector<LayerShape>& main, const torch::Tensor& theta, torch::Tensor h) {
  const int64_t B = theta.size(0);
  int64_t at = 0;
  for (const auto& l : main) {
    const int64_t nw = int64_t(l.out) * l.in;
    const torch::Tensor W = theta.narrow(1, at, nw).reshape({B, l.out, l.in});
    at += nw;
    const torch::Tensor b = theta.narrow(1, at, l.out);
    at += l.out;
    h = apply(l.activation, torch::bmm(W, h.unsqueeze(2)).squeeze(2) + b);
  }
  return h;
}

std::vector<LayerShape> main_layers(const NetOptions& opt, int K) {
  std::vector<LayerShape> L;
  std::uint32_t in = 52;
  for (int h : opt.main_hidden) { L.push_back({in, std::uint32_t(h), opt.main_activation}); in = h; }
  L.push_back({in, std::uint32_t(K), Activation::identity});
  return L;
}

/// Initial theta as a standard initialisation of the per-frame network: the hypernetwork's last
/// bias starts there and its last weights small, so that f_theta starts as an ordinary MLP.
torch::Tensor main_init(const std::vector<LayerShape>& main) {
  std::vector<torch::Tensor> parts;
  for (const auto& l : main) {
    const double bound = 1.0 / std::sqrt(double(l.in));
    parts.push_back((torch::rand({int64_t(l.out) * l.in}, kOpts) * 2 - 1) * bound);
    parts.push_back((torch::rand({int64_t(l.out)}, kOpts) * 2 - 1) * bound);
  }
  return torch::cat(parts);
}

std::vector<DenseLayer> export_layers(const Mlp& net) {
  std::vector<DenseLayer> out;
  for (std::size_t l = 0; l < net.W.size(); ++l) {
    DenseLayer d;
    d.activation = net.act[l];
    d.W = to_matrix(net.W[l]).cast<float>();
    const MatXd b = to_matrix(net.b[l].unsqueeze(1));
    d.b = b.col(0).cast<float>();
    out.push_back(std::move(d));
  }
  return out;
}

Mlp import_layers(const std::vector<DenseLayer>& layers) {
  Mlp net({}, Activation::identity);
  for (const auto& d : layers) {
    net.W.push_back(to_tensor(d.W.cast<double>()));
    net.b.push_back(to_tensor(MatXd(d.b.cast<double>())).squeeze(1));
    net.act.push_back(d.activation);
  }
  return net;
}

/// Adam on full batches or minibatches; returns the kept (best validation) weights in `net`.
///   loss(batch rows) -> scalar tensor;  the curve is logged as RMS mm
template <class Loss>
void fit(Mlp& net, const std::string& name, long long n_train, const Loss& loss_on, const NetOptions& opt,
         const Progress& progress, TrainedNet& result) {
  const auto t0 = std::chrono::steady_clock::now();
  torch::optim::Adam adam(net.param_list(), torch::optim::AdamOptions(opt.learning_rate));
  std::vector<torch::Tensor> best;
  for (auto& p : net.param_list()) best.push_back(p.detach().clone());
  double best_val = std::numeric_limits<double>::infinity();
  const int64_t n = static_cast<int64_t>(n_train);
  const int64_t bs = opt.batch_size > 0 && opt.batch_size < n ? opt.batch_size : n;
  for (int epoch = 1; epoch <= opt.epochs; ++epoch) {
    const torch::Tensor order = bs < n ? torch::randperm(n, torch::TensorOptions().dtype(torch::kLong))
                                       : torch::arange(n, torch::TensorOptions().dtype(torch::kLong));
    for (int64_t s = 0; s < n; s += bs) {
      adam.zero_grad();
      torch::Tensor l = loss_on(order.narrow(0, s, std::min<int64_t>(bs, n - s)), false);
      if (opt.weight_decay > 0) l = l + opt.weight_decay * net.weight_norm2();
      l.backward();
      adam.step();
    }
    double train_loss, val_loss;
    {
      torch::NoGradGuard no_grad;
      train_loss = loss_on(torch::Tensor(), false).template item<double>();
      val_loss = loss_on(torch::Tensor(), true).template item<double>();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.curve.push_back({epoch, std::sqrt(train_loss * opt.loss_to_mm2), std::sqrt(val_loss * opt.loss_to_mm2)});
    if (val_loss < best_val) {
      best_val = val_loss;
      result.best_epoch = epoch;
      auto p = net.param_list();
      for (std::size_t i = 0; i < p.size(); ++i) best[i] = p[i].detach().clone();
    }
    const bool stop = epoch - result.best_epoch >= opt.patience;
    if (progress && (epoch % opt.log_every == 0 || epoch == opt.epochs || stop || epoch == 1))
      progress(name, epoch, opt.epochs, result.curve.back().train_rms_mm, result.curve.back().val_rms_mm, secs);
    if (stop) break;
  }
  // Keep the best weights, rounded to float32 (what the model file stores).
  for (std::size_t l = 0; l < net.W.size(); ++l) {
    net.W[l] = best[2 * l].to(torch::kFloat32).to(torch::kFloat64);
    net.b[l] = best[2 * l + 1].to(torch::kFloat32).to(torch::kFloat64);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (auto& p : net.param_list()) result.parameters += p.numel();
}

/// Rows `idx` of t (all rows when idx is undefined).
torch::Tensor rows(const torch::Tensor& t, const torch::Tensor& idx) {
  return idx.defined() ? t.index_select(0, idx) : t;
}

/// Rows `idx` of the descriptors z for a training step, plus N(0, noise^2) per entry (noise > 0);
/// all rows unchanged when idx is undefined (the logged losses).
torch::Tensor step_descriptors(const torch::Tensor& z, const torch::Tensor& idx, double noise) {
  if (!idx.defined()) return z;
  torch::Tensor r = z.index_select(0, idx);
  return noise > 0 ? r + noise * torch::randn(r.sizes(), kOpts) : r;
}

void seed_torch(const NetOptions& opt) {
  torch::set_num_threads(opt.threads);
  torch::manual_seed(opt.seed);
}

}  // namespace

TrainedNet train_hypernet(const NetData& train, const NetData& val, const NetOptions& opt, const Progress& progress) {
  seed_torch(opt);
  const int K = static_cast<int>(train.c.cols());
  TrainedNet result;
  result.main = main_layers(opt, K);
  std::size_t theta = 0;
  for (const auto& l : result.main) theta += std::size_t(l.out) * l.in + l.out;
  std::vector<int> sizes{static_cast<int>(train.z.cols())};
  sizes.insert(sizes.end(), opt.hyper_hidden.begin(), opt.hyper_hidden.end());
  sizes.push_back(static_cast<int>(theta));
  Mlp H(sizes, opt.hyper_activation);
  {
    torch::NoGradGuard no_grad;
    H.W.back().mul_(0.1);
    H.b.back().copy_(main_init(result.main));
  }
  const torch::Tensor zt = to_tensor(train.z), wt = to_tensor(train.w), ct = to_tensor(train.c);
  const torch::Tensor zv = to_tensor(val.z), wv = to_tensor(val.w), cv = to_tensor(val.c);
  const auto& main = result.main;
  auto loss_on = [&](const torch::Tensor& idx, bool validation) {
    if (validation) return torch::mse_loss(forward_main(main, H.forward(zv), wv), cv);
    return torch::mse_loss(forward_main(main, H.forward(step_descriptors(zt, idx, opt.descriptor_noise)), rows(wt, idx)),
                           rows(ct, idx));
  };
  fit(H, "hypernet", train.z.rows(), loss_on, opt, progress, result);
  result.layers = export_layers(H);
  return result;
}

TrainedNet train_baseline(const NetData& train, const NetData& val, const NetOptions& opt, const Progress& progress) {
  seed_torch(opt);
  const int K = static_cast<int>(train.c.cols());
  std::vector<int> sizes{static_cast<int>(train.z.cols() + 52)};
  sizes.insert(sizes.end(), opt.baseline_hidden.begin(), opt.baseline_hidden.end());
  sizes.push_back(K);
  Mlp g(sizes, opt.baseline_activation);
  const torch::Tensor xt = torch::cat({to_tensor(train.z), to_tensor(train.w)}, 1), ct = to_tensor(train.c);
  const torch::Tensor xv = torch::cat({to_tensor(val.z), to_tensor(val.w)}, 1), cv = to_tensor(val.c);
  TrainedNet result;
  auto loss_on = [&](const torch::Tensor& idx, bool validation) {
    if (validation) return torch::mse_loss(g.forward(xv), cv);
    if (!idx.defined() || opt.descriptor_noise <= 0) return torch::mse_loss(g.forward(rows(xt, idx)), rows(ct, idx));
    torch::Tensor x = xt.index_select(0, idx);
    const int64_t dz = xt.size(1) - 52;
    x = torch::cat({x.narrow(1, 0, dz) + opt.descriptor_noise * torch::randn({x.size(0), dz}, kOpts), x.narrow(1, dz, 52)}, 1);
    return torch::mse_loss(g.forward(x), rows(ct, idx));
  };
  fit(g, "baseline", train.z.rows(), loss_on, opt, progress, result);
  result.layers = export_layers(g);
  return result;
}

MatXd torch_predict_hypernet(const TrainedNet& net, const MatXd& z, const MatXd& w) {
  torch::NoGradGuard no_grad;
  const Mlp H = import_layers(net.layers);
  return to_matrix(forward_main(net.main, H.forward(to_tensor(z)), to_tensor(w)));
}

MatXd torch_predict_baseline(const TrainedNet& net, const MatXd& z, const MatXd& w) {
  torch::NoGradGuard no_grad;
  const Mlp g = import_layers(net.layers);
  return to_matrix(g.forward(torch::cat({to_tensor(z), to_tensor(w)}, 1)));
}

}  // namespace softdeca::train
