// Model (immutable, shared) and Context (per thread): the identity- and material-dependent
// blendshape rig x(w) = N0 + sum_s w_s D_s + mean_corr + U f_theta(w).
#include "softdeca/infer/rig.hpp"

#include "i16_tiles.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace softdeca::infer {

std::string normalise_shape_name(std::string_view name) {
  std::string s;
  for (char c : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::char_traits<char>::length(suffix);
    return s.size() > n && s.compare(s.size() - n, n, suffix) == 0;
  };
  if (ends_with("_l")) s = s.substr(0, s.size() - 2) + "left";
  else if (ends_with("_r")) s = s.substr(0, s.size() - 2) + "right";
  s.erase(std::remove(s.begin(), s.end(), '_'), s.end());
  return s;
}

namespace {

template <typename Vec>
void apply_activation(Activation a, Vec&& x) {
  using Scalar = typename std::decay_t<Vec>::Scalar;
  switch (a) {
    case Activation::identity: break;
    case Activation::relu: x = x.cwiseMax(Scalar(0)); break;
    case Activation::tanh: x = x.array().tanh().matrix(); break;
    // silu(x) = x * sigmoid(x) = x / (1 + e^-x)
    case Activation::silu: x = (x.array() / ((-x.array()).exp() + Scalar(1))).matrix(); break;
  }
}

}  // namespace

// =============================================================================================
// VertexRowColumns

// Keeps the rows with max |d| > drop_at_most; bound = max_v sum_j |d_jv| over the dropped rows.
double VertexRowColumns::assign(const float* data, std::size_t n, std::uint32_t V, float drop_at_most) {
  start.assign(1, 0);
  rows.clear();
  values.clear();
  std::vector<double> dropped;
  if (drop_at_most > 0.0f) dropped.assign(V, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    const float* column = data + j * 3ull * V;
    for (std::uint32_t v = 0; v < V; ++v) {
      const float* d = column + 3ull * v;
      if (std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])}) <= drop_at_most) {
        if (!dropped.empty())
          dropped[v] += std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]);
        continue;
      }
      rows.push_back(v);
      values.insert(values.end(), d, d + 3);
    }
    start.push_back(std::uint32_t(rows.size()));
  }
  return dropped.empty() ? 0.0 : *std::max_element(dropped.begin(), dropped.end());
}

// out_v += coef_j * d_jv over the stored rows of each column j.
void VertexRowColumns::add_to(const float* coef, float* out) const {
  const std::uint32_t* v = rows.data();
  const float* d = values.data();
  for (std::size_t j = 0; j + 1 < start.size(); ++j) {
    const float c = coef[j];
    if (c == 0.0f) continue;
    for (std::uint32_t e = start[j]; e < start[j + 1]; ++e) {
      float* x = out + 3ull * v[e];
      x[0] += c * d[3 * e + 0];
      x[1] += c * d[3 * e + 1];
      x[2] += c * d[3 * e + 2];
    }
  }
}

// =============================================================================================
// Model

std::shared_ptr<const Model> Model::load(const std::string& path, CorrectionKernel kernel) {
  return make(ModelFile::read(path), path, kernel);  // read() has validated it
}

std::shared_ptr<const Model> Model::from_file(ModelFile file, const std::string& source,
                                              CorrectionKernel kernel) {
  file.validate(source);
  return make(std::move(file), source, kernel);
}

std::shared_ptr<const Model> Model::make(ModelFile file, const std::string& source, CorrectionKernel kernel) {
  std::shared_ptr<Model> m(new Model());
  m->file_ = std::move(file);
  m->source_ = source;
  m->precompute(kernel);
  return m;
}

