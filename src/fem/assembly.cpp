// Parallel assembly (layout and Dirichlet handling described in assembly.hpp).
#include "fem/assembly.hpp"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <Eigen/SparseCore>

#include "core/error.hpp"
#include "core/timer.hpp"

namespace softdeca::fem {
namespace {

// Mean element stiffness (N/mm): mean over tets of (|lambda| + 2 mu) V^(1/3), in model tet order.
double mean_element_stiffness(const ElasticModel& model) {
  const TetMesh& m = model.mesh;
  const int nT = m.num_tets();
  double sum = 0.0;
  for (int t = 0; t < nT; ++t) {
    const Lame l = model.materials[model.tet_material[t]]->lame();
    const double V = std::abs(tet_signed_volume(m.V.row(m.T(t, 0)), m.V.row(m.T(t, 1)), m.V.row(m.T(t, 2)),
                                                m.V.row(m.T(t, 3))));
    sum += (std::abs(l.lambda) + 2.0 * l.mu) * std::cbrt(V);
  }
  return nT ? sum / nT : 1.0;
}

// METIS partition of the mesh into `parts` (rank 0 computes, all receive): the nodes' parts
// (nodal graph: balanced nodes, the fewest node pairs across parts) or, with `dual`, the tets'
// (dual graph: neighbours share a face), as #V or #T entries.
std::vector<int> partition_mesh(const TetMesh& mesh, int parts, bool dual, MPI_Comm comm, int rank) {
  const int nT = mesh.num_tets(), nV = mesh.num_nodes();
  std::vector<int> part(dual ? nT : nV, 0);
  if (parts <= 1) return part;
  if (rank == 0) {
    idx_t ne = nT, nn = nV, ncommon = 3, nparts = parts, objval = 0;
    std::vector<idx_t> eptr(nT + 1), eind(4 * nT), epart(nT), npart(nn);
    for (int t = 0; t <= nT; ++t) eptr[t] = 4 * t;
    for (int t = 0; t < nT; ++t)
      for (int a = 0; a < 4; ++a) eind[4 * t + a] = mesh.T(t, a);
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    options[METIS_OPTION_SEED] = 1;
    const int rc = dual ? METIS_PartMeshDual(&ne, &nn, eptr.data(), eind.data(), nullptr, nullptr, &ncommon, &nparts,
                                             nullptr, options, &objval, epart.data(), npart.data())
                        : METIS_PartMeshNodal(&ne, &nn, eptr.data(), eind.data(), nullptr, nullptr, &nparts, nullptr,
                                              options, &objval, epart.data(), npart.data());
    if (rc != METIS_OK) throw std::runtime_error(dual ? "METIS_PartMeshDual failed" : "METIS_PartMeshNodal failed");
    for (size_t i = 0; i < part.size(); ++i) part[i] = static_cast<int>(dual ? epart[i] : npart[i]);
  }
  MPI_Bcast(part.data(), static_cast<int>(part.size()), MPI_INT, 0, comm);
  return part;
}

/// -softdeca_partition nodes (default) | tets: what METIS partitions on > 1 rank (assembly.hpp).
bool partition_tets_option() {
  char value[16] = "nodes";
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetString(nullptr, nullptr, "-softdeca_partition", value, sizeof value, &set));
  const std::string v = value;
  if (v != "nodes" && v != "tets")
    throw InputError("-softdeca_partition", "-softdeca_partition", "got '" + v + "', expected nodes or tets");
  return v == "tets";
}

// PETSc block indices of a tet's nodes.
inline void block_indices(const TetMesh& m, const std::vector<int>& to_petsc, int t, PetscInt idx[4]) {
  for (int a = 0; a < 4; ++a) idx[a] = to_petsc[m.T(t, a)];
}

// Element loops run material code, which may throw. A throw must neither leave a PETSc object
// half-assembled nor leave the other ranks waiting in a collective: the loop stops and returns
// the message, the caller completes its assembly, and collective_ok() throws on every rank.
template <class Loop>
std::string run_elements(Loop&& loop) {
  try {
    loop();
  } catch (const std::exception& e) {
    return *e.what() ? e.what() : "exception without a message";
  } catch (...) {
    return "unknown exception";
  }
  return {};
}

// True if every rank is ok, false if some rank was outside a material's domain; throws (on every
// rank, with the message where there is one) if some rank caught an exception.
bool collective_ok(bool ok, const std::string& error, MPI_Comm comm) {
  int local = error.empty() ? (ok ? 1 : 0) : -1, all = 0;
  MPI_Allreduce(&local, &all, 1, MPI_INT, MPI_MIN, comm);
  if (all < 0) throw std::runtime_error(error.empty() ? "assembly: exception on another rank" : error);
  return all == 1;
}

}  // namespace

