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

  /// From n columns of 3V floats each, column j at data + j * 3V. A vertex row is kept when
  /// max(|x|, |y|, |z|) > drop_at_most (0: every non-zero row). Returns the most the dropped
  /// rows can move one vertex for coefficients in [-1, 1]: max_v sum_j |d_jv| (mm; 0 when none
  /// is dropped), the error bound that pruning costs.
  double assign(const float* data, std::size_t n, std::uint32_t V, float drop_at_most = 0.0f);
  std::size_t num_columns() const { return start.size() - 1; }
  /// out += sum_j coef_j column_j  (out 3V floats; columns with coef_j = 0 skipped).
  void add_to(const float* coef, float* out) const;
};

/// How the per-frame correction U c is computed (chosen at load from the basis' zeros).
enum class CorrectionKernel {
  automatic,  ///< fused_i16 for an int16 basis, fused_bf16 for a bfloat16 one (unless its rows are
              ///< sparse enough for sparse), else the
              ///< cheapest of dense, support, sparse, support_i16 by bytes read per frame
  dense,      ///< one GEMV over 3V by K
  support,    ///< a GEMV over the rows of the vertices where the basis is non-zero, then a scatter
  sparse,     ///< per basis vector, its non-zero vertex rows (VertexRowColumns, as the rig)
  support_i16,  ///< support's rows as the file's int16 values times per-vector scales, in blocks
                ///< of kI16BlockRows rows (a model with an int16 basis only; half support's bytes)
  fused_i16,    ///< the rig and support_i16's correction in one pass over blocks of
                ///< FusedCorrection::kBlockVertices consecutive vertices, each block's output
                ///< rows written from L1 once (int16 basis only)
  fused_bf16,   ///< fused_i16's pass for a bfloat16 basis (format version 3): a value becomes a
                ///< float by one 16-bit shift, no conversion (bfloat16 basis only)
};

/// fused_i16's correction: the vertices in blocks of kBlockVertices consecutive indices; block b
/// holds the int16 values of its support vertices' rows as one tile of K vectors, padded to R_b
/// rows (a multiple of 8), in the chunked tile layout of the tile product (64-row chunks, each
/// chunk's K vectors one after the other): q_k(row i of block b) = q[q_start[b] + t(k, i)],
/// t = detail::i16_tile_index (src/infer/src/i16_tiles.hpp), row i = 3 j + xyz of the block's
/// j-th support vertex, at vertex first + local[local_start[b] + j].
struct FusedCorrection {
  static constexpr std::uint32_t kBlockVertices = 512;  // 6 kB of output rows: stay in L1
  std::vector<std::uint32_t> q_start{0};      ///< blocks + 1 offsets into q
  std::vector<std::uint32_t> local_start{0};  ///< blocks + 1 offsets into local
  std::vector<std::uint16_t> local;           ///< support vertex - the block's first vertex
  std::vector<std::int16_t> q;                ///< int16 values, or the bfloat16 bit patterns
  bool bf16 = false;                          ///< q holds bfloat16 values (tiles padded to 16 rows)
  std::size_t num_blocks() const { return q_start.size() - 1; }
  std::size_t rows(std::size_t b, std::size_t K) const { return K ? (q_start[b + 1] - q_start[b]) / K : 0; }
  /// From an int16 basis (K by 3V values on their grids, K scales) or a bfloat16 basis (scale
  /// empty: every value's lower 16 bits zero) and its support (ascending).
  void assign(const MatrixXfR& basis, const Eigen::VectorXf& scale, const std::vector<std::uint32_t>& support,
              std::uint32_t V);
};

