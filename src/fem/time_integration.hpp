#pragma once
// Implicit time integration of M a + alpha M v + grad W(x) = f_ext as incremental potentials,
// each step one minimisation (SNES) of the model's energy (model.hpp) with a lumped mass term.
//
// Every scheme here writes the new velocity and acceleration as affine functions of the new
// position x (n: the last step, h the time step, all per DOF):
//   v_{n+1} = c_v (x - xv),   a_{n+1} = c_a (x - xa)
//   euler    (implicit Euler, order 1):  c_v = 1/h,      xv = x_n
//                                        c_a = 1/h^2,    xa = x_n + h v_n
//   bdf2     (order 2; its first step is an Euler step):
//                                        c_v = 3/(2h),   xv = (4 x_n - x_{n-1}) / 3
//                                        c_a = 9/(4h^2), xa = xv + 2h/9 (4 v_n - v_{n-1})
//   newmark  (beta = 1/4, gamma = 1/2: average acceleration, trapezoidal, order 2):
//                                        c_v = 2/h,      xv = x_n + h/2 v_n
//                                        c_a = 4/h^2,    xa = x_n + h v_n + h^2/4 a_n
// The equation of motion with Rayleigh damping C = alpha M + beta K_0 (mass- and
// stiffness-proportional; K_0 the stiffness at rest, see rest_stiffness_matrices),
//   M c_a (x - xa) + alpha M c_v (x - xv) + beta K_0 c_v (x - xv) + grad W(x) - f_ext = 0,
// is the stationarity condition of the incremental potential
//   E(x) = W(x) - f_ext . u + 1/2 sum_a q_a |x_a - xbar_a|^2 + 1/2 beta c_v (x - xv)^T K_0 (x - xv),
//   q_a = m_a (c_a + alpha c_v),  xbar = (c_a xa + alpha c_v xv) / (c_a + alpha c_v),
// so one step is one minimisation by the existing solver, with the terms in the assembler
// (ElasticModel::inertia_weight / inertia_target: lumped, diagonal; damping_matrix (K_0 per
// tet) / damping_weight (beta c_v) / damping_target (xv): per element). m_a = sum over the tets
// at node a of rho_e c_e V_e / 4 (lumped; c_e the tet's tissue share, 1 but on a head). Both damping terms dissipate: the damping force's power
// v^T C v >= 0 (K_0 is PSD). Steps are uniform
// (bdf2 and newmark assume the same h as the last step). Positions enter as displacements
// u = x - X (the same affine relations). Dirichlet DOFs get no term (their motion is prescribed).
#include <Eigen/Core>

#include <string>
#include <vector>

#include "fem/model.hpp"

namespace softdeca::fem {

enum class TimeScheme { kImplicitEuler, kBdf2, kNewmark };

/// "euler", "bdf2", "newmark" (scene key inertia.scheme).
const std::vector<std::string>& time_scheme_names();
/// The scheme of a name of time_scheme_names(); std::invalid_argument otherwise (parsers check first).
TimeScheme time_scheme_from_name(const std::string& name);
const char* time_scheme_name(TimeScheme s);

/// Lumped nodal masses (t): m_a = sum over the tets at node a of rho_e c_e V_e / 4, rho_e the
/// density of the tet's material (t/mm^3), c_e = tet_share[e] in [0, 1] the share of the tet
/// that is tissue (a head: inside the skin, effects' inside_skin_shares), 1 for every tet when
/// tet_share is empty. Returns #V; std::invalid_argument for a share list of another length.
Eigen::VectorXd lumped_node_masses(const ElasticModel& model, const std::vector<double>& tet_share = {});

/// Element stiffness matrices at rest, K_0 = sum_e K_e (N/mm), for stiffness-proportional
/// damping: K_e = V_e B_e^T (dP/dF at F = I) B_e, each tet's material at its reference shape
/// (no rest-shape change: the passive tissue), its 9x9 tangent clamped to PSD. Returns #T 12x12.
std::vector<Mat12> rest_stiffness_matrices(const ElasticModel& model);

class TimeIntegrator {
 public:
  /// h > 0 (s), damping alpha >= 0 (1/s, mass-proportional), stiffness_damping beta >= 0 (s,
  /// stiffness-proportional); std::invalid_argument otherwise.
  TimeIntegrator(TimeScheme scheme, double h, double damping, double stiffness_damping = 0.0);

  /// The initial state: displacement u0 (3#V), at rest (v = 0) and with acceleration a0 (3#V;
  /// empty: 0, right for a static equilibrium under the first step's loads). Newmark uses a0:
  /// a start that is not in equilibrium (a release) needs a0 = -M^-1 grad E(u0) for order 2.
  void start(const Eigen::VectorXd& u0, const Eigen::VectorXd& a0 = {});
  bool started() const { return steps_ >= 0; }
  /// Forgets the state (started() is false again).
  void reset();

  /// Writes the next step's lumped mass term into `model` (inertia_weight #V, inertia_target
  /// 3#V displacement xbar - X) for masses `node_mass` (#V, t), and with beta > 0 the stiffness
  /// damping's weight beta c_v and target xv (damping_weight, damping_target; the caller sets
  /// damping_matrix = rest_stiffness_matrices once per model). Needs started().
  void set_step_term(const Eigen::VectorXd& node_mass, ElasticModel& model) const;
  /// Accepts the step's solution u_{n+1} (3#V): new velocity, acceleration and history.
  void advance(const Eigen::VectorXd& u_new);

  double time_step() const { return h_; }
  TimeScheme scheme() const { return scheme_; }
  double damping() const { return damping_; }
  double stiffness_damping() const { return stiffness_damping_; }
  int steps() const { return steps_; }  ///< steps taken since start() (-1 before)
  const Eigen::VectorXd& displacement() const { return u_; }
  const Eigen::VectorXd& velocity() const { return v_; }         ///< 3#V (mm/s)
  const Eigen::VectorXd& acceleration() const { return a_; }     ///< 3#V (mm/s^2)
  /// 1/2 sum_a m_a |v_a|^2 (N mm = mJ) for masses `node_mass` (#V, t).
  double kinetic_energy(const Eigen::VectorXd& node_mass) const;

 private:
  /// c_v, xv, c_a, xa of the next step (the header's table), xv and xa as displacements.
  struct Relations {
    double c_v = 0, c_a = 0;
    Eigen::VectorXd xv, xa;
  };
  Relations relations() const;

  TimeScheme scheme_;
  double h_, damping_, stiffness_damping_;
  int steps_ = -1;
  Eigen::VectorXd u_, v_, a_;  // state at step n
  Eigen::VectorXd u_prev_, v_prev_;  // step n - 1 (bdf2)
};

}  // namespace softdeca::fem
