// The inference model file (.sdm, format versions 1 and 2) and the identity file (.sdrig, version 1):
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
/// The newest model format this library reads and writes (2: CORR may hold an int16 basis);
/// version 1 files (float32 basis) are still read, and a float32 model is written as version 1.
inline constexpr std::uint32_t kModelFormatVersion = 2;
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
  /// Empty: the basis is stored as float32 (format version 1). K values: stored as int16,
  /// basis_ki = float(q_ki) * corr_scale_k exactly (format version 2; quantize_basis_i16()).
  Eigen::VectorXf corr_scale;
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
