#pragma once
// Parallel assembly of the total energy, its gradient and Hessian into PETSc objects on a
// caller-given communicator (never PETSC_COMM_WORLD). The energy is model.hpp's: elastic tets,
// external forces and the lumped mass term of a time step; this is the one place it is assembled.
//
// Layout: every DOF is a PETSc unknown, block size 3 (node-major), so GAMG sees 3x3 blocks and the
// rigid-body near-null space. Dirichlet DOFs are handled like MatZeroRowsColumns with diagonal
// d: the assembler always evaluates with u_d = prescribed_u[d] (whatever the vector holds), the
// gradient is 0 at constrained DOFs, and the Hessian has their rows and columns zeroed and d on
// the diagonal (done per element before insertion, so no extra communication). A Newton step
// therefore never moves a constrained DOF, and the reduced system is the free-DOF system.
//
// Parallel (rank groups > 1): the nodes are partitioned with METIS (the nodal graph: balanced
// DOFs, the fewest coupled node pairs across ranks) and renumbered so each rank owns a contiguous
// block. Each rank evaluates every tet that touches a node it owns (the tets along the partition
// boundary on both sides) and adds only into its own rows of the gradient and the Hessian, so
// neither needs communication beyond the ghost positions, and every owned entry is the sum over
// its tets in tet order, as on one rank (bitwise the 1-rank gradient and Hessian). Once-per-tet
// quantities (energy, det F) count each tet on one rank: the owner of its first node. The
// Hessian is added straight into the CSR value arrays (SeqAIJ; MPIAIJ's diagonal and
// off-diagonal parts) through per-tet offsets; other matrix types go through MatSetValues.
#include <mpi.h>

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fem/model.hpp"
#include "fem/petsc_util.hpp"

namespace softdeca::fem {

/// Wall-time accumulators (s).
struct AssemblyTimes {
  double assembly = 0.0;
};

class Assembler {
 public:
  /// Builds the layout, the matrix (its nonzero pattern assembled once, with zeros) and the
  /// near-null space. `model` must
  /// outlive the assembler; its loads may change between calls, its mesh and DOF sets may not.
  Assembler(const ElasticModel& model, MPI_Comm comm);
  Assembler(const Assembler&) = delete;
  Assembler& operator=(const Assembler&) = delete;

  MPI_Comm comm() const { return comm_; }
  /// A new zero vector with the DOF layout (owned by the returned handle).
  VecHandle create_vector() const;
  /// The preallocated Hessian matrix (owned here; reused by every Hessian call).
  Mat matrix() const { return H_; }

  /// Characteristic force of the current model (N): k L, the mean element stiffness
  /// k = mean over tets of (|lambda| + 2 mu) V^(1/3) (N/mm, current materials, rest shapes) times
  /// the diagonal L of the mesh's bounding box (mm). A residual of size atol k L is what a typical
  /// element stiffness turns into a displacement of atol L (the solver's absolute tolerance).
  /// Computed from the whole model on every rank (the same for any number of ranks).
  double force_scale() const;

  /// E(u). Returns false if non-finite (outside a material's domain).
  bool energy(Vec u, double* E);
  /// g = dE/du with zeros at constrained DOFs. Returns false if non-finite.
  bool gradient(Vec u, Vec g);
  /// energy() and gradient() in one element pass (bitwise their values): E(u) into *E (returns
  /// false if non-finite), g, and *gradient_ok = whether g is finite. Not with a node-set term.
  bool energy_and_gradient(Vec u, double* E, Vec g, bool* gradient_ok);
  /// H = d2E/du2 (constrained rows/columns replaced by the scaled identity). False if non-finite.
  bool hessian(Vec u, Mat H);

  /// out = K_FD delta: the Hessian's free-row, constrained-column block times a change `delta`
  /// (3#V, model order; only constrained entries used) of the prescribed values. 0 at constrained
  /// rows. Used to lift a Dirichlet change into the interior (the load-step predictor).
  bool dirichlet_coupling(Vec u, const Eigen::VectorXd& delta, Vec out);

