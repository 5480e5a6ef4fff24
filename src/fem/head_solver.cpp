#include "fem/head_solver.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "fem/effects/effect.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem/petsc_util.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

struct HeadSolver::Impl {
  lhm::HeadModel head;
  ElasticModel model;
  HeadProblem problem;
  std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> effects;
  std::vector<std::string> names;
  std::unique_ptr<NonlinearSolver> solver;
  bool rest_transforms = false;
  double build_seconds = 0.0;

  Impl(const lhm::HeadModel& m, MPI_Comm comm) : head(m), problem{head, model, comm, {}, {}} {}
};

namespace {

/// Checks what the FEM needs from a head model; InputError otherwise.
void validate_head(const lhm::HeadModel& h) {
  const auto& t = h.tets;
  const Eigen::Index N = t.mesh.V.rows(), T = t.mesh.T.rows();
  if (N == 0 || T == 0) throw InputError("model", "tets", "the head model has no tetrahedra");
  if (t.region.size() != T || t.muscle.size() != T)
    throw InputError("model", "tets/region", "region and muscle labels must have one entry per tet");
  if (t.node_class.size() != N) throw InputError("model", "tets/node_class", "one entry per node expected");
  if (h.embedding.tet.size() != h.skin.V.rows() || h.embedding.bary.rows() != h.skin.V.rows())
    throw InputError("model", "embedding", "one embedding entry per skin vertex expected");
  if (!t.mesh.V.allFinite()) throw InputError("model", "tets/V", "non-finite node coordinates");
  if ((t.node_class.array() != lhm::kFreeNode).count() == 0)
    throw InputError("model", "tets/node_class", "no skull-wrap nodes: the head would float");
}

}  // namespace

HeadSolver::HeadSolver(const lhm::HeadModel& model, const std::vector<std::string>& effects, MPI_Comm comm,
                       const std::string& source, const SkullConstraintOptions& skull) {
  Timer timer;
  auto fx = make_effects(effects, source);  // bad names fail before any work
  validate_head(model);
  ensure_petsc_initialized();
  impl_ = std::make_unique<Impl>(model, comm);
  Impl& I = *impl_;
  I.effects = std::move(fx);
  for (const auto& e : I.effects) {
    I.names.push_back(e.first);
    I.rest_transforms = I.rest_transforms || e.second->uses_rest_transform();
  }
  I.model.mesh = I.head.tets.mesh;
  const int N = I.model.mesh.num_nodes();
  I.problem.skull = build_skull_constraints(I.head, skull, source);
  DirichletSet cranium{"cranium", {}}, mandible{"mandible", {}};
  for (int n = 0; n < N; ++n) {
    const int c = I.problem.skull.node_class[n];
    if (c == lhm::kFreeNode) continue;
    (c == lhm::kMandibleNode ? I.problem.mandible_nodes : I.problem.cranium_nodes).push_back(n);
    auto& set = c == lhm::kMandibleNode ? mandible : cranium;
    for (int k = 0; k < 3; ++k) set.dofs.push_back(3 * n + k);
  }
  I.model.dirichlet = {cranium, mandible};
  I.model.prescribed_u = Eigen::VectorXd::Zero(3 * N);
  for (auto& e : I.effects) e.second->build(I.problem);
  I.solver = std::make_unique<NonlinearSolver>(I.model, comm);
  I.build_seconds = timer.seconds();
}

HeadSolver::~HeadSolver() = default;

SampleResult HeadSolver::solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                               const SolveControls& controls) {
  Impl& I = *impl_;
  for (double w : weights)
    if (!std::isfinite(w)) throw InputError("weights", "", "non-finite blendshape weight");
  const SampleSetup setup{materials, weights};
  for (auto& e : I.effects) e.second->begin_sample(I.problem, setup);
  const int T = I.model.mesh.num_tets();
  LoadFunction load = [&I, T](double s, ElasticModel& m) {
    m.prescribed_u.setZero();
    if (m.external_force.size()) m.external_force.setZero();
    if (I.rest_transforms) m.rest_transform.assign(static_cast<std::size_t>(T), Mat3::Identity());
    for (auto& e : I.effects) e.second->apply(s, I.problem);
  };
  I.solver->reset();
  SampleResult r;
  r.stats = I.solver->solve(load, controls);
  r.skin = skin_from_nodes(node_positions());
  r.linear = lhm::linear_rig(I.head, weights);
  return r;
}

void HeadSolver::set_project_psd(bool on) { impl_->model.project_psd = on; }

RowMatX3d HeadSolver::node_positions() const {
  const Eigen::VectorXd u = impl_->solver->assembler().gather(impl_->solver->displacement());
  return impl_->model.mesh.V + Eigen::Map<const RowMatX3d>(u.data(), impl_->model.mesh.num_nodes(), 3);
}

void HeadSolver::tet_fields(std::vector<double>* det_F, std::vector<double>* psi) const {
  impl_->solver->assembler().tet_fields(impl_->solver->displacement(), det_F, psi);
}

double HeadSolver::fat_volume(const RowMatX3d& X) const {
  const auto& T = impl_->model.mesh.T;
  double v = 0.0;
  for (Eigen::Index e = 0; e < T.rows(); ++e)
    if (impl_->head.tets.region[e] == lhm::kFat)
      v += tet_signed_volume(X.row(T(e, 0)), X.row(T(e, 1)), X.row(T(e, 2)), X.row(T(e, 3)));
  return v;
}

RowMatX3d HeadSolver::skin_from_nodes(const RowMatX3d& X) const {
  const auto& h = impl_->head;
  const auto& T = h.tets.mesh.T;
  RowMatX3d skin = h.skin.V;
  for (Eigen::Index s = 0; s < skin.rows(); ++s) {
    const int e = h.embedding.tet[s];
    for (int a = 0; a < 4; ++a)
      skin.row(s) += h.embedding.bary(s, a) * (X.row(T(e, a)) - h.tets.mesh.V.row(T(e, a)));
  }
  return skin;
}

const lhm::HeadModel& HeadSolver::head() const { return impl_->head; }
const SkullConstraints& HeadSolver::skull() const { return impl_->problem.skull; }
const std::vector<std::string>& HeadSolver::effect_names() const { return impl_->names; }
double HeadSolver::build_seconds() const { return impl_->build_seconds; }

Json HeadSolver::report() const {
  Json j;
  j["effects"] = impl_->names;
  j["build_seconds"] = impl_->build_seconds;
  j["skull"] = impl_->problem.skull.to_json();
  for (const auto& e : impl_->effects) {
    Json r = e.second->report();
    if (!r.empty()) j[e.first] = r;
  }
  return j;
}

}  // namespace softdeca::fem