Assembler::Assembler(const ElasticModel& model, MPI_Comm comm) : model_(model), comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  const TetMesh& m = model.mesh;
  const int nV = m.num_nodes(), nT = m.num_tets();
  if (static_cast<int>(model.tet_material.size()) != nT) throw std::invalid_argument("tet_material size != #T");

  // Ownership: nodes by METIS (or, -softdeca_partition tets, tets by METIS and each node to the
  // lowest rank among its tets); orphan nodes (in no tet) to rank 0.
  std::vector<int> tets_of_node(nV, 0);
  for (int t = 0; t < nT; ++t)
    for (int a = 0; a < 4; ++a) ++tets_of_node[m.T(t, a)];
  const bool by_tets = size_ > 1 && partition_tets_option();
  std::vector<int> node_owner(nV, 0), tet_counter(nT, 0);  // tet_counter: the rank counting the tet once
  if (by_tets) {
    tet_counter = partition_mesh(m, size_, true, comm_, rank_);
    node_owner.assign(nV, size_);
    for (int t = 0; t < nT; ++t)
      for (int a = 0; a < 4; ++a) node_owner[m.T(t, a)] = std::min(node_owner[m.T(t, a)], tet_counter[t]);
  } else if (size_ > 1) {
    node_owner = partition_mesh(m, size_, false, comm_, rank_);
  }
  std::vector<char> orphan(nV, 0);
  for (int n = 0; n < nV; ++n)
    if (tets_of_node[n] == 0) node_owner[n] = 0, orphan[n] = 1;
  if (!by_tets)
    for (int t = 0; t < nT; ++t) tet_counter[t] = node_owner[m.T(t, 0)];
  node_to_petsc_.assign(nV, -1);
  petsc_to_node_.assign(nV, -1);
  int next = 0;
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) owned_begin_ = next;
    for (int n = 0; n < nV; ++n)
      if (node_owner[n] == r) node_to_petsc_[n] = next, petsc_to_node_[next++] = n;
    if (r == rank_) owned_end_ = next;
  }

  // My tets (those touching a node I own, and those I count) and the nodes whose positions I need.
  std::vector<char> needed(nV, 0);
  for (int t = 0; t < nT; ++t) {
    bool touches = false;
    for (int a = 0; a < 4; ++a) touches = touches || node_owner[m.T(t, a)] == rank_;
    const bool counts = tet_counter[t] == rank_;
    if (!touches && !counts) continue;
    if (touches) assembled_.push_back(static_cast<int>(my_tets_.size()));
    if (counts) counted_.push_back(static_cast<int>(my_tets_.size()));
    tet_role_.push_back(static_cast<std::uint8_t>((touches ? kAssembledTet : 0) | (counts ? kCountedTet : 0)));
    my_tets_.push_back(t);
    for (int a = 0; a < 4; ++a) needed[m.T(t, a)] = 1;
  }
  for (int p = owned_begin_; p < owned_end_; ++p) needed[petsc_to_node_[p]] = 1;
  if (model.node_term && rank_ == 0)  // rank 0 evaluates the node-set term: it needs all its nodes
    for (int n : model.node_term->nodes()) needed.at(n) = 1;
  node_to_local_.assign(nV, -1);
  for (int n = 0; n < nV; ++n)
    if (needed[n]) node_to_local_[n] = static_cast<int>(local_nodes_.size()), local_nodes_.push_back(n);
  shapes_.reserve(my_tets_.size());
  for (int t : my_tets_) {
    Mat34 X;
    for (int a = 0; a < 4; ++a) X.col(a) = m.V.row(m.T(t, a)).transpose();
    shapes_.push_back(p1_shape(X));
  }

  // Constrained DOFs (orphan nodes are pinned: they have no stiffness).
  constrained_.assign(3 * nV, 0);
  for (const auto& set : model.dirichlet)
    for (int d : set.dofs) constrained_.at(d) = 1;
  for (int n = 0; n < nV; ++n)
    if (orphan[n]) constrained_[3 * n] = constrained_[3 * n + 1] = constrained_[3 * n + 2] = 1;
  constrained_mask_.assign(my_tets_.size(), 0);
  for (std::size_t lt = 0; lt < my_tets_.size(); ++lt)
    for (int a = 0; a < 4; ++a)
      for (int k = 0; k < 3; ++k)
        if (constrained_[3 * m.T(my_tets_[lt], a) + k]) constrained_mask_[lt] |= static_cast<std::uint16_t>(1u << (3 * a + k));

  // Diagonal for constrained rows: a typical element stiffness (lambda + 2 mu) h, for conditioning
  // (materials at construction; fixed afterwards so every solve sees the same matrix pattern).
  dirichlet_diagonal_ = mean_element_stiffness(model);

  // Matrix: block size 3, preallocated from the node graph (rows = owned nodes).
  const int nown = owned_end_ - owned_begin_;
  std::vector<std::vector<int>> adj(nown);
  for (int t = 0; t < nT; ++t)
    for (int a = 0; a < 4; ++a) {
      const int pa = node_to_petsc_[m.T(t, a)];
      if (pa < owned_begin_ || pa >= owned_end_) continue;
      for (int b = 0; b < 4; ++b) adj[pa - owned_begin_].push_back(node_to_petsc_[m.T(t, b)]);
    }
  for (const auto& [pa, pb] : node_term_block_pairs())
    if (pa >= owned_begin_ && pa < owned_end_) adj[pa - owned_begin_].push_back(pb);
  std::vector<PetscInt> dnnz(nown), onnz(nown);
  for (int i = 0; i < nown; ++i) {
    auto& a = adj[i];
    a.push_back(owned_begin_ + i);
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    dnnz[i] = static_cast<PetscInt>(std::count_if(a.begin(), a.end(), [&](int p) { return p >= owned_begin_ && p < owned_end_; }));
    onnz[i] = static_cast<PetscInt>(a.size()) - dnnz[i];
  }
  SOFTDECA_PETSC(MatCreate(comm_, H_.out()));
  SOFTDECA_PETSC(MatSetSizes(H_, 3 * nown, 3 * nown, PETSC_DETERMINE, PETSC_DETERMINE));
  SOFTDECA_PETSC(MatSetBlockSize(H_, 3));
  SOFTDECA_PETSC(MatSetType(H_, MATAIJ));
  SOFTDECA_PETSC(MatSetFromOptions(H_));  // -mat_type baij / sbaij allowed
  SOFTDECA_PETSC(MatXAIJSetPreallocation(H_, 3, dnnz.data(), onnz.data(), dnnz.data(), onnz.data()));
  PetscBool is_sbaij = PETSC_FALSE;
  SOFTDECA_PETSC(PetscObjectTypeCompareAny(reinterpret_cast<PetscObject>(H_.get()), &is_sbaij, MATSBAIJ, MATSEQSBAIJ,
                                           MATMPISBAIJ, ""));
  if (is_sbaij) SOFTDECA_PETSC(MatSetOption(H_, MAT_IGNORE_LOWER_TRIANGULAR, PETSC_TRUE));
  SOFTDECA_PETSC(MatSetOption(H_, MAT_ROW_ORIENTED, PETSC_FALSE));  // Eigen blocks are column-major
  SOFTDECA_PETSC(MatSetOption(H_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  SOFTDECA_PETSC(MatSetOption(H_, MAT_SYMMETRIC, PETSC_TRUE));
  SOFTDECA_PETSC(MatSetOption(H_, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
  assemble_pattern();

  // Near-null space: rigid-body modes of the reference coordinates (for GAMG).
  const VecHandle coords = create_vector();
  {
    PetscScalar* c = nullptr;
    SOFTDECA_PETSC(VecGetArray(coords, &c));
    for (int p = owned_begin_; p < owned_end_; ++p)
      for (int k = 0; k < 3; ++k) c[3 * (p - owned_begin_) + k] = m.V(petsc_to_node_[p], k);
    SOFTDECA_PETSC(VecRestoreArray(coords, &c));
    MatNullSpaceHandle nsp;
    SOFTDECA_PETSC(MatNullSpaceCreateRigidBody(coords, nsp.out()));
    SOFTDECA_PETSC(MatSetNearNullSpace(H_, nsp));  // the matrix keeps its own reference
  }

  // Scatter global u -> positions of my local nodes.
  std::vector<PetscInt> idx(local_nodes_.size());
  for (size_t i = 0; i < local_nodes_.size(); ++i) idx[i] = node_to_petsc_[local_nodes_[i]];
  ISHandle is;
  SOFTDECA_PETSC(ISCreateBlock(PETSC_COMM_SELF, 3, static_cast<PetscInt>(idx.size()), idx.data(), PETSC_COPY_VALUES,
                               is.out()));
  SOFTDECA_PETSC(VecCreateSeq(PETSC_COMM_SELF, 3 * static_cast<PetscInt>(local_nodes_.size()), u_local_.out()));
  SOFTDECA_PETSC(VecScatterCreate(coords, is, u_local_, nullptr, to_local_.out()));
  x_local_.resize(3 * local_nodes_.size());
}

VecHandle Assembler::create_vector() const {
  VecHandle v;
  SOFTDECA_PETSC(VecCreateMPI(comm_, 3 * (owned_end_ - owned_begin_), PETSC_DETERMINE, v.out()));
  SOFTDECA_PETSC(VecSetBlockSize(v, 3));
  SOFTDECA_PETSC(VecSet(v, 0.0));
  return v;
}

double Assembler::force_scale() const {
  const TetMesh& m = model_.mesh;
  const double L = m.num_nodes() ? (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm() : 1.0;
  return mean_element_stiffness(model_) * L;
}

void Assembler::localize(Vec u) {
  SOFTDECA_PETSC(VecScatterBegin(to_local_, u, u_local_, INSERT_VALUES, SCATTER_FORWARD));
  SOFTDECA_PETSC(VecScatterEnd(to_local_, u, u_local_, INSERT_VALUES, SCATTER_FORWARD));
  const PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArrayRead(u_local_, &a));
  const bool have_prescribed = model_.prescribed_u.size() == model_.num_dofs();
  for (size_t i = 0; i < local_nodes_.size(); ++i) {
    const int n = local_nodes_[i];
    for (int k = 0; k < 3; ++k) {
      const int d = 3 * n + k;
      const double ud = constrained_[d] ? (have_prescribed ? model_.prescribed_u[d] : 0.0) : a[3 * i + k];
      x_local_[3 * i + k] = model_.mesh.V(n, k) + ud;
    }
  }
  SOFTDECA_PETSC(VecRestoreArrayRead(u_local_, &a));
  refresh_transformed_shapes();
}

void Assembler::refresh_transformed_shapes() {
  if (model_.rest_transform.empty()) return;
  const std::size_t n = my_tets_.size();
  if (transformed_shapes_.size() != n) {
    transformed_shapes_.assign(n, TetShape{});
    transformed_from_.assign(n, Mat3::Constant(std::numeric_limits<double>::quiet_NaN()));
  }
  for (std::size_t lt = 0; lt < n; ++lt) {
    const Mat3& A = model_.rest_transform[my_tets_[lt]];
    if (std::memcmp(A.data(), transformed_from_[lt].data(), sizeof(double) * 9) == 0) continue;
    transformed_shapes_[lt] = p1_shape_transformed(shapes_[lt], A);
    transformed_from_[lt] = A;
  }
}

Mat34 Assembler::element_positions(int lt) const {
  Mat34 x;
  const int t = my_tets_[lt];
  for (int a = 0; a < 4; ++a) x.col(a) = x_local_.segment<3>(3 * node_to_local_[model_.mesh.T(t, a)]);
  return x;
}

// Valid after localize() (which refreshes the transformed shapes).
const TetShape& Assembler::shape(int lt) const {
  if (model_.rest_transform.empty()) return shapes_[lt];
  return transformed_shapes_[lt];
}

bool Assembler::has_inertia_term() const {
  if (model_.inertia_weight.size() == 0) return false;
  if (model_.inertia_weight.size() != model_.mesh.num_nodes() || model_.inertia_target.size() != model_.num_dofs())
    throw std::invalid_argument("ElasticModel: inertia_weight must be #V and inertia_target 3#V");
  return true;
}

// Lumped mass term of a time step (model.hpp), over the free DOFs this rank owns:
//   E_q = 1/2 sum_a q_a |u_a - ubar_a|^2,  dE_q/du_a = q_a (u_a - ubar_a),  d2E_q/du_a^2 = q_a I
// (the gradient and Hessian parts are added in gradient() and hessian()). Needs localize().
bool Assembler::has_damping_term() const {
  if (model_.damping_weight == 0.0) return false;
  if (static_cast<int>(model_.damping_matrix.size()) != model_.mesh.num_tets() ||
      model_.damping_target.size() != model_.num_dofs())
    throw std::invalid_argument("ElasticModel: damping_matrix must be #T and damping_target 3#V");
  return true;
}

// Stiffness-proportional damping of a time step (time_integration.hpp), per tet e with
// d = (x_e - X_e) - uv_e over its 12 DOFs (node-major):
//   E_e = 1/2 w d^T D_e d,   dE_e/dx = w D_e d,   d2E_e/dx2 = w D_e.
void Assembler::add_damping_term(int lt, const Mat34& x, int needs, ElementEval& ev) const {
  const int t = my_tets_[lt];
  Vec12 d;
  for (int a = 0; a < 4; ++a) {
    const int n = model_.mesh.T(t, a);
    for (int k = 0; k < 3; ++k) d[3 * a + k] = x(k, a) - model_.mesh.V(n, k) - model_.damping_target[3 * n + k];
  }
  const Mat12& D = model_.damping_matrix[t];
  const double w = model_.damping_weight;
  if (needs & kEnergy) ev.energy += 0.5 * w * d.dot(D * d);
  if (needs & kStress) ev.gradient += w * (D * d);
  if (needs & kTangent) ev.hessian += w * D;
}

// The owned nodes' part of the energy after the elements': minus the external forces' work, plus
// the inertia term.
double Assembler::finish_energy(double local) const {
  if (model_.external_force.size() == model_.num_dofs()) {
    for (int p = owned_begin_; p < owned_end_; ++p) {
      const int n = petsc_to_node_[p];
      const int li = node_to_local_[n];
      for (int k = 0; k < 3; ++k)
        local -= model_.external_force[3 * n + k] * (x_local_[3 * li + k] - model_.mesh.V(n, k));
    }
  }
  return local + inertia_energy();
}

double Assembler::inertia_energy() const {
  if (!has_inertia_term()) return 0.0;
  double e = 0.0;
  for (int p = owned_begin_; p < owned_end_; ++p) {
    const int n = petsc_to_node_[p];
    const int li = node_to_local_[n];
    for (int k = 0; k < 3; ++k) {
      if (constrained_[3 * n + k]) continue;
      const double d = x_local_[3 * li + k] - model_.mesh.V(n, k) - model_.inertia_target[3 * n + k];
      e += 0.5 * model_.inertia_weight[n] * d * d;
    }
  }
  return e;
}

bool Assembler::energy(Vec u, double* E) {
  Timer timer;
  localize(u);
  double local = 0.0;
  ElementEval ev;
  const bool damped = has_damping_term();
  const std::string element_error = run_elements([&] {
    for (int lt : counted_) {
      const int t = my_tets_[lt];
      const Mat34 x = element_positions(lt);
      p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), x, kEnergy, false, ev);
      if (damped) add_damping_term(lt, x, kEnergy, ev);
      local += ev.energy;
    }
  });
  local = finish_energy(local);
  std::string term_error;
  if (!add_node_term(&local, nullptr, nullptr, &term_error)) local = std::numeric_limits<double>::infinity();
  const std::string error = element_error.empty() ? term_error : element_error;
  // One reduction for the energy and the number of ranks that caught an exception.
  const double mine[2] = {local, error.empty() ? 0.0 : 1.0};
  double all[2] = {0.0, 0.0};
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_SUM, comm_);
  times_.assembly += timer.seconds();
  if (all[1] > 0.0) throw std::runtime_error(error.empty() ? "assembly: exception on another rank" : error);
  *E = all[0];
  return std::isfinite(*E);
}