  /// Sets the constrained DOFs of u to model.prescribed_u.
  void apply_dirichlet(Vec u) const;

  /// Reaction force per Dirichlet set (N): sum over the set's DOFs of the unconstrained
  /// gradient dE/du (the force the support exerts on the body), as (set name -> per axis).
  std::map<std::string, Eigen::Vector3d> reactions(Vec u);

  /// Displacement in the model's node order on every rank: 3#V (constrained DOFs prescribed).
  Eigen::VectorXd gather(Vec u) const;
  /// Writes a model-ordered 3#V vector into u (every rank passes the same values).
  void scatter(const Eigen::VectorXd& values, Vec u) const;

  /// Per-tet det F (of the physical F = Ds Dm^-1, without rest-shape change) and energy density
  /// (N mm per reference mm^3 = MPa) in model tet order, on every rank.
  void tet_fields(Vec u, std::vector<double>* det_F, std::vector<double>* psi);
  /// min over tets of det F (all ranks).
  double min_det_F(Vec u);
  /// Number of tets with det F <= 0 (or non-finite) at u (collective).
  int inverted_tets(Vec u);

  /// The largest t in (0, 1] that model.node_term admits for the step u -> u + t du (its
  /// step_bound; 1 without a term). Constrained entries of du count as 0. Collective.
  double node_term_step_bound(Vec u, Vec du);
  /// model.node_term's state_problem at u (empty: admissible, or no term). Collective.
  std::string node_term_state_problem(Vec u);

  const AssemblyTimes& times() const { return times_; }
  /// Tets this rank counts once (energy, det F): over the ranks they sum to the mesh's tets.
  int num_local_tets() const { return static_cast<int>(counted_.size()); }
  /// Tets this rank evaluates for its rows of the gradient and Hessian (those touching a node it
  /// owns; the boundary tets of the partition are evaluated on both sides).
  int num_assembled_tets() const { return static_cast<int>(assembled_.size()); }
  /// Nodes (DOF blocks) this rank owns, and the other ranks' nodes whose positions it needs.
  int num_owned_nodes() const { return owned_end_ - owned_begin_; }
  int num_ghost_nodes() const { return static_cast<int>(local_nodes_.size()) - num_owned_nodes(); }

 private:
  void localize(Vec u);  // u -> x_local_ (positions of the nodes this rank touches)
  Mat34 element_positions(int local_tet) const;
  const TetShape& shape(int local_tet) const;
  double finish_energy(double local) const;
  void finish_gradient(Vec g, int& ok) const;
  void refresh_transformed_shapes();  // the rest-transformed shapes of every tet whose A_e changed

