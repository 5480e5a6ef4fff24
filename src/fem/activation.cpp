#include "fem/activation.hpp"

#include <petscksp.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>
#include <unistd.h>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "core/hash.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "fem/jaw.hpp"
#include "fem/petsc_util.hpp"

namespace softdeca::fem {

// ---- symmetric log / exp ------------------------------------------------------------------

namespace {
Vec6 pack_sym(const Eigen::Matrix3d& M) {
  Vec6 v;
  v << M(0, 0), M(1, 1), M(2, 2), M(0, 1), M(1, 2), M(0, 2);
  return v;
}
Eigen::Matrix3d unpack_sym(const Vec6& v) {
  Eigen::Matrix3d M;
  M << v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2];
  return M;
}
}  // namespace

// log S = Q diag(log lambda) Q^T for S = Q diag(lambda) Q^T.
Vec6 sym_log(const Eigen::Matrix3d& S) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d l = es.eigenvalues().array().log();
  return pack_sym(es.eigenvectors() * l.asDiagonal() * es.eigenvectors().transpose());
}

Eigen::Matrix3d sym_exp(const Vec6& L) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(unpack_sym(L));
  return sym_exp_of_eigen(es.eigenvectors(), es.eigenvalues());
}

// exp L = Q diag(exp lambda) Q^T for L = Q diag(lambda) Q^T.
Eigen::Matrix3d sym_exp_of_eigen(const Eigen::Matrix3d& Q, const Eigen::Vector3d& lambda) {
  const Eigen::Vector3d e = lambda.array().exp();
  return Q * e.asDiagonal() * Q.transpose();
}

// S = sqrt(F^T F) = Q diag(sqrt(sigma)) Q^T with F^T F = Q diag(sigma) Q^T.
Eigen::Matrix3d polar_stretch(const Eigen::Matrix3d& F, double lo, double hi, bool* clamped) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(F.transpose() * F);
  Eigen::Vector3d s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Vector3d c = s.cwiseMax(lo).cwiseMin(hi);
  if (clamped) *clamped = (c - s).cwiseAbs().maxCoeff() > 0.0;
  return es.eigenvectors() * c.asDiagonal() * es.eigenvectors().transpose();
}

Eigen::Matrix3d ActivationData::blend(Eigen::Index m, const std::array<double, 52>& w) const {
  Vec6 L = Vec6::Zero();
  for (std::size_t i = 0; i < log_stretch.size(); ++i)
    if (w[i] != 0.0) L += w[i] * log_stretch[i].row(m).transpose();
  if (L.isZero(0.0)) return Eigen::Matrix3d::Identity();
  return sym_exp(L);
}

RowMatX3d ActivationData::blend_extensions(const std::array<double, 52>& w) const {
  if (!node_extension || node_extension->size() != 52) throw std::logic_error("activation data without node extensions");
  RowMatX3d u = RowMatX3d::Zero((*node_extension)[0].rows(), 3);
  for (std::size_t i = 0; i < 52; ++i)
    if (w[i] != 0.0) u += w[i] * (*node_extension)[i];
  return u;
}

Json ActivationData::to_json() const {
  Json j;
  j["targeted_tets"] = targeted_tets.size();
  j["model_hash"] = model_hash;
  j["from_cache"] = from_cache;
  j["seconds"] = seconds;
  j["inverted_tets"] = inverted_tets;
  j["clamped_stretches"] = clamped_stretches;
  j["filled_pairs"] = filled_pairs;
  j["max_log_stretch"] = max_log_stretch;
  return j;
}

// ---- harmonic extension -------------------------------------------------------------------