void Assembler::add_owned(PetscScalar* a, int lt, const Vec12& v, bool constrained_too) const {
  const int t = my_tets_[lt];
  for (int i = 0; i < 4; ++i) {
    const int n = model_.mesh.T(t, i);
    const int p = node_to_petsc_[n];
    if (!owns(p)) continue;
    PetscScalar* dst = a + 3 * (p - owned_begin_);
    for (int k = 0; k < 3; ++k)
      if (constrained_too || !constrained_[3 * n + k]) dst[k] += v[3 * i + k];
  }
}

bool Assembler::gradient(Vec u, Vec g) {
  Timer timer;
  localize(u);
  SOFTDECA_PETSC(VecZeroEntries(g));
  int ok = 1;
  ElementEval ev;
  const bool damped = has_damping_term();
  PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArray(g, &a));
  std::string error = run_elements([&] {
    for (int lt : assembled_) {
      const int t = my_tets_[lt];
      const Mat34 x = element_positions(lt);
      if (!p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), x, kStress, false, ev)) {
        ok = 0;
        continue;
      }
      if (damped) add_damping_term(lt, x, kStress, ev);
      add_owned(a, lt, ev.gradient, false);
    }
  });
  SOFTDECA_PETSC(VecRestoreArray(g, &a));
  if (model_.node_term) {  // rank 0 adds its entries into other ranks' rows too
    std::string term_error;
    if (!add_node_term(nullptr, g, nullptr, &term_error)) ok = 0;
    if (error.empty() && !term_error.empty()) error = term_error;
    SOFTDECA_PETSC(VecAssemblyBegin(g));
    SOFTDECA_PETSC(VecAssemblyEnd(g));
  }
  finish_gradient(g, ok);
  times_.assembly += timer.seconds();
  return collective_ok(ok == 1, error, comm_);
}