void Model::precompute(CorrectionKernel kernel) {
  for (const auto& n : file_.blendshape_names) shape_keys_.push_back(normalise_shape_name(n));

  // theta layout: per MAIN layer, W (out*in, row-major) then b (out).
  std::size_t at = 0;
  max_width_ = kNumShapes;
  for (const auto& l : file_.main) {
    main_layers_.push_back({l, at, at + std::size_t(l.out) * l.in});
    at += std::size_t(l.out) * l.in + l.out;
    max_width_ = std::max<std::size_t>(max_width_, l.out);
  }

  // The correction U c reads the basis once per frame, so its cost is what it reads (in floats,
  // a scattered row counted twice):
  //   dense    3V*K                 one GEMV
  //   support  3n*K + 2*3n          n = vertices where some basis vector is non-zero
  //   sparse   2*4r                 r = non-zero (vector, vertex) rows, each an index + xyz
  // The mean correction is folded into the context's base positions, so it costs nothing here.
  const MatrixXfR& B = file_.corr_basis;  // K by 3V
  const std::uint32_t V = file_.num_vertices;
  const Eigen::Index K = B.rows();
  std::size_t rows = 0;
  for (std::uint32_t v = 0; v < V; ++v) {
    std::size_t used = 0;
    for (Eigen::Index k = 0; k < K; ++k)
      used += (B.block(k, 3 * Eigen::Index(v), 1, 3).array() != 0.0f).any() ? 1 : 0;
    if (used > 0) corr_support_.push_back(v);
    rows += used;
  }
  corr_density_ = double(rows) / (double(V) * double(K));
  const bool int16_basis = file_.corr_scale.size() > 0, bf16_basis = file_.corr_bfloat16;
  if ((kernel == CorrectionKernel::support_i16 || kernel == CorrectionKernel::fused_i16) && !int16_basis)
    throw Error(source_, "CORR", "encoding", std::string(bf16_basis ? "bfloat16" : "float32") + " (the " +
                (kernel == CorrectionKernel::fused_i16 ? "fused_i16" : "support_i16") + " kernel needs an int16 basis)");
  if (kernel == CorrectionKernel::fused_bf16 && !bf16_basis)
    throw Error(source_, "CORR", "encoding", std::string(int16_basis ? "int16" : "float32") +
                " (the fused_bf16 kernel needs a bfloat16 basis)");
  if (kernel == CorrectionKernel::automatic) {
    // support_i16 reads 2-byte values (half a float each) but converts every one: measured on
    // the 2-core build machine (docs/inference-model-format.md) it beats the float support GEMV
    // only once the float rows outgrow the cache (K = 39: 7.9 MB, 0.32 vs 0.59-0.74 ms; K = 29:
    // 5.9 MB, 0.27 vs 0.23 ms), hence the threshold on the float support bytes.
    const double dense = 3.0 * V * K, support = 3.0 * corr_support_.size() * (K + 2), sparse = 8.0 * rows;
    const bool i16_pays = int16_basis && 4.0 * 3.0 * double(corr_support_.size()) * double(K) > kI16MinFloatBytes;
    const double support_i16 = i16_pays ? 3.0 * corr_support_.size() * (0.5 * K + 2) : dense + support + sparse;
    // fused_i16 (the rig and the int16 correction in one pass over 512-vertex blocks) beat every
    // other kernel's evaluate() on the 840-row models at K = 18, 23 and 39 (docs/inference-model-format.md),
    // so an int16 basis takes it unless its rows are sparse enough for the sparse kernel.
    // A bfloat16 basis takes fused_bf16 likewise (fused_i16's pass with a cheaper conversion).
    kernel = bf16_basis && !(sparse < std::min(dense, support))  ? CorrectionKernel::fused_bf16
             : int16_basis && !(sparse < std::min(dense, support)) ? CorrectionKernel::fused_i16
             : support_i16 < std::min({dense, support, sparse}) ? CorrectionKernel::support_i16
             : sparse < std::min(dense, support)              ? CorrectionKernel::sparse
             : support < dense                                ? CorrectionKernel::support
                                                              : CorrectionKernel::dense;
  }
  kernel_ = kernel;
  if (kernel_ == CorrectionKernel::dense) {
    corr_dense_ = B.transpose();
  } else if (kernel_ == CorrectionKernel::support) {
    corr_dense_.resize(Eigen::Index(3 * corr_support_.size()), K);
    for (std::size_t i = 0; i < corr_support_.size(); ++i)
      corr_dense_.middleRows(Eigen::Index(3 * i), 3) = B.middleCols(3 * Eigen::Index(corr_support_[i]), 3).transpose();
  } else if (kernel_ == CorrectionKernel::fused_i16 || kernel_ == CorrectionKernel::fused_bf16) {
    corr_fused_.assign(B, file_.corr_scale, corr_support_, V);
  } else if (kernel_ == CorrectionKernel::support_i16) {
    // q = b / scale is an integer for every value of an int16 basis (ModelFile::validate).
    const std::size_t n = 3 * corr_support_.size(), R = kI16BlockRows, blocks = (n + R - 1) / R;
    corr_i16_.assign(blocks * std::size_t(K) * R, 0);
    for (std::size_t row = 0; row < n; ++row) {
      const Eigen::Index col = 3 * Eigen::Index(corr_support_[row / 3]) + Eigen::Index(row % 3);
      for (Eigen::Index k = 0; k < K; ++k)
        corr_i16_[(row / R) * std::size_t(K) * R + detail::i16_tile_index(std::size_t(k), row % R, std::size_t(K), R)] =
            static_cast<std::int16_t>(std::nearbyint(B(k, col) / file_.corr_scale[k]));
    }
  } else {
    corr_sparse_.assign(B.data(), std::size_t(K), V);
  }
}