  const ElasticModel& model_;
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  int owned_begin_ = 0, owned_end_ = 0;   // owned node range (PETSc numbering)
  std::vector<int> node_to_petsc_;        // model node -> PETSc node
  std::vector<int> petsc_to_node_;
  std::vector<int> my_tets_;              // model tet ids this rank evaluates (ascending): local tet lt
  std::vector<int> assembled_;            // local tets touching an owned node (gradient, Hessian)
  std::vector<int> counted_;              // local tets counted here once (energy, det F, fields)
  static constexpr std::uint8_t kAssembledTet = 1, kCountedTet = 2;
  std::vector<std::uint8_t> tet_role_;    // per my tet: kAssembledTet | kCountedTet
  std::vector<int> local_nodes_;          // model node ids whose positions this rank needs
  std::vector<int> node_to_local_;        // model node -> index in local_nodes_ or -1
  std::vector<TetShape> shapes_;          // per my tet, reference shape
  // Per my tet, the shape with its rest transform A_e (Dm^-1 A^-1, V det A) and the A_e it was
  // computed from (compared bitwise at every localize(): an effect may change A_e between any
  // two evaluations, and the inverse and determinant cost more than the comparison).
  std::vector<TetShape> transformed_shapes_;
  std::vector<Mat3> transformed_from_;
  std::vector<char> constrained_;         // per model DOF
  std::vector<std::uint16_t> constrained_mask_;  // per my tet: bit 3a+k set where DOF k of node a is constrained
  Eigen::VectorXd x_local_;               // 3 * #local_nodes current positions
  double dirichlet_diagonal_ = 1.0;
  VecHandle u_local_;                     // sequential, 3 * #local_nodes
  VecScatterHandle to_local_;
  MatHandle H_;
  AssemblyTimes times_;
  // The nonzero pattern (every element block, every owned diagonal) inserted as zeros in the
  // constructor: later assemblies only add values, so neither an element outside its material's
  // domain nor an exception can shrink it, and on one rank every Hessian takes the fast path.
  void assemble_pattern();
  /// Adds element matrix Ke (12 by 12, node-major) of local tet `lt` into H's owned rows with
  /// MatSetValues (the rows of other ranks' nodes are left to them).
  void insert_element(Mat H, int lt, const Mat12& Ke);
  bool owns(int petsc_node) const { return petsc_node >= owned_begin_ && petsc_node < owned_end_; }
  /// Adds a local tet's 12-vector into the owned entries of a vector's local array `a`, skipping
  /// constrained DOFs unless `constrained_too`.
  void add_owned(PetscScalar* a, int lt, const Vec12& v, bool constrained_too) const;
  // CSR fast path (SeqAIJ, or MPIAIJ's two SeqAIJ parts): per tet and node pair (a, b) with pa
  // owned, the index of column 3 pb in row 3 pa's CSR pattern (the same for all 3 rows of a
  // node) in the diagonal part (>= 0) or the off-diagonal part (-2 - index), -1 for rows of
  // another rank; Hessians add into the value arrays directly instead of searching rows in
  // MatSetValues (the same sums in the same order).
  bool setup_csr_offsets();
  /// The CSR parts of H_ (diagonal part; off-diagonal part or null on one rank).
  void csr_parts(Mat* diag, Mat* offdiag) const;
  /// Tangent of local tet `lt` with the rows and columns of constrained dofs zeroed (their
  /// equations u = prescribed live on the diagonal). False when the element is outside its
  /// material's domain or its tangent is not finite.
  bool constrained_element_tangent(int lt, ElementEval& ev) const;
  bool csr_ready_ = false;
  std::vector<int> csr_offsets_;      // 16 per local tet
  std::vector<PetscInt> csr_rowptr_;  // CSR row starts of the diagonal part (copy)
  std::vector<PetscInt> csr_rowptr_off_;  // and of the off-diagonal part (empty on one rank)
  std::vector<int> constrained_diag_; // value-array position of each constrained owned DOF's diagonal
  std::vector<std::pair<int, int>> free_diag_;  // (value-array position, model node) of each free owned DOF's diagonal
  /// True when the model has the lumped mass term (model.hpp); std::invalid_argument on bad sizes.
  /// Whether the model has the stiffness-proportional damping term (and checks its sizes).
  bool has_damping_term() const;
  /// Adds the damping term of local tet `lt` at positions `x` (its 12 DOFs) to an element's
  /// energy (kEnergy), gradient (kStress) and/or Hessian (kTangent): with d = u_e - uv_e,
  /// 1/2 w d^T D_e d, w D_e d, w D_e.
  void add_damping_term(int lt, const Mat34& x, int needs, ElementEval& ev) const;
  /// Global block pairs (PETSc node ids, both orders) of model.node_term's coupled_pairs.
  std::vector<std::pair<int, int>> node_term_block_pairs() const;
  /// Positions of model.node_term's nodes (3n) from x_local_ (rank 0, after localize()).
  Eigen::VectorXd node_term_positions() const;
  /// Adds model.node_term (rank 0) to *E / g / H; see assembly.cpp.
  bool add_node_term(double* E, Vec g, Mat H, std::string* error);
  bool has_inertia_term() const;
  /// This rank's share of that term at the localized positions.
  double inertia_energy() const;
};

}  // namespace softdeca::fem