// The owned rows of g after the elements' (and the node-set term's) parts: zero at constrained
// DOFs, minus the external forces, plus the inertia term; ok = 0 where an entry is not finite.
void Assembler::finish_gradient(Vec g, int& ok) const {
  PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArray(g, &a));
  const bool have_f = model_.external_force.size() == model_.num_dofs();
  const bool have_q = has_inertia_term();
  for (int p = owned_begin_; p < owned_end_; ++p) {
    const int n = petsc_to_node_[p];
    for (int k = 0; k < 3; ++k) {
      double& gi = a[3 * (p - owned_begin_) + k];
      if (constrained_[3 * n + k]) gi = 0.0;
      else if (have_f) gi -= model_.external_force[3 * n + k];
      if (have_q && !constrained_[3 * n + k])
        gi += model_.inertia_weight[n] * (x_local_[3 * node_to_local_[n] + k] - model_.mesh.V(n, k) -
                                          model_.inertia_target[3 * n + k]);
      if (!std::isfinite(gi)) ok = 0;
    }
  }
  SOFTDECA_PETSC(VecRestoreArray(g, &a));
}

// One element pass for both (energy() and gradient() each localize and evaluate every tet): the
// same element values summed in the same order, so bitwise energy()'s E and gradient()'s g.
bool Assembler::energy_and_gradient(Vec u, double* E, Vec g, bool* gradient_ok) {
  if (model_.node_term) throw std::logic_error("Assembler::energy_and_gradient: not with a node-set term");
  Timer timer;
  localize(u);
  SOFTDECA_PETSC(VecZeroEntries(g));
  double local = 0.0;
  int ok = 1;
  ElementEval ev;
  const bool damped = has_damping_term();
  PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArray(g, &a));
  const std::string error = run_elements([&] {
    for (int lt = 0; lt < static_cast<int>(my_tets_.size()); ++lt) {
      const int t = my_tets_[lt];
      const Mat34 x = element_positions(lt);
      const bool finite =
          p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), x, kEnergy | kStress, false, ev);
      if (damped) add_damping_term(lt, x, finite ? kEnergy | kStress : kEnergy, ev);
      if (tet_role_[lt] & kCountedTet) local += ev.energy;
      if (!(tet_role_[lt] & kAssembledTet)) continue;
      if (!finite) {
        ok = 0;
        continue;
      }
      add_owned(a, lt, ev.gradient, false);
    }
  });
  SOFTDECA_PETSC(VecRestoreArray(g, &a));
  local = finish_energy(local);
  finish_gradient(g, ok);
  const double mine[3] = {local, error.empty() ? 0.0 : 1.0, ok == 1 ? 0.0 : 1.0};
  double all[3] = {0.0, 0.0, 0.0};
  MPI_Allreduce(mine, all, 3, MPI_DOUBLE, MPI_SUM, comm_);
  times_.assembly += timer.seconds();
  if (all[1] > 0.0) throw std::runtime_error(error.empty() ? "assembly: exception on another rank" : error);
  *E = all[0];
  *gradient_ok = all[2] == 0.0;
  return std::isfinite(*E);
}

