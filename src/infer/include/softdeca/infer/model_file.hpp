// The inference model file (.sdm, format versions 1 to 3) and the identity file (.sdrig, version 1):
// value types, a writer and a validating reader. The byte layout is documented in
// docs/inference-model-format.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "softdeca/infer/error.hpp"

namespace softdeca::infer {

/// Row-major float matrix: one row per shape / basis vector / output neuron.
using MatrixXfR = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// F by 3 vertex indices.
using FacesMatrix = Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

inline constexpr std::uint32_t kNumShapes = 52;
/// The newest model format this library reads and writes (3: CORR may hold a bfloat16 basis);
/// versions 1 (float32 basis) and 2 (int16 basis) are still read, and each model is written as
/// the oldest version that holds it (float32: 1, int16: 2, bfloat16: 3).
inline constexpr std::uint32_t kModelFormatVersion = 3;
inline constexpr std::uint32_t kIdentityFormatVersion = 1;

/// Activation codes of the file (HYPER and MAIN layers).
enum class Activation : std::uint32_t { identity = 0, relu = 1, tanh = 2, silu = 3 };

/// One layer of the hypernetwork: y = act(W x + b).
///   W  out by in
///   b  out
struct DenseLayer {
  Activation activation = Activation::identity;
  MatrixXfR W;
  Eigen::VectorXf b;
};

/// One layer of the per-frame network; its W and b live in theta.
struct LayerShape {
  std::uint32_t in = 0, out = 0;
  Activation activation = Activation::identity;
};

/// Everything a model file holds. Vectors "3V" are flattened V by 3 (vertex v, xyz).
/// The trainer fills this and calls write(); the library reads it with ModelFile::read().
struct ModelFile {
  // META
  std::vector<std::string> blendshape_names;  ///< 52 names, Apple's order
  std::vector<std::string> material_names;    ///< D_mat names, MATNORM order
  std::string units = "mm";
  std::string created_by;
  std::string training_json = "{}";           ///< free-form JSON object (figures of the training)
  // TOPO
  std::uint32_t num_vertices = 0;             ///< V
  FacesMatrix faces;                          ///< F by 3, each index < V
  // RIG: the default identity
  Eigen::VectorXf rig_neutral;                ///< 3V
  MatrixXfR rig_deltas;                       ///< 52 by 3V
  // IDPCA: z_k = ((x - mean) . basis_k) / scale_k
  Eigen::VectorXf idpca_mean;                 ///< 3V
  MatrixXfR idpca_basis;                      ///< D_id by 3V, orthonormal rows
  Eigen::VectorXf idpca_scale;                ///< D_id
  // MATNORM: z_j = (p_j - offset_j) / scale_j
  Eigen::VectorXd matnorm_offset;             ///< D_mat
  Eigen::VectorXd matnorm_scale;              ///< D_mat
  // CORR: d = mean + sum_k c_k basis_k
  Eigen::VectorXf corr_mean;                  ///< 3V
  MatrixXfR corr_basis;                       ///< K by 3V (the values, also for an int16 file)
  /// Empty: the basis is stored as float32 (format version 1) or bfloat16. K values: stored as
  /// int16, basis_ki = float(q_ki) * corr_scale_k exactly (format version 2; quantize_basis_i16()).
  Eigen::VectorXf corr_scale;
  /// The basis is stored as bfloat16, the upper 16 bits of each float32 value (format version 3;
  /// every value's lower 16 bits zero, quantize_basis_bf16()); never with corr_scale.
  bool corr_bfloat16 = false;
  // HYPER and MAIN
  std::vector<DenseLayer> hyper;              ///< z (D_id + D_mat) -> theta
  std::vector<LayerShape> main;               ///< w (52) -> c (K); weights in theta

  std::uint32_t d_id() const { return static_cast<std::uint32_t>(idpca_basis.rows()); }
  std::uint32_t d_mat() const { return static_cast<std::uint32_t>(matnorm_offset.size()); }
  std::uint32_t k() const { return static_cast<std::uint32_t>(corr_basis.rows()); }
  /// Size of theta that MAIN's layers need: sum over layers of out*in + out.
  std::size_t theta_size() const;

  /// Checks every size, index and value (as read() does); throws Error naming `where`.
  void validate(const std::string& where = "model") const;
  /// Validates, then writes the file (to PATH.tmp, renamed onto PATH when complete).
  void write(const std::string& path) const;
  /// Reads and validates a model file; throws Error naming file, section and field.
  static ModelFile read(const std::string& path);
};

/// Puts each row k of `basis` on an int16 grid: scale_k = max_i |b_ki| / 32767 (1 for a zero
/// row), q_ki = round(b_ki / scale_k), b_ki <- float(q_ki) * scale_k; returns the K scales (for
/// ModelFile::corr_scale). The change per entry is at most scale_k / 2.
Eigen::VectorXf quantize_basis_i16(MatrixXfR& basis);

/// Rounds every value of `basis` to the nearest bfloat16 (8 significant bits: the float32 with
/// its lower 16 bits rounded off, ties to even), so each entry moves by at most 2^-8 of itself (half a unit in the 8th bit);
/// returns the largest change (mm per unit coefficient). For ModelFile::corr_bfloat16.
float quantize_basis_bf16(MatrixXfR& basis);

/// An identity for Context::set_identity: the neutral skin and the 52 deltas (.sdrig file).
struct IdentityFile {
  std::string name;            ///< identity name (JSON meta)
  Eigen::VectorXf neutral;     ///< 3V
  MatrixXfR deltas;            ///< 52 by 3V

  void validate(const std::string& where = "identity") const;
  void write(const std::string& path) const;
  static IdentityFile read(const std::string& path);
};

}  // namespace softdeca::infer
