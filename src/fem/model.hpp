#pragma once
// What the FEM solves: a P1 tet mesh, a material per tet, Dirichlet-constrained DOFs,
// nodal external forces and optional per-tet rest-shape changes. Plain data, shared by every
// rank of the solving communicator (each rank holds the whole model; it assembles its own tets).
//
// Total energy minimised (u = displacement, x = X + u):
//   E(u) = sum_e det(A_e) V_e Psi_e(F_e A_e^-1) - f_ext . u + 1/2 sum_a q_a |u_a - ubar_a|^2
// with u_d = prescribed_u[d] for every constrained DOF d. The last sum (free DOFs only; empty
// inertia_weight = none) is the lumped mass term of a time step's incremental potential
// (fem/time_integration.hpp): q_a = m_a c / h^2, ubar the predicted displacement. A time step
// with stiffness-proportional damping adds 1/2 w sum_e (u_e - uv_e)^T D_e (u_e - uv_e) (every
// tet's 12 DOFs; D_e = damping_matrix[e], w = damping_weight, uv = damping_target; zero w = none).
// A node-set term (node_term: the contact barrier) adds its energy of the positions of its nodes.
#include <Eigen/Core>

#include <Eigen/SparseCore>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh.hpp"
#include "fem/elements.hpp"
#include "fem/material.hpp"

namespace softdeca::fem {

/// A named set of constrained DOFs; dof = 3 * node + component (0 = x, 1 = y, 2 = z).
struct DirichletSet {
  std::string name;
  std::vector<int> dofs;
};

/// An energy term on a fixed set of nodes that couples nodes of different tets (the contact
/// barrier, fem/contact.hpp), with a limit on the Newton steps it admits. The assembler evaluates
/// it once (on rank 0) from the current positions of its nodes, zeroes its rows and columns at
/// constrained DOFs, and preallocates the Hessian blocks of coupled_pairs(); the solver scales
/// every Newton direction (and predictor step) by step_bound() and rejects a start where
/// state_problem() is not empty.
class NodeSetTerm {
 public:
  virtual ~NodeSetTerm() = default;
  /// Model node ids the term reads (distinct); fixed after setup. Positions below are 3n,
  /// node-major in this order.
  virtual const std::vector<int>& nodes() const = 0;
  /// Pairs (i, j), i <= j, of indices into nodes() whose Hessian block may ever be nonzero.
  virtual std::vector<std::pair<int, int>> coupled_pairs() const = 0;
  /// Adds the energy to *E and, where given, its gradient to *g (3n) and its Hessian (3n by 3n,
  /// PSD) to *H as triplets. False if x is outside the term's domain (a contact distance <= 0).
  virtual bool evaluate(const Eigen::VectorXd& x, double* E, Eigen::VectorXd* g,
                        std::vector<Eigen::Triplet<double>>* H) = 0;
  /// Largest t in (0, 1] such that no state x + t' dx, 0 <= t' <= t, is outside the domain.
  virtual double step_bound(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) = 0;
  /// Why x is no admissible state (empty if it is), e.g. a self-intersecting contact surface.
  virtual std::string state_problem(const Eigen::VectorXd& x) = 0;
};

struct ElasticModel {
  TetMesh mesh;                          ///< reference configuration X (mm); T positively oriented
  std::vector<MaterialPtr> materials;    ///< distinct materials
  std::vector<int> tet_material;         ///< #T, index into `materials`
  std::vector<Mat3> rest_transform;      ///< empty, or #T rest-shape changes A_e (det > 0)
  std::vector<DirichletSet> dirichlet;   ///< constrained DOFs (fixed structure after setup)
  Eigen::VectorXd prescribed_u;          ///< 3#V, current values of constrained DOFs (others unused)
  Eigen::VectorXd external_force;        ///< 3#V, current nodal external forces (N); empty = none
  Eigen::VectorXd inertia_weight;        ///< #V, q_a of the lumped quadratic term (N/mm); empty = none
  Eigen::VectorXd inertia_target;        ///< 3#V, its target displacement ubar (mm), with inertia_weight
  std::vector<Mat12> damping_matrix;     ///< #T element matrices D_e (N/mm) of the damping term, with damping_weight
  double damping_weight = 0.0;           ///< w of the damping term (dimensionless); 0 = none
  Eigen::VectorXd damping_target;        ///< 3#V, its target displacement uv (mm), with damping_weight
  bool project_psd = false;              ///< clamp each element tangent to PSD
  /// Set before the Assembler is built (effect "contact"); null = none.
  std::shared_ptr<NodeSetTerm> node_term;

  int num_dofs() const { return 3 * mesh.num_nodes(); }
};

/// Sets the model's loads for load parameter s in [0, 1] (pseudo-time of the continuation):
/// prescribed_u, external_force, rest_transform. Called before every load step.
using LoadFunction = std::function<void(double s, ElasticModel& model)>;

/// The default load path: prescribed displacements and external forces at s = 1, scaled by s.
struct ScaledLoads {
  Eigen::VectorXd prescribed_u_full;    ///< 3#V
  Eigen::VectorXd external_force_full;  ///< 3#V or empty
  void operator()(double s, ElasticModel& model) const {
    model.prescribed_u = s * prescribed_u_full;
    if (external_force_full.size()) model.external_force = s * external_force_full;
  }
};

/// Lumped nodal gravity forces (N): each tet gives rho V g / 4 to each of its nodes.
///   g  acceleration (mm/s^2).  Returns 3#V.
Eigen::VectorXd gravity_forces(const ElasticModel& model, const Eigen::Vector3d& g);

/// Nodal forces (N) of a dead-load traction t (MPa) on reference triangles F (#F by 3), one
/// third of t * area to each corner. Returns 3#V.
Eigen::VectorXd traction_forces(const TetMesh& mesh, const RowMatX3i& faces, const Eigen::Vector3d& t);

/// While alive, `model.materials` are the materials without the opt-in inversion barrier
/// (materials/registry.hpp without_inversion_barrier); the destructor puts the barrier back. What
/// for: the Newton stop test's reference residual (nonlinear_solver.cpp), which the barrier's
/// forces at a start with nearly flat tets would inflate by orders of magnitude (L4-K2 jawOpen's
/// partial warm start: 5.5e5 N against the stable neo-Hookean's 94.5 N), stopping Newton far from
/// the equilibrium. Without the barrier in the model it changes nothing.
class WithoutInversionBarrier {
 public:
  explicit WithoutInversionBarrier(ElasticModel& model);
  ~WithoutInversionBarrier();
  WithoutInversionBarrier(const WithoutInversionBarrier&) = delete;
  WithoutInversionBarrier& operator=(const WithoutInversionBarrier&) = delete;

 private:
  ElasticModel& model_;
  std::vector<MaterialPtr> with_barrier_;  ///< the model's own materials (empty: none had the barrier)
};

/// Whether any of the model's materials has the inversion barrier.
bool has_inversion_barrier(const ElasticModel& model);

/// Orients every tet positively (swaps two nodes if det < 0); throws InputError(source, "tets")
/// naming the first degenerate tet (|V| <= tol * mean |V|).
void orient_tets(TetMesh& mesh, const std::string& source, double tol = 1e-12);

}  // namespace softdeca::fem
