// Implicit Euler, BDF2 and Newmark steps as incremental potentials (time_integration.hpp).
#include "fem/time_integration.hpp"

#include <string>

#include <cmath>
#include <stdexcept>

namespace softdeca::fem {

const std::vector<std::string>& time_scheme_names() {
  static const std::vector<std::string> names = {"euler", "bdf2", "newmark"};
  return names;
}

TimeScheme time_scheme_from_name(const std::string& name) {
  if (name == "euler") return TimeScheme::kImplicitEuler;
  if (name == "bdf2") return TimeScheme::kBdf2;
  if (name == "newmark") return TimeScheme::kNewmark;
  throw std::invalid_argument("unknown time scheme '" + name + "'");
}

const char* time_scheme_name(TimeScheme s) {
  switch (s) {
    case TimeScheme::kImplicitEuler: return "euler";
    case TimeScheme::kBdf2: return "bdf2";
    case TimeScheme::kNewmark: return "newmark";
  }
  return "?";
}

Eigen::VectorXd lumped_node_masses(const ElasticModel& model, const std::vector<double>& tet_share) {
  const TetMesh& m = model.mesh;
  if (!tet_share.empty() && tet_share.size() != static_cast<std::size_t>(m.num_tets()))
    throw std::invalid_argument("lumped_node_masses: " + std::to_string(tet_share.size()) + " tet shares for " +
                                std::to_string(m.num_tets()) + " tets");
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(m.num_nodes());
  for (int t = 0; t < m.num_tets(); ++t) {
    const double V = std::abs(tet_signed_volume(m.V.row(m.T(t, 0)), m.V.row(m.T(t, 1)), m.V.row(m.T(t, 2)),
                                                m.V.row(m.T(t, 3))));
    const double share = tet_share.empty() ? 1.0 : tet_share[static_cast<std::size_t>(t)];
    const double rho = model.materials[model.tet_material[t]]->density();
    for (int a = 0; a < 4; ++a) mass[m.T(t, a)] += 0.25 * rho * share * V;
  }
  return mass;
}

std::vector<Mat12> rest_stiffness_matrices(const ElasticModel& model) {
  const TetMesh& m = model.mesh;
  std::vector<Mat12> K(static_cast<std::size_t>(m.num_tets()));
  ElementEval ev;
  for (int t = 0; t < m.num_tets(); ++t) {
    Mat34 X;
    for (int a = 0; a < 4; ++a) X.col(a) = m.V.row(m.T(t, a)).transpose();
    // x = X: F = I, where every admissible material's tangent is defined.
    if (!p1_element_eval(*model.materials[model.tet_material[t]], p1_shape(X), X, kTangent, true, ev))
      throw std::invalid_argument("rest_stiffness_matrices: tet " + std::to_string(t) + " has no tangent at rest");
    K[t] = ev.hessian;
  }
  return K;
}

TimeIntegrator::TimeIntegrator(TimeScheme scheme, double h, double damping, double stiffness_damping)
    : scheme_(scheme), h_(h), damping_(damping), stiffness_damping_(stiffness_damping) {
  if (!(h > 0.0) || !std::isfinite(h)) throw std::invalid_argument("TimeIntegrator: time step must be finite and > 0");
  if (!(damping >= 0.0) || !std::isfinite(damping)) throw std::invalid_argument("TimeIntegrator: damping must be finite and >= 0");
  if (!(stiffness_damping >= 0.0) || !std::isfinite(stiffness_damping))
    throw std::invalid_argument("TimeIntegrator: stiffness_damping must be finite and >= 0");
}

void TimeIntegrator::start(const Eigen::VectorXd& u0, const Eigen::VectorXd& a0) {
  if (a0.size() != 0 && a0.size() != u0.size()) throw std::invalid_argument("TimeIntegrator::start: a0 must be empty or 3#V");
  u_ = u0;
  v_ = Eigen::VectorXd::Zero(u0.size());
  a_ = a0.size() ? a0 : Eigen::VectorXd::Zero(u0.size());
  u_prev_.resize(0);
  v_prev_.resize(0);
  steps_ = 0;
}

void TimeIntegrator::reset() {
  steps_ = -1;
  u_.resize(0), v_.resize(0), a_.resize(0), u_prev_.resize(0), v_prev_.resize(0);
}

TimeIntegrator::Relations TimeIntegrator::relations() const {
  if (!started()) throw std::logic_error("TimeIntegrator: start() first");
  const double h = h_;
  Relations r;
  // BDF2 needs x_{n-1}, v_{n-1}: its first step is an implicit Euler step.
  const TimeScheme s = scheme_ == TimeScheme::kBdf2 && u_prev_.size() == 0 ? TimeScheme::kImplicitEuler : scheme_;
  switch (s) {
    case TimeScheme::kImplicitEuler:  // v = (x - x_n)/h, a = (v - v_n)/h
      r.c_v = 1.0 / h, r.xv = u_;
      r.c_a = 1.0 / (h * h), r.xa = u_ + h * v_;
      break;
    case TimeScheme::kBdf2:  // v = (3x - 4x_n + x_{n-1})/(2h), a = (3v - 4v_n + v_{n-1})/(2h)
      r.c_v = 1.5 / h, r.xv = (4.0 * u_ - u_prev_) / 3.0;
      r.c_a = 9.0 / (4.0 * h * h), r.xa = r.xv + (2.0 * h / 9.0) * (4.0 * v_ - v_prev_);
      break;
    case TimeScheme::kNewmark:  // x = x_n + h v_n + h^2/4 (a_n + a), v = v_n + h/2 (a_n + a)
      r.c_v = 2.0 / h, r.xv = u_ + 0.5 * h * v_;
      r.c_a = 4.0 / (h * h), r.xa = u_ + h * v_ + 0.25 * h * h * a_;
      break;
  }
  return r;
}

void TimeIntegrator::set_step_term(const Eigen::VectorXd& node_mass, ElasticModel& model) const {
  const Relations r = relations();
  // q_a = m_a (c_a + alpha c_v), xbar = (c_a xa + alpha c_v xv) / (c_a + alpha c_v)
  const double c = r.c_a + damping_ * r.c_v;
  model.inertia_weight = c * node_mass;
  model.inertia_target = (r.c_a * r.xa + damping_ * r.c_v * r.xv) / c;
  // 1/2 beta c_v (u - xv)^T K_0 (u - xv): its gradient beta K_0 v is the stiffness damping force.
  model.damping_weight = stiffness_damping_ * r.c_v;
  if (stiffness_damping_ > 0.0) model.damping_target = r.xv;
  else model.damping_target.resize(0);
}

void TimeIntegrator::advance(const Eigen::VectorXd& u_new) {
  const Relations r = relations();
  Eigen::VectorXd v = r.c_v * (u_new - r.xv);
  Eigen::VectorXd a = r.c_a * (u_new - r.xa);
  u_prev_ = std::move(u_);
  v_prev_ = std::move(v_);
  u_ = u_new;
  v_ = std::move(v);
  a_ = std::move(a);
  ++steps_;
}

double TimeIntegrator::kinetic_energy(const Eigen::VectorXd& node_mass) const {
  double k = 0.0;
  for (Eigen::Index n = 0; n < node_mass.size(); ++n) k += 0.5 * node_mass[n] * v_.segment<3>(3 * n).squaredNorm();
  return k;
}

}  // namespace softdeca::fem