int Model::shape_index(std::string_view name) const {
  const std::string key = normalise_shape_name(name);
  for (std::size_t i = 0; i < shape_keys_.size(); ++i)
    if (shape_keys_[i] == key) return static_cast<int>(i);
  return -1;
}

int Model::material_index(std::string_view name) const {
  for (std::size_t i = 0; i < file_.material_names.size(); ++i)
    if (file_.material_names[i] == name) return static_cast<int>(i);
  return -1;
}

// =============================================================================================
// Context

Context::Context(std::shared_ptr<const Model> model) : model_(std::move(model)) {
  if (!model_) throw Error("Context", "", "model", "null (expected a loaded model)");
  const ModelFile& f = model_->file();
  material_.assign(f.matnorm_offset.data(), f.matnorm_offset.data() + f.matnorm_offset.size());
  z_mat_ = Eigen::VectorXd::Zero(f.d_mat());
  layer_a_.resize(Eigen::Index(model_->max_layer_width()));
  layer_b_.resize(Eigen::Index(model_->max_layer_width()));
  if (model_->correction_kernel() == CorrectionKernel::support) support_values_.resize(model_->correction_basis().rows());
  if (model_->correction_kernel() == CorrectionKernel::support_i16 || model_->fused())
    support_values_.resize(Eigen::Index(model_->num_corrections()));  // the scaled coefficients a_k
  positions_.resize(Eigen::Index(3ull * f.num_vertices));
  set_identity(f.rig_neutral, f.rig_deltas);
}

// z_id,k = ((N0 - mean) . basis_k) / scale_k  (IDPCA); base = N0 + mean_corr; the deltas kept
// as their vertex rows above the threshold only (the template's are 3.5 % non-zero; a mean of
// procedural identities 21.5 %, of which all but 5.3 % below 1e-5 mm: float32 rounding noise).
void Context::set_identity(const float* neutral, std::size_t neutral_size, const float* deltas,
                           std::size_t deltas_size) {
  const ModelFile& f = model_->file();
  const std::size_t n3 = 3ull * f.num_vertices;
  if (!neutral || neutral_size != n3)
    throw Error("set_identity", "", "neutral", "size " + std::to_string(neutral_size) +
                                                   " (expected 3V = " + std::to_string(n3) + " floats)");
  if (!deltas || deltas_size != kNumShapes * n3)
    throw Error("set_identity", "", "deltas", "size " + std::to_string(deltas_size) +
                                                  " (expected 52 * 3V = " + std::to_string(kNumShapes * n3) + " floats)");
  for (std::size_t i = 0; i < n3; ++i)
    if (!std::isfinite(neutral[i]))
      throw Error("set_identity", "", "neutral[" + std::to_string(i) + "]", "not finite (expected a number in mm)");
  for (std::size_t i = 0; i < kNumShapes * n3; ++i)
    if (!std::isfinite(deltas[i]))
      throw Error("set_identity", "", "deltas[" + std::to_string(i) + "]", "not finite (expected a number in mm)");

  const Eigen::Map<const Eigen::VectorXf> N0(neutral, Eigen::Index(n3));
  base_ = N0 + f.corr_mean;
  z_id_ = (f.idpca_basis.cast<double>() * (N0 - f.idpca_mean).cast<double>()).cwiseQuotient(
      f.idpca_scale.cast<double>());

  rig_prune_bound_mm_ = rig_.assign(deltas, kNumShapes, f.num_vertices, rig_threshold_);
  if (model_->fused()) rig_fused_.assign(rig_, f.num_vertices);
  update_theta();
}