namespace {

/// Gradients of the four P1 basis functions of tet (X0..X3) as rows of a 4 by 3 matrix, and V.
Eigen::Matrix<double, 4, 3> basis_gradients(const RowMatX3d& X, const Eigen::RowVector4i& t,
                                            double* volume) {
  Eigen::Matrix3d Dm;
  for (int a = 0; a < 3; ++a) Dm.col(a) = (X.row(t[a + 1]) - X.row(t[0])).transpose();
  *volume = std::abs(Dm.determinant()) / 6.0;
  const Eigen::Matrix3d Dinv = Dm.inverse();
  Eigen::Matrix<double, 4, 3> G;
  G.bottomRows<3>() = Dinv;  // grad phi_a = row a-1 of Dm^-1 (a = 1..3)
  G.row(0) = -Dinv.colwise().sum();
  return G;
}

/// PETSc SeqAIJ copy of an Eigen row-major sparse matrix.
MatHandle to_petsc(const Eigen::SparseMatrix<double, Eigen::RowMajor>& A) {
  const PetscInt n = static_cast<PetscInt>(A.rows());
  std::vector<PetscInt> nnz(n);
  for (PetscInt r = 0; r < n; ++r) nnz[r] = static_cast<PetscInt>(A.outerIndexPtr()[r + 1] - A.outerIndexPtr()[r]);
  MatHandle M;
  SOFTDECA_PETSC(MatCreateSeqAIJ(PETSC_COMM_SELF, n, n, 0, nnz.data(), M.out()));
  for (PetscInt r = 0; r < n; ++r) {
    const int b = A.outerIndexPtr()[r], e = A.outerIndexPtr()[r + 1];
    std::vector<PetscInt> cols(A.innerIndexPtr() + b, A.innerIndexPtr() + e);
    SOFTDECA_PETSC(MatSetValues(M, 1, &r, e - b, cols.data(), A.valuePtr() + b, INSERT_VALUES));
  }
  SOFTDECA_PETSC(MatAssemblyBegin(M, MAT_FINAL_ASSEMBLY));
  SOFTDECA_PETSC(MatAssemblyEnd(M, MAT_FINAL_ASSEMBLY));
  SOFTDECA_PETSC(MatSetOption(M, MAT_SPD, PETSC_TRUE));
  return M;
}

}  // namespace