void Assembler::csr_parts(Mat* diag, Mat* offdiag) const {
  *diag = *offdiag = nullptr;
  PetscBool seqaij = PETSC_FALSE, mpiaij = PETSC_FALSE;
  SOFTDECA_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(H_.get()), MATSEQAIJ, &seqaij));
  SOFTDECA_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(H_.get()), MATMPIAIJ, &mpiaij));
  if (seqaij) *diag = H_;
  if (mpiaij) SOFTDECA_PETSC(MatMPIAIJGetSeqAIJ(H_, diag, offdiag, nullptr));
}

bool Assembler::setup_csr_offsets() {
  Mat A = nullptr, B = nullptr;
  csr_parts(&A, &B);
  if (!A) return false;
  // One part's CSR rows (a copy of the row starts) and a column search in them.
  struct Part {
    PetscInt n = 0;
    const PetscInt *ia = nullptr, *ja = nullptr;
    int find(PetscInt row, PetscInt col) const {
      const PetscInt* b = ja + ia[row];
      const PetscInt* e = ja + ia[row + 1];
      const PetscInt* it = std::lower_bound(b, e, col);
      return (it != e && *it == col) ? static_cast<int>(it - b) : -1;
    }
  } pa_, pb_;
  PetscBool done = PETSC_FALSE;
  SOFTDECA_PETSC(MatGetRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &pa_.n, &pa_.ia, &pa_.ja, &done));
  if (!done) return false;
  const PetscInt* garray = nullptr;  // off-diagonal part: its local column -> global column (ascending)
  PetscInt ngarray = 0;
  if (B) {
    SOFTDECA_PETSC(MatGetRowIJ(B, 0, PETSC_FALSE, PETSC_FALSE, &pb_.n, &pb_.ia, &pb_.ja, &done));
    if (!done) {
      SOFTDECA_PETSC(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &pa_.n, &pa_.ia, &pa_.ja, &done));
      return false;
    }
    Mat Ad = nullptr, Ao = nullptr;
    SOFTDECA_PETSC(MatMPIAIJGetSeqAIJ(H_, &Ad, &Ao, &garray));
    SOFTDECA_PETSC(MatGetSize(B, nullptr, &ngarray));
  }
  csr_rowptr_.assign(pa_.ia, pa_.ia + pa_.n + 1);
  csr_rowptr_off_.clear();
  if (B) csr_rowptr_off_.assign(pb_.ia, pb_.ia + pb_.n + 1);
  // Offset of global column `col` in local row `row`: >= 0 in the diagonal part, -2 - offset in the
  // off-diagonal part, kMissing when the pattern lacks it.
  constexpr int kMissing = std::numeric_limits<int>::min();
  auto locate = [&](PetscInt row, PetscInt col) -> int {
    const PetscInt first = 3 * static_cast<PetscInt>(owned_begin_), last = 3 * static_cast<PetscInt>(owned_end_);
    if (col >= first && col < last) {
      const int off = pa_.find(row, col - first);
      return off >= 0 ? off : kMissing;
    }
    if (!B) return kMissing;
    const PetscInt* it = std::lower_bound(garray, garray + ngarray, col);
    if (it == garray + ngarray || *it != col) return kMissing;
    const int off = pb_.find(row, static_cast<PetscInt>(it - garray));
    return off >= 0 ? -2 - off : kMissing;
  };
  bool ok = true;
  csr_offsets_.assign(16 * my_tets_.size(), -1);
  for (int lt : assembled_)
    for (int a = 0; a < 4; ++a) {
      const PetscInt pa = node_to_petsc_[model_.mesh.T(my_tets_[lt], a)];
      if (!owns(static_cast<int>(pa))) continue;  // another rank's row: -1
      const PetscInt row = 3 * (pa - owned_begin_);
      for (int b = 0; b < 4; ++b) {
        const PetscInt pb = node_to_petsc_[model_.mesh.T(my_tets_[lt], b)];
        const int off = locate(row, 3 * pb);
        // The node's 3 rows have the block at the same offset, its 3 columns adjacent.
        ok = ok && off != kMissing && locate(row + 1, 3 * pb) == off && locate(row + 2, 3 * pb) == off &&
             locate(row, 3 * pb + 2) == (off >= 0 ? off + 2 : off - 2);
        csr_offsets_[16 * lt + 4 * a + b] = off;
      }
    }
  constrained_diag_.clear();
  free_diag_.clear();
  for (int p = owned_begin_; p < owned_end_; ++p)
    for (int k = 0; k < 3; ++k) {
      const PetscInt row = 3 * (p - owned_begin_) + k;
      const int off = locate(row, 3 * static_cast<PetscInt>(p) + k);
      ok = ok && off >= 0;
      const int pos = static_cast<int>(pa_.ia[row]) + off;
      if (constrained_[3 * petsc_to_node_[p] + k]) constrained_diag_.push_back(pos);
      else free_diag_.push_back({pos, petsc_to_node_[p]});
    }
  SOFTDECA_PETSC(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &pa_.n, &pa_.ia, &pa_.ja, &done));
  if (B) SOFTDECA_PETSC(MatRestoreRowIJ(B, 0, PETSC_FALSE, PETSC_FALSE, &pb_.n, &pb_.ia, &pb_.ja, &done));
  return ok;
}