void Context::set_identity(const Eigen::VectorXf& neutral, const MatrixXfR& deltas) {
  set_identity(neutral.data(), std::size_t(neutral.size()), deltas.data(), std::size_t(deltas.size()));
}

void Context::set_identity(const IdentityFile& identity) { set_identity(identity.neutral, identity.deltas); }

void Context::set_identity_file(const std::string& path) {
  const IdentityFile id = IdentityFile::read(path);
  if (std::uint64_t(id.neutral.size()) != 3ull * model_->num_vertices())
    throw Error(path, "", "V", std::to_string(id.neutral.size() / 3) + " vertices (expected the model's V = " +
                                   std::to_string(model_->num_vertices()) + ")");
  set_identity(id);
}

// z_mat,j = (p_j - offset_j) / scale_j  (MATNORM)
void Context::set_material(const double* params, std::size_t n) {
  const ModelFile& f = model_->file();
  if (!params || n != f.d_mat())
    throw Error("set_material", "", "params", std::to_string(n) + " values (expected D_mat = " +
                                                  std::to_string(f.d_mat()) + ")");
  for (std::size_t j = 0; j < n; ++j)
    if (!std::isfinite(params[j]))
      throw Error("set_material", "", f.material_names[j], "not finite (expected a number)");
  material_.assign(params, params + n);
  z_mat_ = (Eigen::Map<const Eigen::VectorXd>(params, Eigen::Index(n)) - f.matnorm_offset)
               .cwiseQuotient(f.matnorm_scale);
  update_theta();
}

void Context::set_material(const std::vector<std::pair<std::string, double>>& named) {
  const ModelFile& f = model_->file();
  std::vector<double> p(f.matnorm_offset.data(), f.matnorm_offset.data() + f.matnorm_offset.size());
  std::vector<bool> seen(p.size(), false);
  for (const auto& [name, value] : named) {
    const int j = model_->material_index(name);
    if (j < 0) {
      std::string list;
      for (const auto& n : f.material_names) list += (list.empty() ? "" : ", ") + n;
      throw Error("set_material", "", name, "unknown material parameter (expected one of: " + list + ")");
    }
    if (seen[std::size_t(j)]) throw Error("set_material", "", name, "given twice (expected once)");
    seen[std::size_t(j)] = true;
    p[std::size_t(j)] = value;
  }
  set_material(p.data(), p.size());
}

// theta = H([z_id, z_mat]): h_{l+1} = act_l(W_l h_l + b_l), in double, once per identity or
// material change.
void Context::update_theta() {
  const ModelFile& f = model_->file();
  Eigen::VectorXd h(z_id_.size() + z_mat_.size());
  h << z_id_, z_mat_;
  for (const auto& l : f.hyper) {
    Eigen::VectorXd y = l.W.cast<double>() * h + l.b.cast<double>();
    apply_activation(l.activation, y);
    h = std::move(y);
  }
  theta_ = h.cast<float>();
}

void Context::check_weights(const float* weights, std::size_t n) const {
  if (!weights || n != kNumShapes)
    throw Error("evaluate", "", "weights", std::to_string(n) + " values (expected 52, one per ARKit shape)");
  for (std::size_t s = 0; s < n; ++s) {
    const float w = weights[s];
    if (!std::isfinite(w) || w < -1e-6f || w > 1.0f + 1e-6f)
      throw Error("evaluate", "", "weights[" + std::to_string(s) + "] (" + model_->blendshape_names()[s] + ")",
                  "value " + std::to_string(w) + " (expected a finite number in 0..1)");
  }
}

const float* Context::evaluate(const float* weights, std::size_t n) {
  evaluate(weights, n, positions_.data());
  return positions_.data();
}

// x = N0 + mean_corr + sum_s w_s D_s + U c,  c = f_theta(w)
void Context::evaluate(const float* weights, std::size_t n, float* out_positions) {
  check_weights(weights, n);
  if (!out_positions) throw Error("evaluate", "", "out_positions", "null (expected 3V floats)");
  const float* c = correction_coefficients(weights);
  if (model_->fused()) {  // a_k = scale_k c_k for int16, c_k for bfloat16
    const float* scale = model_->file().corr_scale.data();
    const bool bf16 = model_->correction_kernel() == CorrectionKernel::fused_bf16;
    for (Eigen::Index k = 0; k < support_values_.size(); ++k) support_values_[k] = bf16 ? c[k] : scale[k] * c[k];
    fused_pass(weights, support_values_.data(), out_positions);
    return;
  }
  linear_rig_sparse(weights, out_positions);
  add_correction(c, out_positions);
}