std::vector<RowMatX3d> extend_skin_displacements(const lhm::HeadModel& model,
                                                 const std::vector<RowMatX3d>& skin_disp,
                                                 const std::vector<RowMatX3d>& skull_disp,
                                                 const ActivationOptions& options,
                                                 const SkullConstraints* skull) {
  ensure_petsc_initialized();
  const Eigen::VectorXi& node_class = skull ? skull->node_class : model.tets.node_class;
  const RowMatX3d& X = model.tets.mesh.V;
  const RowMatX4i& T = model.tets.mesh.T;
  const int N = static_cast<int>(X.rows());
  const int S = static_cast<int>(model.embedding.tet.size());
  if (model.skin.V.rows() != S)
    throw InputError("model", "embedding", "skin and embedding sizes differ");
  if (options.skin_weight <= 0.0) throw InputError("activation", "skin_weight", "must be > 0");

  // Q = L + alpha B^T B (scalar, N by N).
  using Trip = Eigen::Triplet<double>;
  std::vector<Trip> lap, bb;
  lap.reserve(T.rows() * 16);
  bb.reserve(static_cast<std::size_t>(S) * 16);
  for (Eigen::Index e = 0; e < T.rows(); ++e) {
    double V = 0.0;
    const Eigen::RowVector4i t = T.row(e);
    const Eigen::Matrix<double, 4, 3> G = basis_gradients(X, t, &V);
    const Eigen::Matrix4d Ke = V * G * G.transpose();
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) lap.emplace_back(t[a], t[b], Ke(a, b));
  }
  for (int s = 0; s < S; ++s) {
    const Eigen::RowVector4i t = T.row(model.embedding.tet[s]);
    const Eigen::RowVector4d b = model.embedding.bary.row(s);
    for (int a = 0; a < 4; ++a)
      for (int c = 0; c < 4; ++c) bb.emplace_back(t[a], t[c], b[a] * b[c]);
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> L(N, N), BtB(N, N);
  L.setFromTriplets(lap.begin(), lap.end());
  BtB.setFromTriplets(bb.begin(), bb.end());
  const double alpha = options.skin_weight * L.diagonal().sum() / std::max(BtB.diagonal().sum(), 1e-300);
  const Eigen::SparseMatrix<double, Eigen::RowMajor> Q = L + alpha * BtB;

  // Free / prescribed split.
  std::vector<int> free_index(N, -1), free_nodes;
  for (int i = 0; i < N; ++i)
    if (node_class[i] == lhm::kFreeNode) {
      free_index[i] = static_cast<int>(free_nodes.size());
      free_nodes.push_back(i);
    }
  const int nf = static_cast<int>(free_nodes.size());
  std::vector<Trip> qff;
  for (int r = 0; r < N; ++r) {
    if (free_index[r] < 0) continue;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Q, r); it; ++it)
      if (free_index[it.col()] >= 0) qff.emplace_back(free_index[r], free_index[it.col()], it.value());
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> Qff(nf, nf);
  Qff.setFromTriplets(qff.begin(), qff.end());

  const MatHandle A = to_petsc(Qff);
  KSPHandle ksp;
  SOFTDECA_PETSC(KSPCreate(PETSC_COMM_SELF, ksp.out()));
  SOFTDECA_PETSC(KSPSetOptionsPrefix(ksp, "activation_"));
  SOFTDECA_PETSC(KSPSetOperators(ksp, A, A));
  SOFTDECA_PETSC(KSPSetType(ksp, KSPPREONLY));
  PC pc;
  SOFTDECA_PETSC(KSPGetPC(ksp, &pc));
  SOFTDECA_PETSC(PCSetType(pc, PCCHOLESKY));
  SOFTDECA_PETSC(KSPSetFromOptions(ksp));
  SOFTDECA_PETSC(KSPSetUp(ksp));
  VecHandle rhs, sol;
  SOFTDECA_PETSC(MatCreateVecs(A, sol.out(), rhs.out()));

  std::vector<RowMatX3d> out(skin_disp.size());
  for (std::size_t k = 0; k < skin_disp.size(); ++k) {
    // rhs = alpha B^T d - Q_{f,D} u_D  (per axis)
    RowMatX3d full_rhs = RowMatX3d::Zero(N, 3);
    for (int s = 0; s < S; ++s) {
      const Eigen::RowVector4i t = T.row(model.embedding.tet[s]);
      for (int a = 0; a < 4; ++a)
        full_rhs.row(t[a]) += alpha * model.embedding.bary(s, a) * skin_disp[k].row(s);
    }
    RowMatX3d uD = RowMatX3d::Zero(N, 3);
    for (int i = 0; i < N; ++i)
      if (free_index[i] < 0) uD.row(i) = skull_disp[k].row(i);
    full_rhs -= Q * uD;
    out[k] = uD;
    for (int c = 0; c < 3; ++c) {
      PetscScalar* r;
      SOFTDECA_PETSC(VecGetArray(rhs, &r));
      for (int f = 0; f < nf; ++f) r[f] = full_rhs(free_nodes[f], c);
      SOFTDECA_PETSC(VecRestoreArray(rhs, &r));
      SOFTDECA_PETSC(KSPSolve(ksp, rhs, sol));
      KSPConvergedReason reason;
      SOFTDECA_PETSC(KSPGetConvergedReason(ksp, &reason));
      if (reason < 0) throw NumericalError("activation: volumetric extension solve failed (KSP reason " +
                                           std::to_string(static_cast<int>(reason)) + ")");
      const PetscScalar* x;
      SOFTDECA_PETSC(VecGetArrayRead(sol, &x));
      for (int f = 0; f < nf; ++f) out[k](free_nodes[f], c) = x[f];
      SOFTDECA_PETSC(VecRestoreArrayRead(sol, &x));
    }
  }
  return out;
}

// ---- per-tet stretches --------------------------------------------------------------------