bool Assembler::constrained_element_tangent(int lt, ElementEval& ev) const {
  const int t = my_tets_[lt];
  const Mat34 x = element_positions(lt);
  if (!p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), x, kTangent, model_.project_psd, ev))
    return false;
  if (has_damping_term()) add_damping_term(lt, x, kTangent, ev);
  if (const std::uint16_t mask = constrained_mask_[lt])
    for (int i = 0; i < 12; ++i)
      if (mask & (1u << i)) {
        ev.hessian.row(i).setZero();
        ev.hessian.col(i).setZero();
      }
  return ev.hessian.allFinite();
}

void Assembler::insert_element(Mat H, int lt, const Mat12& Ke) {
  // Insert with scalar indices in increasing order: AIJ's MatSetValues then walks each row
  // forward instead of searching it (about 2x faster than unsorted MatSetValuesBlocked).
  PetscInt idx[4];
  block_indices(model_.mesh, node_to_petsc_, my_tets_[lt], idx);
  int order[4] = {0, 1, 2, 3};
  std::sort(order, order + 4, [&](int a, int b) { return idx[a] < idx[b]; });
  PetscInt dofs[12], rows[12];  // rows of other ranks' nodes: -1 (MatSetValues skips them)
  for (int a = 0; a < 4; ++a)
    for (int k = 0; k < 3; ++k) {
      dofs[3 * a + k] = 3 * idx[order[a]] + k;
      rows[3 * a + k] = owns(static_cast<int>(idx[order[a]])) ? dofs[3 * a + k] : -1;
    }
  Mat12 sorted;
  for (int b = 0; b < 4; ++b)
    for (int a = 0; a < 4; ++a) sorted.block<3, 3>(3 * a, 3 * b) = Ke.block<3, 3>(3 * order[a], 3 * order[b]);
  SOFTDECA_PETSC(MatSetValues(H, 12, rows, 12, dofs, sorted.data(), ADD_VALUES));
}