void Context::linear_rig_sparse(const float* weights, float* out) const {
  std::copy(base_.data(), base_.data() + base_.size(), out);
  rig_.add_to(weights, out);
}

// c = f_theta(w): the small per-frame network, its W and b read in place from theta.
const float* Context::correction_coefficients(const float* weights) {
  layer_a_.head(kNumShapes) = Eigen::Map<const Eigen::VectorXf>(weights, kNumShapes);
  Eigen::VectorXf* in = &layer_a_;
  Eigen::VectorXf* out = &layer_b_;
  for (const auto& l : model_->main_layers()) {
    const Eigen::Map<const MatrixXfR> W(theta_.data() + l.w_offset, l.shape.out, l.shape.in);
    const Eigen::Map<const Eigen::VectorXf> b(theta_.data() + l.b_offset, l.shape.out);
    out->head(l.shape.out).noalias() = W * in->head(l.shape.in);
    out->head(l.shape.out) += b;
    apply_activation(l.shape.activation, out->head(l.shape.out));
    std::swap(in, out);
  }
  return in->data();
}

// out += U c with the model's kernel.
void Context::add_correction(const float* c, float* out) const {
  const Eigen::Map<const Eigen::VectorXf> cv(c, Eigen::Index(model_->num_corrections()));
  const Eigen::Index n3 = 3 * Eigen::Index(model_->num_vertices());
  switch (model_->correction_kernel()) {
    case CorrectionKernel::sparse:
      model_->correction_sparse().add_to(c, out);
      return;
    case CorrectionKernel::support: {
      support_values_.noalias() = model_->correction_basis() * cv;
      const auto& support = model_->correction_support();
      for (std::size_t i = 0; i < support.size(); ++i) {
        float* x = out + 3ull * support[i];
        x[0] += support_values_[Eigen::Index(3 * i)];
        x[1] += support_values_[Eigen::Index(3 * i + 1)];
        x[2] += support_values_[Eigen::Index(3 * i + 2)];
      }
      return;
    }
    case CorrectionKernel::support_i16:
      add_correction_i16(c, out);
      return;
    case CorrectionKernel::fused_i16:
    case CorrectionKernel::fused_bf16:
      add_correction_fused(c, out);
      return;
    default:
      Eigen::Map<Eigen::VectorXf>(out, n3).noalias() += model_->correction_basis() * cv;
  }
}

void Context::set_rig_threshold(float mm) {
  if (!std::isfinite(mm) || mm < 0.0f)
    throw Error("set_rig_threshold", "", "mm", std::to_string(mm) + " (expected a finite number >= 0)");
  rig_threshold_ = mm;
}

// int16 support kernel: with a_k = scale_k c_k, each block of R support rows gets
//   y_i = sum_k a_k q_k(i)   (detail::i16_tile_sums: q read once in storage order)
// and is scattered onto its vertices: out_{3 support[r / 3] + r % 3} += y_r.
void Context::add_correction_i16(const float* c, float* out) const {
  const std::size_t K = model_->num_corrections(), R = Model::kI16BlockRows;
  const auto& support = model_->correction_support();
  const std::size_t n = 3 * support.size();
  const float* scale = model_->file().corr_scale.data();
  float* a = support_values_.data();
  for (std::size_t k = 0; k < K; ++k) a[k] = scale[k] * c[k];
  float y[Model::kI16BlockRows];
  const std::int16_t* q = model_->correction_i16().data();
  for (std::size_t first = 0; first < n; first += R, q += K * R) {
    detail::i16_tile_sums(q, a, K, R, y);
    const std::size_t rows = std::min(R, n - first);
    for (std::size_t i = 0; i < rows; ++i) out[3ull * support[(first + i) / 3] + (first + i) % 3] += y[i];
  }
}

double Context::rig_density() const {
  return double(rig_.rows.size()) / (double(kNumShapes) * model_->num_vertices());
}

}  // namespace softdeca::infer