/// Face neighbours of every tet (up to 4 tet indices; -1 where the face is on the boundary).
std::vector<std::array<int, 4>> tet_face_neighbours(const RowMatX4i& T) {
  struct Face {
    std::array<int, 3> v;
    int tet;
  };
  std::vector<Face> faces;
  faces.reserve(static_cast<std::size_t>(T.rows()) * 4);
  for (Eigen::Index e = 0; e < T.rows(); ++e)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> v{T(e, (k + 1) % 4), T(e, (k + 2) % 4), T(e, (k + 3) % 4)};
      std::sort(v.begin(), v.end());
      faces.push_back({v, static_cast<int>(e)});
    }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.v < b.v; });
  std::vector<std::array<int, 4>> nb(static_cast<std::size_t>(T.rows()), {-1, -1, -1, -1});
  auto add = [&nb](int e, int other) {
    for (int& slot : nb[static_cast<std::size_t>(e)])
      if (slot < 0) {
        slot = other;
        return;
      }
  };
  for (std::size_t f = 0; f + 1 < faces.size(); ++f)
    if (faces[f].v == faces[f + 1].v) {
      add(faces[f].tet, faces[f + 1].tet);
      add(faces[f + 1].tet, faces[f].tet);
      ++f;
    }
  return nb;
}

/// Fills the rows of L whose `known` flag is 0 from their face neighbours, front by front:
/// each round, an unknown tet with known neighbours takes the mean of their log-stretches (a
/// log-Euclidean mean: its eigenvalues stay inside the neighbours' range), then counts as known.
/// Tets no known tet can reach keep their row. Returns the number of rows filled.
int fill_from_neighbours(RowMatX6d& L, std::vector<char> known, const std::vector<std::array<int, 4>>& nb) {
  int filled = 0;
  std::vector<int> front;
  for (;;) {
    front.clear();
    for (std::size_t e = 0; e < known.size(); ++e) {
      if (known[e]) continue;
      Vec6 sum = Vec6::Zero();
      int count = 0;
      for (int n : nb[e])
        if (n >= 0 && known[static_cast<std::size_t>(n)]) {
          sum += L.row(n).transpose();
          ++count;
        }
      if (count == 0) continue;
      L.row(static_cast<Eigen::Index>(e)) = (sum / count).transpose();
      front.push_back(static_cast<int>(e));
    }
    if (front.empty()) return filled;
    for (int e : front) known[static_cast<std::size_t>(e)] = 1;
    filled += static_cast<int>(front.size());
  }
}

namespace {

/// find_node_extensions' table: model hash -> the extensions some live ActivationData holds.
struct ExtensionRegistry {
  std::mutex mutex;
  std::map<std::string, std::weak_ptr<const NodeExtensions>> by_hash;
};
ExtensionRegistry& extension_registry() {
  static ExtensionRegistry r;
  return r;
}
void register_node_extensions(const ActivationData& d) {
  if (!d.node_extension) return;
  ExtensionRegistry& r = extension_registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  r.by_hash[d.model_hash] = d.node_extension;
}

}  // namespace

std::shared_ptr<const NodeExtensions> find_node_extensions(const std::string& model_hash) {
  ExtensionRegistry& r = extension_registry();
  const std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.by_hash.find(model_hash);
  return it == r.by_hash.end() ? nullptr : it->second.lock();
}

