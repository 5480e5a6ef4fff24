#pragma once
// The inference model file (.sdm, format version 1 or 2; byte layout in docs/inference-model-format.md):
// the trainer's in-memory model, written and read through the inference library
// (softdeca::infer::ModelFile), and the descriptor and correction formulas in double precision
// that the trainer uses on the file's float values. Torch-free.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "softdeca/infer/model_file.hpp"
#include "train/dataset.hpp"

namespace softdeca::train {

/// Activation codes and per-frame layer shapes are the file's own (the inference library's).
using Activation = infer::Activation;
using LayerShape = infer::LayerShape;
Activation activation_from_name(const std::string& name);  ///< "identity", "relu", "tanh", "silu"
const char* activation_name(Activation a);

/// y = act(W x + b).   W  out by in,  b  out
struct DenseLayer {
  Activation activation = Activation::identity;
  MatXf W;
  Eigen::VectorXf b;
};

/// Everything a model file holds; "3V" vectors are flattened V by 3.
struct SdmModel {
  std::string meta_json;         ///< META: UTF-8 JSON object
  std::uint32_t num_vertices = 0;
  MatX3i faces;                  ///< F by 3
  Eigen::VectorXf rig_neutral;   ///< 3V
  MatXf rig_deltas;              ///< 52 by 3V
  Eigen::VectorXf idpca_mean;    ///< 3V
  MatXf idpca_basis;             ///< D_id by 3V
  Eigen::VectorXf idpca_scale;   ///< D_id
  Eigen::VectorXd matnorm_offset, matnorm_scale;  ///< D_mat each
  Eigen::VectorXf corr_mean;     ///< 3V
  MatXf corr_basis;              ///< K by 3V (the values; on the int16 grid when corr_scale is set)
  Eigen::VectorXf corr_scale;    ///< K int16 steps (format version 2), or empty: float32 or bfloat16
  bool corr_bfloat16 = false;    ///< the basis values are bfloat16 (format version 3)
  std::vector<DenseLayer> hyper; ///< z (D_id + D_mat) -> theta
  std::vector<LayerShape> main;  ///< w (52) -> c (K)

  std::uint32_t d_id() const { return static_cast<std::uint32_t>(idpca_basis.rows()); }
  std::uint32_t d_mat() const { return static_cast<std::uint32_t>(matnorm_offset.size()); }
  std::uint32_t k() const { return static_cast<std::uint32_t>(corr_basis.rows()); }
  std::size_t theta_size() const;
};

/// Writes `m` (validated first) with softdeca::infer::ModelFile::write (PATH.tmp renamed when complete).
void write_sdm(const std::string& path, const SdmModel& m);
/// Reads and validates with softdeca::infer::ModelFile::read; InputError naming file, section and field.
SdmModel read_sdm(const std::string& path);

/// The trainer's side of the evaluation (double arithmetic on the file's float values):
///   z_id   D_id  from a neutral (3V):  z_k = ((x - mean) . basis_k) / scale_k
///   z_mat  D_mat from parameters p:    z_j = (p_j - offset_j) / scale_j
///   d = corr_mean + sum_k c_k corr_basis_k  (3V)
Eigen::VectorXd identity_code(const SdmModel& m, const Eigen::VectorXf& neutral);
Eigen::VectorXd material_code(const SdmModel& m, const Eigen::VectorXd& params);
Eigen::VectorXd correction(const SdmModel& m, const Eigen::VectorXd& c);

}  // namespace softdeca::train