/// fused_i16's rig: the kept delta rows of each shape regrouped by vertex block; within block b
/// the runs [run_start[b], run_start[b + 1]) in ascending shape order, run r of shape
/// run_shape[r] over the entries [run_first[r], run_first[r + 1]), entry e at vertex
/// (block's first vertex + local[e]) with delta values[3e .. 3e + 2].
struct FusedRig {
  std::vector<std::uint32_t> run_start{0};
  std::vector<std::uint8_t> run_shape;
  std::vector<std::uint32_t> run_first{0};
  std::vector<std::uint16_t> local;
  std::vector<float> values;
  /// From the shape-major kept rows (VertexRowColumns, ascending vertices within each shape).
  void assign(const VertexRowColumns& rig, std::uint32_t V);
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
  /// The kernel is one of the fused passes (fused_i16, fused_bf16).
  bool fused() const { return kernel_ == CorrectionKernel::fused_i16 || kernel_ == CorrectionKernel::fused_bf16; }
  /// Vertices at which some basis vector is non-zero (ascending).
  const std::vector<std::uint32_t>& correction_support() const { return corr_support_; }
  /// Share of the basis' (vector, vertex) rows that are non-zero.
  double correction_density() const { return corr_density_; }
  /// dense: U  3V by K column-major; support: Us  3n by K over correction_support()'s rows.
  const Eigen::MatrixXf& correction_basis() const { return corr_dense_; }
  /// sparse: the K basis vectors' non-zero vertex rows.
  const VertexRowColumns& correction_sparse() const { return corr_sparse_; }
  /// support_i16: the 3n support rows in blocks of kI16BlockRows (the last one padded with
  /// zeros); block b is one tile of K vectors in the chunked layout of fused_i16's tiles:
  ///   q[b * K * kI16BlockRows + t(k, i)] = q_k(row b * kI16BlockRows + i)
  static constexpr std::size_t kI16BlockRows = 384;  // 128 vertices: 1.5 kB of sums stay in L1
  /// automatic picks support_i16 (for an int16 basis) only when the float support rows would
  /// exceed this many bytes (below it they stay in cache and the float GEMV is faster).
  static constexpr double kI16MinFloatBytes = 6.5e6;
  const std::vector<std::int16_t>& correction_i16() const { return corr_i16_; }
  /// fused_i16, fused_bf16: the int16 or bfloat16 rows by vertex block.
  const FusedCorrection& correction_fused() const { return corr_fused_; }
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
  std::vector<std::int16_t> corr_i16_;
  FusedCorrection corr_fused_;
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
  /// The rig keeps the (shape, vertex) delta rows with max(|x|, |y|, |z|) > rig_threshold();
  /// rig_prune_bound_mm() then says the most that costs any vertex for weights in 0..1.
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
  /// out = N0 + mean_corr + sum_s w_s D_s with the per-shape sparse deltas.
  void linear_rig_sparse(const float* weights, float* out) const;
  /// The same rig in fused_i16's vertex-block layout, without the correction (fused_i16 and
  /// fused_bf16 models only, else Error): the rig alone as evaluate() computes it there.
  void linear_rig_blocked(const float* weights, float* out) const;
  /// c = f_theta(w) (K floats, valid until the next call).
  const float* correction_coefficients(const float* weights);
  /// out += U c.
  void add_correction(const float* c, float* out) const;
  /// theta = H([z_id, z_mat]).
  const Eigen::VectorXf& theta() const { return theta_; }
  /// Share of (shape, vertex) delta rows that the rig keeps (non-zero, above the threshold).
  double rig_density() const;

  /// Delta rows with max(|x|, |y|, |z|) <= mm are dropped from the rig at the next
  /// set_identity (kDefaultRigThreshold at construction; 0: keep every non-zero row). Rigs
  /// computed as differences of float32 skins carry rounding noise of ~1e-5 mm on every
  /// vertex, which the default removes. mm must be finite and >= 0 (else Error).
  static constexpr float kDefaultRigThreshold = 1e-5f;
  void set_rig_threshold(float mm);
  float rig_threshold() const { return rig_threshold_; }
  /// The current identity's pruning cost: max over vertices of the summed lengths of its
  /// dropped delta rows (mm), the largest error pruning can cause for weights in 0..1.
  double rig_prune_bound_mm() const { return rig_prune_bound_mm_; }

 private:
  void check_weights(const float* weights, std::size_t n) const;
  void update_theta();
  void add_correction_i16(const float* c, float* out) const;
  void add_correction_fused(const float* c, float* out) const;
  /// One pass over the vertex blocks: out = base + sum_s w_s D_s (weights non-null) + U c
  /// (a non-null: a_k = scale_k c_k for int16, c_k for bfloat16).
  void fused_pass(const float* weights, const float* a, float* out) const;

  std::shared_ptr<const Model> model_;
  // identity
  Eigen::VectorXf base_;                 // 3V: N0 + mean correction
  VertexRowColumns rig_;                 // the 52 deltas' vertex rows above the threshold
  FusedRig rig_fused_;                   // the same rows by vertex block (fused_i16 only)
  float rig_threshold_ = kDefaultRigThreshold;
  double rig_prune_bound_mm_ = 0.0;
  Eigen::VectorXd z_id_;
  // material
  std::vector<double> material_;
  Eigen::VectorXd z_mat_;
  // hypernetwork output and per-frame buffers
  Eigen::VectorXf theta_;
  Eigen::VectorXf layer_a_, layer_b_;
  mutable Eigen::VectorXf support_values_;  // 3n for the support kernel, K for support_i16
  Eigen::VectorXf positions_;
};

}  // namespace softdeca::infer