ActivationData compute_activation(const lhm::HeadModel& model, const ActivationOptions& options,
                                  const SkullConstraints* skull_in) {
  Timer timer;
  const SkullConstraints skull = skull_in ? *skull_in : build_skull_constraints(model);
  const auto& bs = model.blendshapes;
  if (bs.deltas.size() != 52)
    throw InputError("model", "blendshapes", "expected 52 blendshape deltas, found " +
                                                 std::to_string(bs.deltas.size()));
  if (!(options.min_stretch > 0.0 && options.min_stretch < 1.0 && options.max_stretch > 1.0))
    throw InputError("activation", "min_stretch", "expected 0 < min_stretch < 1 < max_stretch");
  const RowMatX3d& X = model.tets.mesh.V;
  const int N = static_cast<int>(X.rows());

  // Skull-wrap motion per shape: zero, except the jaw nodes for the four jaw shapes.
  std::vector<RowMatX3d> skull_disp(52, RowMatX3d::Zero(N, 3));
  for (int i : {kJawOpenIndex, kJawLeftIndex, kJawRightIndex, kJawForwardIndex}) {
    std::array<double, 52> w{};
    w[i] = 1.0;
    skull_disp[i] = skull_displacements(model, skull, w);
  }
  // The jaw shapes take their own skin weight (jaw_skin_weight): one more factorisation.
  const std::array<int, 4> jaw_shapes{kJawOpenIndex, kJawLeftIndex, kJawRightIndex, kJawForwardIndex};
  auto is_jaw = [&](int i) { return std::find(jaw_shapes.begin(), jaw_shapes.end(), i) != jaw_shapes.end(); };
  std::vector<RowMatX3d> u(52);
  if (options.jaw_skin_weight == options.skin_weight) {
    u = extend_skin_displacements(model, bs.deltas, skull_disp, options, &skull);
  } else {
    std::vector<RowMatX3d> skin_j, skull_j, skin_o, skull_o;
    for (int i = 0; i < 52; ++i) {
      (is_jaw(i) ? skin_j : skin_o).push_back(bs.deltas[static_cast<std::size_t>(i)]);
      (is_jaw(i) ? skull_j : skull_o).push_back(skull_disp[static_cast<std::size_t>(i)]);
    }
    ActivationOptions jaw_options = options;
    jaw_options.skin_weight = options.jaw_skin_weight;
    std::vector<RowMatX3d> uj = extend_skin_displacements(model, skin_j, skull_j, jaw_options, &skull);
    std::vector<RowMatX3d> uo = extend_skin_displacements(model, skin_o, skull_o, options, &skull);
    std::size_t kj = 0, ko = 0;
    for (int i = 0; i < 52; ++i) u[static_cast<std::size_t>(i)] = std::move(is_jaw(i) ? uj[kj++] : uo[ko++]);
  }

  // Every soft-tissue tet gets a target (see activation.hpp); the muscles effect decides how
  // strongly each region follows it.
  ActivationData data;
  data.targeted_tets = Eigen::VectorXi::LinSpaced(model.tets.mesh.T.rows(), 0, static_cast<int>(model.tets.mesh.T.rows()) - 1);
  const Eigen::Index M = data.targeted_tets.size();
  data.log_stretch.assign(52, RowMatX6d::Zero(M, 6));
  const RowMatX4i& T = model.tets.mesh.T;
  // valid[i][m]: the extension of shape i is not inverted in tet m.
  std::vector<std::vector<char>> valid(52, std::vector<char>(static_cast<std::size_t>(M), 1));
  for (Eigen::Index m = 0; m < M; ++m) {
    const Eigen::RowVector4i t = T.row(data.targeted_tets[m]);
    Eigen::Matrix3d Dm;
    for (int a = 0; a < 3; ++a) Dm.col(a) = (X.row(t[a + 1]) - X.row(t[0])).transpose();
    const Eigen::Matrix3d Dm_inv = Dm.inverse();
    for (int i = 0; i < 52; ++i) {
      Eigen::Matrix3d Ds = Dm;
      for (int a = 0; a < 3; ++a) Ds.col(a) += (u[i].row(t[a + 1]) - u[i].row(t[0])).transpose();
      const Eigen::Matrix3d F = Ds * Dm_inv;
      // An inverted extension (det F <= 0: the skin constraint could not be met smoothly) is no
      // shape to target: filled from the neighbours below.
      if (!(F.determinant() > 0.0)) {
        ++data.inverted_tets;
        valid[i][static_cast<std::size_t>(m)] = 0;
        continue;
      }
      bool clamped = false;
      const Eigen::Matrix3d S = polar_stretch(F, options.min_stretch, options.max_stretch, &clamped);
      // Principal stretches beyond the tissue-plausible [min, max] (thin tissue under a large
      // skin motion, at the mouth corners) are clamped to the range: the tet still pulls the
      // right way. (Setting such pairs to the rest shape, activation v4, cost a third of the
      // smile on the template.)
      if (clamped) ++data.clamped_stretches;
      data.log_stretch[i].row(m) = sym_log(S).transpose();
    }
  }
  // Inverted pairs take their neighbours' log-stretch (the rest shape, v5, left a stiff hole
  // in a stretched region that the solve then inverted).
  const std::vector<std::array<int, 4>> nb = tet_face_neighbours(T);
  for (int i = 0; i < 52; ++i) data.filled_pairs += fill_from_neighbours(data.log_stretch[i], valid[i], nb);
  for (int i = 0; i < 52; ++i)
    for (Eigen::Index m = 0; m < M; ++m) {
      const Vec6 L = data.log_stretch[i].row(m).transpose();
      data.max_log_stretch = std::max(data.max_log_stretch, std::sqrt(L.head<3>().squaredNorm() + 2.0 * L.tail<3>().squaredNorm()));
    }
  data.model_hash = activation_model_hash(model, skull);
  data.node_extension = std::make_shared<const NodeExtensions>(std::move(u));
  register_node_extensions(data);
  data.seconds = timer.seconds();
  return data;
}

