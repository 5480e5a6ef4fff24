// The blendshape rig with a learned, identity- and material-dependent correction:
//   x(w) = N0 + sum_s w_s D_s + mean_corr + U c,   c = f_theta(w),   theta = H([z_id, z_mat])
// A Model is loaded once, immutable and shared by any number of threads; each thread (or each
// character) owns a Context, which holds the identity, the material, theta and the output.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "softdeca/infer/error.hpp"
#include "softdeca/infer/model_file.hpp"

namespace softdeca::infer {

/// Lower-case lookup key of a blendshape name, the rule of the rest of softdeca:
/// "eyeBlink_L", "EyeBlinkLeft", "eyeblinkleft" -> "eyeblinkleft" (suffix _L/_R -> left/right,
/// then underscores dropped).
std::string normalise_shape_name(std::string_view name);

/// Columns of a 3V by n matrix (blendshape deltas, correction basis vectors) kept as their
/// non-zero vertex rows only: column j owns rows[start[j] .. start[j+1]), each a vertex index
/// with 3 values (x, y, z) in values.
struct VertexRowColumns {
  std::vector<std::uint32_t> start{0};
  std::vector<std::uint32_t> rows;
  std::vector<float> values;

  /// From n columns of 3V floats each, column j at data + j * 3V.
  void assign(const float* data, std::size_t n, std::uint32_t V);
  std::size_t num_columns() const { return start.size() - 1; }
  /// out += sum_j coef_j column_j  (out 3V floats; columns with coef_j = 0 skipped).
  void add_to(const float* coef, float* out) const;
};

/// How the per-frame correction U c is computed (chosen at load from the basis' zeros).
enum class CorrectionKernel {
  automatic,  ///< the cheapest of the three by bytes read per frame
  dense,      ///< one GEMV over 3V by K
  support,    ///< a GEMV over the rows of the vertices where the basis is non-zero, then a scatter
  sparse,     ///< per basis vector, its non-zero vertex rows (VertexRowColumns, as the rig)
};

class Model {
 public:
  /// Reads and validates a .sdm file (throws Error).
  static std::shared_ptr<const Model> load(const std::string& path,
                                           CorrectionKernel kernel = CorrectionKernel::automatic);
  /// A model from a file already in memory (validated again; `source` names it in errors).
  static std::shared_ptr<const Model> from_file(ModelFile file, const std::string& source = "model",
                                                CorrectionKernel kernel = CorrectionKernel::automatic);

  const ModelFile& file() const { return file_; }
  const std::string& source() const { return source_; }
  const std::vector<std::string>& blendshape_names() const { return file_.blendshape_names; }
  const std::vector<std::string>& material_names() const { return file_.material_names; }
  /// F by 3 vertex indices.
  const FacesMatrix& faces() const { return file_.faces; }
  std::uint32_t num_vertices() const { return file_.num_vertices; }
  std::size_t num_faces() const { return static_cast<std::size_t>(file_.faces.rows()); }
  std::size_t num_shapes() const { return kNumShapes; }
  std::size_t num_materials() const { return file_.d_mat(); }
  std::size_t num_corrections() const { return file_.k(); }

  /// Index of a blendshape by any common spelling (eyeBlinkLeft, EyeBlinkLeft, eyeBlink_L);
  /// -1 when no name matches.
  int shape_index(std::string_view name) const;
  /// Index of a material parameter by its exact name (META material_names); -1 when unknown.
  int material_index(std::string_view name) const;

  // ---- precomputed forms used by Context (public for benchmarks and tests) ----
  /// The kernel in use (never automatic).
  CorrectionKernel correction_kernel() const { return kernel_; }
  /// Vertices at which some basis vector is non-zero (ascending).
  const std::vector<std::uint32_t>& correction_support() const { return corr_support_; }
  /// Share of the basis' (vector, vertex) rows that are non-zero.
  double correction_density() const { return corr_density_; }
  /// dense: U  3V by K column-major; support: Us  3n by K over correction_support()'s rows.
  const Eigen::MatrixXf& correction_basis() const { return corr_dense_; }
  /// sparse: the K basis vectors' non-zero vertex rows.
  const VertexRowColumns& correction_sparse() const { return corr_sparse_; }
  /// Offsets of W and b of MAIN's layers in theta.
  struct MainLayer { LayerShape shape; std::size_t w_offset, b_offset; };
  const std::vector<MainLayer>& main_layers() const { return main_layers_; }
  std::size_t max_layer_width() const { return max_width_; }