void Assembler::assemble_pattern() {
  // Zeros in every element block and on every owned diagonal (orphan nodes have no element).
  const Mat12 zero = Mat12::Zero();
  for (int lt : assembled_) insert_element(H_, lt, zero);
  for (int i = 3 * owned_begin_; i < 3 * owned_end_; ++i) SOFTDECA_PETSC(MatSetValue(H_, i, i, 0.0, ADD_VALUES));
  // The node-set term's blocks (rank 0 inserts them all, as it does their values later).
  if (rank_ == 0) {
    const double zero_block[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (const auto& [pa, pb] : node_term_block_pairs()) {
      const PetscInt r = pa, c = pb;
      SOFTDECA_PETSC(MatSetValuesBlocked(H_, 1, &r, 1, &c, zero_block, ADD_VALUES));
    }
  }
  SOFTDECA_PETSC(MatAssemblyBegin(H_, MAT_FINAL_ASSEMBLY));
  SOFTDECA_PETSC(MatAssemblyEnd(H_, MAT_FINAL_ASSEMBLY));
  // Every rank adds only into its own rows, except rank 0's node-set term: the assemblies of the
  // Hessians skip the stash's communication.
  if (!model_.node_term) SOFTDECA_PETSC(MatSetOption(H_, MAT_NO_OFF_PROC_ENTRIES, PETSC_TRUE));
  csr_ready_ = setup_csr_offsets();
}

bool Assembler::hessian(Vec u, Mat H) {
  Timer timer;
  localize(u);
  int ok = 1;
  ElementEval ev;
  std::string error;
  if (H == H_ && csr_ready_) {
    // Fast path (AIJ): add into the value arrays through the per-tet CSR offsets.
    Mat A = nullptr, B = nullptr;
    csr_parts(&A, &B);
    PetscScalar *v = nullptr, *w = nullptr;  // diagonal and off-diagonal part's values
    SOFTDECA_PETSC(MatSeqAIJGetArray(A, &v));
    std::fill(v, v + csr_rowptr_.back(), 0.0);
    if (B) {
      SOFTDECA_PETSC(MatSeqAIJGetArray(B, &w));
      std::fill(w, w + csr_rowptr_off_.back(), 0.0);
    }
    error = run_elements([&] {
      for (int lt : assembled_) {
        const int t = my_tets_[lt];
        if (!constrained_element_tangent(lt, ev)) {
          ok = 0;
          continue;
        }
        const int* off = &csr_offsets_[16 * lt];
        for (int a = 0; a < 4; ++a) {
          const int pa = node_to_petsc_[model_.mesh.T(t, a)];
          if (!owns(pa)) continue;
          for (int k = 0; k < 3; ++k) {
            const int row = 3 * (pa - owned_begin_) + k;
            PetscScalar* row_diag = v + csr_rowptr_[row];
            PetscScalar* row_off = w ? w + csr_rowptr_off_[row] : nullptr;
            for (int b = 0; b < 4; ++b) {
              const int o = off[4 * a + b];
              PetscScalar* dst = o >= 0 ? row_diag + o : row_off + (-2 - o);
              dst[0] += ev.hessian(3 * a + k, 3 * b);
              dst[1] += ev.hessian(3 * a + k, 3 * b + 1);
              dst[2] += ev.hessian(3 * a + k, 3 * b + 2);
            }
          }
        }
      }
    });
    for (int pos : constrained_diag_) v[pos] += dirichlet_diagonal_;
    if (has_inertia_term())
      for (const auto& [pos, node] : free_diag_) v[pos] += model_.inertia_weight[node];
    SOFTDECA_PETSC(MatSeqAIJRestoreArray(A, &v));
    if (B) SOFTDECA_PETSC(MatSeqAIJRestoreArray(B, &w));
  } else {
    SOFTDECA_PETSC(MatZeroEntries(H));
    error = run_elements([&] {
      for (int lt : assembled_) {
        if (!constrained_element_tangent(lt, ev)) {
          ok = 0;
          continue;
        }
        insert_element(H, lt, ev.hessian);
      }
    });
    for (int p = owned_begin_; p < owned_end_; ++p)
      for (int k = 0; k < 3; ++k)
        if (constrained_[3 * petsc_to_node_[p] + k])
          SOFTDECA_PETSC(MatSetValue(H, 3 * p + k, 3 * p + k, dirichlet_diagonal_, ADD_VALUES));
        else if (has_inertia_term())
          SOFTDECA_PETSC(MatSetValue(H, 3 * p + k, 3 * p + k, model_.inertia_weight[petsc_to_node_[p]], ADD_VALUES));
  }
  std::string term_error;
  if (!add_node_term(nullptr, nullptr, H, &term_error)) ok = 0;
  if (error.empty() && !term_error.empty()) error = term_error;
  SOFTDECA_PETSC(MatAssemblyBegin(H, MAT_FINAL_ASSEMBLY));
  SOFTDECA_PETSC(MatAssemblyEnd(H, MAT_FINAL_ASSEMBLY));
  times_.assembly += timer.seconds();
  return collective_ok(ok == 1, error, comm_);
}

std::vector<std::pair<int, int>> Assembler::node_term_block_pairs() const {
  std::vector<std::pair<int, int>> out;
  if (!model_.node_term) return out;
  const std::vector<int>& nodes = model_.node_term->nodes();
  for (const auto& [i, j] : model_.node_term->coupled_pairs()) {
    const int pa = node_to_petsc_.at(nodes.at(i)), pb = node_to_petsc_.at(nodes.at(j));
    out.push_back({pa, pb});
    if (pa != pb) out.push_back({pb, pa});
  }
  return out;
}

Eigen::VectorXd Assembler::node_term_positions() const {
  const std::vector<int>& nodes = model_.node_term->nodes();
  Eigen::VectorXd x(3 * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) x.segment<3>(3 * i) = x_local_.segment<3>(3 * node_to_local_[nodes[i]]);
  return x;
}

// The node-set term on rank 0 (needs localize()): its energy into *E, its gradient into g and
// its Hessian into H (ADD_VALUES, before their assembly), rows and columns of constrained DOFs
// dropped (their equations live on the diagonal). False outside its domain; a C++ exception
// becomes *error (the callers make it collective).
bool Assembler::add_node_term(double* E, Vec g, Mat H, std::string* error) {
  if (!model_.node_term || rank_ != 0) return true;
  bool ok = true;
  *error = run_elements([&] {
    NodeSetTerm& term = *model_.node_term;
    const std::vector<int>& nodes = term.nodes();
    const Eigen::VectorXd x = node_term_positions();
    double energy = 0.0;
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(x.size());
    std::vector<Eigen::Triplet<double>> triplets;
    ok = term.evaluate(x, &energy, g ? &grad : nullptr, H ? &triplets : nullptr);
    if (!ok) return;
    auto dof = [&](int i) { return 3 * nodes[i / 3] + i % 3; };
    auto global = [&](int i) { return static_cast<PetscInt>(3 * node_to_petsc_[nodes[i / 3]] + i % 3); };
    if (E) *E += energy;
    if (g)
      for (int i = 0; i < grad.size(); ++i)
        if (!constrained_[dof(i)] && grad[i] != 0.0) SOFTDECA_PETSC(VecSetValue(g, global(i), grad[i], ADD_VALUES));
    if (H) {
      Eigen::SparseMatrix<double> S(x.size(), x.size());
      S.setFromTriplets(triplets.begin(), triplets.end());  // sums duplicates
      for (int c = 0; c < S.outerSize(); ++c)
        for (Eigen::SparseMatrix<double>::InnerIterator it(S, c); it; ++it)
          if (!constrained_[dof(it.row())] && !constrained_[dof(c)] && it.value() != 0.0)
            SOFTDECA_PETSC(MatSetValue(H, global(it.row()), global(c), it.value(), ADD_VALUES));
    }
  });
  return ok && error->empty();
}

double Assembler::node_term_step_bound(Vec u, Vec du) {
  double t = 1.0;
  if (model_.node_term) {
    localize(du);  // the step's values (constrained entries: the prescribed ones, replaced below)
    Eigen::VectorXd dx;
    if (rank_ == 0) {
      dx = node_term_positions();
      const std::vector<int>& nodes = model_.node_term->nodes();
      for (int i = 0; i < dx.size(); ++i) {
        const int n = nodes[i / 3], k = i % 3;
        dx[i] = constrained_[3 * n + k] ? 0.0 : dx[i] - model_.mesh.V(n, k);  // positions -> step
      }
    }
    localize(u);
    if (rank_ == 0) t = model_.node_term->step_bound(node_term_positions(), dx);
    MPI_Bcast(&t, 1, MPI_DOUBLE, 0, comm_);
  }
  return t;
}

std::string Assembler::node_term_state_problem(Vec u) {
  if (!model_.node_term) return {};
  localize(u);
  std::string why;
  if (rank_ == 0) why = model_.node_term->state_problem(node_term_positions());
  int n = static_cast<int>(why.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, comm_);
  why.resize(n);
  MPI_Bcast(why.data(), n, MPI_CHAR, 0, comm_);
  return why;
}

bool Assembler::dirichlet_coupling(Vec u, const Eigen::VectorXd& delta, Vec out) {
  Timer timer;
  localize(u);
  SOFTDECA_PETSC(VecZeroEntries(out));
  int ok = 1;
  ElementEval ev;
  const bool damped = has_damping_term();
  PetscScalar* o = nullptr;
  SOFTDECA_PETSC(VecGetArray(out, &o));
  const std::string error = run_elements([&] {
    for (int lt : assembled_) {
      const int t = my_tets_[lt];
      Vec12 d = Vec12::Zero();
      bool any = false;
      for (int a = 0; a < 4; ++a)
        for (int k = 0; k < 3; ++k) {
          const int dof = 3 * model_.mesh.T(t, a) + k;
          if (constrained_[dof] && delta[dof] != 0.0) d[3 * a + k] = delta[dof], any = true;
        }
      if (!any) continue;
      const Mat34 x = element_positions(lt);
      if (!p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), x, kTangent, model_.project_psd, ev)) {
        ok = 0;
        continue;
      }
      if (damped) add_damping_term(lt, x, kTangent, ev);
      add_owned(o, lt, ev.hessian * d, false);
    }
  });
  SOFTDECA_PETSC(VecRestoreArray(out, &o));
  times_.assembly += timer.seconds();
  return collective_ok(ok == 1, error, comm_);
}