// ---- cache --------------------------------------------------------------------------------

namespace {
std::filesystem::path& cache_file_setting() {
  static std::filesystem::path p;
  return p;
}
}  // namespace

namespace {
double weight_option(const char* name, double value) {
  ensure_petsc_initialized();
  PetscReal w = value;
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, name, &w, &set));
  if (set && !(w > 0.0)) throw InputError("PETSc options", name, "must be > 0, got " + std::to_string(w));
  return set ? static_cast<double>(w) : value;
}
}  // namespace

ActivationOptions activation_options_from_petsc(const ActivationOptions& options) {
  ActivationOptions o = options;
  o.skin_weight = weight_option("-softdeca_activation_skin_weight", options.skin_weight);
  o.jaw_skin_weight = weight_option("-softdeca_activation_jaw_skin_weight", options.jaw_skin_weight);
  return o;
}

std::string activation_model_hash(const lhm::HeadModel& model, const SkullConstraints& skull) {
  Fnv1a64 f;
  const int versions[2] = {lhm::kTemplateVersion, kActivationVersion};
  f.bytes(versions, sizeof versions);
  // A cache of other skin weights is stale (the defaults stay out of the key).
  const ActivationOptions defaults, o = activation_options_from_petsc(defaults);
  if (o.skin_weight != defaults.skin_weight || o.jaw_skin_weight != defaults.jaw_skin_weight) {
    const double w[2] = {o.skin_weight, o.jaw_skin_weight};
    f.bytes(w, sizeof w);
  }
  f.eigen(model.tets.mesh.V);
  f.eigen(model.tets.mesh.T);
  f.eigen(model.tets.node_class);
  f.eigen(model.tets.muscle);
  f.eigen(model.tets.region);
  f.eigen(skull.node_class);
  f.eigen(skull.jaw_fraction);
  f.eigen(model.embedding.tet);
  f.eigen(model.embedding.bary);
  for (const auto& d : model.blendshapes.deltas) f.eigen(d);
  f.eigen(model.jaw_pivot);
  f.eigen(model.jaw_axis);
  return f.hex();
}

void save_activation(const ActivationData& data, const std::filesystem::path& file) {
  const std::filesystem::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    h5::Handle f = h5::create_file(tmp.string());
    h5::write_attr(f, "model_hash", data.model_hash);
    h5::write_attr(f, "activation_version", static_cast<long long>(kActivationVersion));
    h5::write_attr(f, "template_version", static_cast<long long>(lhm::kTemplateVersion));
    h5::write_attr(f, "seconds", data.seconds);
    h5::write_attr(f, "inverted_tets", static_cast<long long>(data.inverted_tets));
    h5::write_attr(f, "clamped_stretches", static_cast<long long>(data.clamped_stretches));
    h5::write_attr(f, "filled_pairs", static_cast<long long>(data.filled_pairs));
    h5::write_attr(f, "max_log_stretch", data.max_log_stretch);
    const Eigen::Index M = data.targeted_tets.size();
    h5::write_matrix(f, "targeted_tets", data.targeted_tets.data(), static_cast<hsize_t>(M), 1);
    // log_stretch: [52 * M, 6], shape-major (rows i*M .. i*M+M-1 are blendshape i).
    RowMatX6d all(52 * M, 6);
    for (int i = 0; i < 52; ++i) all.middleRows(i * M, M) = data.log_stretch[i];
    h5::write_matrix(f, "log_stretch", all.data(), static_cast<hsize_t>(all.rows()), 6);
    // node_extension: [52 * N, 3], shape-major like log_stretch.
    if (!data.node_extension || data.node_extension->size() != 52)
      throw std::logic_error("save_activation: activation data without node extensions");
    const NodeExtensions& u = *data.node_extension;
    const Eigen::Index N = u[0].rows();
    RowMatX3d nodes(52 * N, 3);
    for (int i = 0; i < 52; ++i) nodes.middleRows(i * N, N) = u[i];
    h5::write_matrix(f, "node_extension", nodes.data(), static_cast<hsize_t>(nodes.rows()), 3);
  }
  std::filesystem::rename(tmp, file);
}