 private:
  Model() = default;
  static std::shared_ptr<const Model> make(ModelFile file, const std::string& source, CorrectionKernel kernel);
  void precompute(CorrectionKernel kernel);

  ModelFile file_;
  std::string source_;
  std::vector<std::string> shape_keys_;  // normalised blendshape names
  CorrectionKernel kernel_ = CorrectionKernel::dense;
  std::vector<std::uint32_t> corr_support_;
  double corr_density_ = 1.0;
  Eigen::MatrixXf corr_dense_;
  VertexRowColumns corr_sparse_;
  std::vector<MainLayer> main_layers_;
  std::size_t max_width_ = 0;
};

/// Per-thread (or per-character) state. Not thread-safe itself; use one per thread.
class Context {
 public:
  /// Starts at the model's default identity (RIG) and the default material (every parameter
  /// at its MATNORM offset, i.e. z_mat = 0: the training mean when the trainer standardises).
  explicit Context(std::shared_ptr<const Model> model);

  const Model& model() const { return *model_; }

  /// New identity; runs the hypernetwork once.
  ///   neutral  3V floats (V by 3, row-major)
  ///   deltas   52 * 3V floats (shape-major: shape s, vertex v, xyz)
  void set_identity(const float* neutral, std::size_t neutral_size, const float* deltas,
                    std::size_t deltas_size);
  void set_identity(const Eigen::VectorXf& neutral, const MatrixXfR& deltas);
  void set_identity(const IdentityFile& identity);
  /// Reads a .sdrig file (IdentityFile::read) and sets it.
  void set_identity_file(const std::string& path);

  /// New material, D_mat parameters in META material_names order; runs the hypernetwork once.
  void set_material(const double* params, std::size_t n);
  void set_material(const std::vector<double>& params) { set_material(params.data(), params.size()); }
  /// By name; parameters not named stay at their MATNORM offset (the training mean).
  void set_material(const std::vector<std::pair<std::string, double>>& named);
  /// Current material parameters (D_mat).
  const std::vector<double>& material() const { return material_; }

  /// Positions for 52 weights (each finite and in 0..1): 3V floats, valid until the next call on
  /// this context.
  const float* evaluate(const float* weights, std::size_t n);
  const float* evaluate(const std::vector<float>& weights) { return evaluate(weights.data(), weights.size()); }
  /// Into a caller buffer of 3V floats.
  void evaluate(const float* weights, std::size_t n, float* out_positions);

  // ---- the pieces of evaluate(), unchecked weights (for benchmarks and tests) ----
  /// out = N0 + mean_corr + sum_s w_s D_s with the per-shape sparse deltas (the fast kernel).
  void linear_rig_sparse(const float* weights, float* out) const;
  /// c = f_theta(w) (K floats, valid until the next call).
  const float* correction_coefficients(const float* weights);
  /// out += U c.
  void add_correction(const float* c, float* out) const;
  /// theta = H([z_id, z_mat]).
  const Eigen::VectorXf& theta() const { return theta_; }
  /// Share of (shape, vertex) delta rows that are non-zero.
  double rig_density() const;

 private:
  void check_weights(const float* weights, std::size_t n) const;
  void update_theta();

  std::shared_ptr<const Model> model_;
  // identity
  Eigen::VectorXf base_;                 // 3V: N0 + mean correction
  VertexRowColumns rig_;                 // the 52 deltas' non-zero vertex rows
  Eigen::VectorXd z_id_;
  // material
  std::vector<double> material_;
  Eigen::VectorXd z_mat_;
  // hypernetwork output and per-frame buffers
  Eigen::VectorXf theta_;
  Eigen::VectorXf layer_a_, layer_b_;
  mutable Eigen::VectorXf support_values_;  // 3n, for the support kernel
  Eigen::VectorXf positions_;
};

}  // namespace softdeca::infer