void Assembler::apply_dirichlet(Vec u) const {
  if (model_.prescribed_u.size() != model_.num_dofs()) return;
  PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArray(u, &a));
  for (int p = owned_begin_; p < owned_end_; ++p)
    for (int k = 0; k < 3; ++k) {
      const int d = 3 * petsc_to_node_[p] + k;
      if (constrained_[d]) a[3 * (p - owned_begin_) + k] = model_.prescribed_u[d];
    }
  SOFTDECA_PETSC(VecRestoreArray(u, &a));
}

std::map<std::string, Eigen::Vector3d> Assembler::reactions(Vec u) {
  localize(u);
  // Full (unconstrained) gradient, summed per set over the DOFs each rank owns.
  const VecHandle g = create_vector();
  ElementEval ev;
  PetscScalar* ga = nullptr;
  SOFTDECA_PETSC(VecGetArray(g, &ga));
  const std::string error = run_elements([&] {
    for (int lt : assembled_) {
      const int t = my_tets_[lt];
      p1_element_eval(*model_.materials[model_.tet_material[t]], shape(lt), element_positions(lt), kStress, false, ev);
      add_owned(ga, lt, ev.gradient, true);
    }
  });
  SOFTDECA_PETSC(VecRestoreArray(g, &ga));
  collective_ok(true, error, comm_);
  const PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArrayRead(g, &a));
  const bool have_f = model_.external_force.size() == model_.num_dofs();
  std::map<std::string, Eigen::Vector3d> out;
  for (const auto& set : model_.dirichlet) {
    Eigen::Vector3d local = Eigen::Vector3d::Zero(), total;
    for (int d : set.dofs) {
      const int p = node_to_petsc_[d / 3];
      if (p < owned_begin_ || p >= owned_end_) continue;
      local[d % 3] += a[3 * (p - owned_begin_) + d % 3] - (have_f ? model_.external_force[d] : 0.0);
    }
    MPI_Allreduce(local.data(), total.data(), 3, MPI_DOUBLE, MPI_SUM, comm_);
    out[set.name] = total;
  }
  SOFTDECA_PETSC(VecRestoreArrayRead(g, &a));
  return out;
}

Eigen::VectorXd Assembler::gather(Vec u) const {
  VecScatterHandle sc;
  VecHandle all;
  SOFTDECA_PETSC(VecScatterCreateToAll(u, sc.out(), all.out()));
  SOFTDECA_PETSC(VecScatterBegin(sc, u, all, INSERT_VALUES, SCATTER_FORWARD));
  SOFTDECA_PETSC(VecScatterEnd(sc, u, all, INSERT_VALUES, SCATTER_FORWARD));
  const PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArrayRead(all, &a));
  const int nV = model_.mesh.num_nodes();
  const bool have_prescribed = model_.prescribed_u.size() == model_.num_dofs();
  Eigen::VectorXd out(3 * nV);
  for (int n = 0; n < nV; ++n)
    for (int k = 0; k < 3; ++k) {
      const int d = 3 * n + k;
      out[d] = constrained_[d] ? (have_prescribed ? model_.prescribed_u[d] : 0.0) : a[3 * node_to_petsc_[n] + k];
    }
  SOFTDECA_PETSC(VecRestoreArrayRead(all, &a));
  return out;
}

void Assembler::scatter(const Eigen::VectorXd& values, Vec u) const {
  PetscScalar* a = nullptr;
  SOFTDECA_PETSC(VecGetArray(u, &a));
  for (int p = owned_begin_; p < owned_end_; ++p)
    for (int k = 0; k < 3; ++k) a[3 * (p - owned_begin_) + k] = values[3 * petsc_to_node_[p] + k];
  SOFTDECA_PETSC(VecRestoreArray(u, &a));
}

void Assembler::tet_fields(Vec u, std::vector<double>* det_F, std::vector<double>* psi) {
  localize(u);
  const int nT = model_.mesh.num_tets();
  std::vector<double> d(nT, 0.0), e(nT, 0.0);
  ElementEval ev;
  const std::string error = run_elements([&] {
    for (int lt : counted_) {
      const int t = my_tets_[lt];
      const TetShape s = shape(lt);
      p1_element_eval(*model_.materials[model_.tet_material[t]], s, element_positions(lt), kEnergy, false, ev);
      d[t] = p1_deformation_gradient(shapes_[lt], element_positions(lt)).determinant();  // physical F
      e[t] = ev.energy / shapes_[lt].volume;  // per reference volume
    }
  });
  collective_ok(true, error, comm_);
  if (det_F) det_F->assign(nT, 0.0), MPI_Allreduce(d.data(), det_F->data(), nT, MPI_DOUBLE, MPI_SUM, comm_);
  if (psi) psi->assign(nT, 0.0), MPI_Allreduce(e.data(), psi->data(), nT, MPI_DOUBLE, MPI_SUM, comm_);
}

double Assembler::min_det_F(Vec u) {
  localize(u);
  double local = std::numeric_limits<double>::infinity(), global = 0.0;
  for (int lt : counted_)
    local = std::min(local, p1_deformation_gradient(shapes_[lt], element_positions(lt)).determinant());
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return global;
}

int Assembler::inverted_tets(Vec u) {
  localize(u);
  int local = 0, global = 0;
  for (int lt : counted_)
    if (!(p1_deformation_gradient(shapes_[lt], element_positions(lt)).determinant() > 0.0)) ++local;
  MPI_Allreduce(&local, &global, 1, MPI_INT, MPI_SUM, comm_);
  return global;
}

}  // namespace softdeca::fem