std::optional<ActivationData> load_activation(const std::filesystem::path& file, const std::string& hash) {
  if (!std::filesystem::exists(file)) return std::nullopt;
  try {
    h5::Handle f = h5::open_file(file.string(), false);
    const std::string fs = file.string();
    if (h5::read_attr_string(f, "model_hash", fs) != hash) return std::nullopt;
    if (h5::read_attr_int(f, "activation_version", fs) != kActivationVersion) return std::nullopt;
    ActivationData d;
    d.model_hash = hash;
    d.from_cache = true;
    d.inverted_tets = static_cast<int>(h5::read_attr_int(f, "inverted_tets", fs));
    d.clamped_stretches = static_cast<int>(h5::read_attr_int(f, "clamped_stretches", fs));
    d.filled_pairs = static_cast<int>(h5::read_attr_int(f, "filled_pairs", fs));
    d.max_log_stretch = h5::read_attr_double(f, "max_log_stretch", fs);
    const auto mt = h5::read_matrix_i(f, "targeted_tets", fs);
    d.targeted_tets = Eigen::Map<const Eigen::VectorXi>(mt.data(), mt.size());
    const auto all = h5::read_matrix_d(f, "log_stretch", fs);
    const Eigen::Index M = d.targeted_tets.size();
    if (all.rows() != 52 * M || all.cols() != 6) return std::nullopt;
    d.log_stretch.resize(52);
    for (int i = 0; i < 52; ++i) d.log_stretch[i] = all.middleRows(i * M, M);
    const auto nodes = h5::read_matrix_d(f, "node_extension", fs);
    if (nodes.rows() % 52 != 0 || nodes.cols() != 3) return std::nullopt;
    const Eigen::Index N = nodes.rows() / 52;
    NodeExtensions u(52);
    for (int i = 0; i < 52; ++i) u[i] = nodes.middleRows(i * N, N);
    d.node_extension = std::make_shared<const NodeExtensions>(std::move(u));
    register_node_extensions(d);
    return d;
  } catch (const std::exception& e) {
    log::warn("activation cache %s unreadable (%s): recomputing", file.c_str(), e.what());
    return std::nullopt;
  }
}

ActivationData load_or_compute_activation(const lhm::HeadModel& model,
                                          const std::filesystem::path& cache_file,
                                          const ActivationOptions& options,
                                          const SkullConstraints* skull_in) {
  const SkullConstraints skull = skull_in ? *skull_in : build_skull_constraints(model);
  if (!cache_file.empty()) {
    if (auto cached = load_activation(cache_file, activation_model_hash(model, skull))) {
      log::info("activation: loaded %s", cache_file.c_str());
      return *cached;
    }
  }
  ActivationData d = compute_activation(model, activation_options_from_petsc(options), &skull);
  log::info("activation: %d targeted tets x 52 shapes in %.2f s", static_cast<int>(d.targeted_tets.size()),
            d.seconds);
  if (!cache_file.empty()) {
    try {
      save_activation(d, cache_file);
    } catch (const std::exception& e) {
      log::warn("activation cache %s not written: %s", cache_file.c_str(), e.what());
    }
  }
  return d;
}

void set_activation_cache_file(const std::filesystem::path& file) { cache_file_setting() = file; }
const std::filesystem::path& activation_cache_file() { return cache_file_setting(); }

}  // namespace softdeca::fem
