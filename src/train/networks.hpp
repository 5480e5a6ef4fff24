#pragma once
// The networks and their training (libtorch, CPU, float64): the hypernetwork H(z) -> theta with
// its per-frame network f_theta(w) -> c, and the plain MLP baseline g([z, w]) -> c. This header
// is torch-free; networks.cpp is the only translation unit that includes <torch/torch.h>.
#include <functional>
#include <string>
#include <vector>

#include "train/dataset.hpp"
#include "train/model_file.hpp"

namespace softdeca::train {

/// Inputs and targets of n rows.
///   z  n by (D_id + D_mat) descriptors,  w  n by 52 weights,  c  n by K target coefficients
struct NetData {
  MatXd z, w, c;
};

struct NetOptions {
  std::vector<int> hyper_hidden{64, 64};
  Activation hyper_activation = Activation::tanh;
  std::vector<int> main_hidden{32};
  Activation main_activation = Activation::silu;
  std::vector<int> baseline_hidden{128, 128};
  Activation baseline_activation = Activation::silu;
  int epochs = 2000;
  int patience = 200;          ///< stop when the validation loss has not improved for this many epochs
  double learning_rate = 1e-3;
  int batch_size = 0;          ///< 0: full batch
  double weight_decay = 0.0;   ///< L2 penalty weight_decay * sum |W_l|^2 on the weight matrices (not biases) in each step
  double descriptor_noise = 0.5;  ///< std of Gaussian noise added to the descriptors z in each step (training only)
  unsigned long long seed = 1;
  int threads = 1;
  int log_every = 50;          ///< progress line every this many epochs (and the last)
  double loss_to_mm2 = 1.0;    ///< loss (mean squared coefficient error) times this = mean squared vertex error, mm^2
};

/// One epoch of the training curve: losses as RMS vertex error in mm (sqrt(loss * loss_to_mm2)).
struct EpochLog {
  int epoch = 0;
  double train_rms_mm = 0, val_rms_mm = 0;
};

struct TrainedNet {
  std::vector<DenseLayer> layers;  ///< hypernetwork H, or the baseline MLP (float32: what is exported)
  std::vector<LayerShape> main;    ///< the per-frame network's layers (hypernetwork only)
  std::vector<EpochLog> curve;
  int best_epoch = 0;              ///< the epoch whose weights were kept (lowest validation loss)
  double seconds = 0;
  long long parameters = 0;        ///< trainable parameters
};

/// Progress: network name, epoch (1-based), epochs, RMS train and validation errors (mm), seconds so far.
using Progress = std::function<void(const std::string&, int, int, double, double, double)>;

/// Trains H with Adam on the mean squared coefficient error of f_{H(z)}(w) against c, keeping
/// the weights of the epoch with the lowest validation loss; the kept weights are rounded to
/// float32 (the model file's precision). Deterministic for opt.seed and opt.threads.
TrainedNet train_hypernet(const NetData& train, const NetData& val, const NetOptions& opt, const Progress& progress);
/// The same for the baseline g([z, w]).
TrainedNet train_baseline(const NetData& train, const NetData& val, const NetOptions& opt, const Progress& progress);

/// The trained networks' outputs evaluated by libtorch (float64 on the float32 weights).
///   returns n by K
MatXd torch_predict_hypernet(const TrainedNet& net, const MatXd& z, const MatXd& w);
MatXd torch_predict_baseline(const TrainedNet& net, const MatXd& z, const MatXd& w);

}  // namespace softdeca::train
