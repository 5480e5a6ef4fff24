#include "fem/head_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "fem/activation.hpp"
#include "fem/contact.hpp"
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
  /// The muscles effect's activation extensions u_i (null without that effect): warm start, detail layer.
  std::shared_ptr<const NodeExtensions> extensions;
  bool skin_detail = true;
  std::vector<std::vector<int>> node_neighbours;  ///< per node: the nodes sharing a tet with it (untangle_start)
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
  SkullConstraintOptions held = skull;  // an effect may hold the lips' drum unless the scene says otherwise
  for (const auto& e : I.effects) {
    I.names.push_back(e.first);
    I.rest_transforms = I.rest_transforms || e.second->uses_rest_transform();
    if (!skull.lip_release && e.second->holds_lip_drum()) held.lip_release = 0.0;
  }
  I.model.mesh = I.head.tets.mesh;
  const int N = I.model.mesh.num_nodes();
  I.problem.skull = build_skull_constraints(I.head, held, source);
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
  // The muscles effect's activation data registered its extensions (activation.hpp).
  if (std::find(I.names.begin(), I.names.end(), "muscles") != I.names.end())
    I.extensions = find_node_extensions(activation_model_hash(I.head, I.problem.skull));
  I.solver = std::make_unique<NonlinearSolver>(I.model, comm);
  I.node_neighbours.assign(static_cast<std::size_t>(N), {});
  for (Eigen::Index e = 0; e < I.model.mesh.T.rows(); ++e)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        if (a != b) I.node_neighbours[static_cast<std::size_t>(I.model.mesh.T(e, a))].push_back(I.model.mesh.T(e, b));
  for (auto& nb : I.node_neighbours) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }
  I.build_seconds = timer.seconds();
}

HeadSolver::~HeadSolver() = default;

namespace {

/// sum_i w_i u_i as a 3#N displacement (node-major, the model's DOF order).
Eigen::VectorXd blended_extension(const NodeExtensions& u, const std::array<double, 52>& w) {
  RowMatX3d sum = RowMatX3d::Zero(u[0].rows(), 3);
  for (std::size_t i = 0; i < 52; ++i)
    if (w[i] != 0.0) sum += w[i] * u[i];
  return Eigen::Map<const Eigen::VectorXd>(sum.data(), sum.size());
}

/// Signed-volume test of every tet at X + u (u: 3#N displacement): the inverted ones (6V <= 0).
std::vector<int> inverted_at(const TetMesh& mesh, const Eigen::VectorXd& u) {
  std::vector<int> out;
  auto x = [&](int n) { return Eigen::Vector3d(mesh.V.row(n).transpose() + u.segment<3>(3 * n)); };
  for (Eigen::Index e = 0; e < mesh.T.rows(); ++e) {
    const Eigen::Vector3d a = x(mesh.T(e, 0));
    const double v6 = (x(mesh.T(e, 1)) - a).dot((x(mesh.T(e, 2)) - a).cross(x(mesh.T(e, 3)) - a));
    if (!(v6 > 0.0)) out.push_back(static_cast<int>(e));
  }
  return out;
}

/// Rings the untangling may grow by (untangle_start): 8 (2 before issue 9's partial warm start;
/// measured: jawOpen=1 + jawLeft=1 at L3-K1 keeps 1 inverted tet with 2, none with 8);
/// -softdeca_untangle_rings overrides it.
int untangle_rings() {
  PetscInt n = 8;
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetInt(nullptr, nullptr, "-softdeca_untangle_rings", &n, &set));
  return static_cast<int>(std::max<PetscInt>(n, 0));
}

/// Untangles a start that inverts a few tets (the harmonic extension folds thin tissue under a
/// large skin motion): each pass gives the free nodes of the inverted tets the mean displacement
/// of their tet neighbours (Jacobi); when a pass does not lower the count the smoothed region
/// grows by one ring (at most `max_rings`). Keeps the state with the fewest inverted tets; stops
/// at none or after `max_passes` passes. Returns the number of tets inverted before.
int untangle_start(const TetMesh& mesh, const std::vector<std::vector<int>>& neighbours, const Eigen::VectorXi& node_class,
                   Eigen::VectorXd& u, int max_passes = 100, int max_rings = untangle_rings()) {
  std::vector<int> bad = inverted_at(mesh, u);
  const int before = static_cast<int>(bad.size());
  Eigen::VectorXd best = u;
  std::size_t fewest = bad.size();
  int rings = 0;
  for (int pass = 0; pass < max_passes && !bad.empty(); ++pass) {
    std::vector<char> smooth(static_cast<std::size_t>(mesh.V.rows()), 0);
    for (int e : bad)
      for (int k = 0; k < 4; ++k) smooth[static_cast<std::size_t>(mesh.T(e, k))] = 1;
    for (int r = 0; r < rings; ++r) {
      std::vector<char> grown = smooth;
      for (std::size_t n = 0; n < smooth.size(); ++n)
        if (smooth[n])
          for (int m : neighbours[n]) grown[static_cast<std::size_t>(m)] = 1;
      smooth.swap(grown);
    }
    const Eigen::VectorXd old = u;
    for (std::size_t n = 0; n < smooth.size(); ++n) {
      if (!smooth[n] || node_class[static_cast<Eigen::Index>(n)] != lhm::kFreeNode || neighbours[n].empty()) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int m : neighbours[n]) mean += old.segment<3>(3 * m);
      u.segment<3>(3 * static_cast<Eigen::Index>(n)) = mean / static_cast<double>(neighbours[n].size());
    }
    bad = inverted_at(mesh, u);
    if (bad.size() < fewest) {
      fewest = bad.size();
      best = u;
    } else if (rings < max_rings) {
      ++rings;
    }
  }
  u = best;
  return before;
}

/// Bisection steps of the partial warm start (largest_admissible_fraction); 0 switches it off
/// (the full warm start or the rest continuation, as before). -softdeca_partial_warm_steps overrides it.
int partial_warm_steps() {
  PetscInt n = 5;
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetInt(nullptr, nullptr, "-softdeca_partial_warm_steps", &n, &set));
  return static_cast<int>(std::max<PetscInt>(n, 0));
}

/// Whether a partial warm start whose one continuation step fails is relaxed at its jaw fraction
/// first (HeadSolver::solve; -softdeca_partial_relax 0: cut back from the start, as before), and
/// the Newton tolerance of that relaxation, relative to the start's residual: an intermediate
/// state, the continuation after it solves to the sample's tolerance (measured, demo sweep
/// jawOpen 0.8, classic NH: 1e-2 12-13 Newton its in all, the sample's own rtol 15-19, the same
/// state; -softdeca_partial_relax_rtol overrides it).
bool partial_relax() {
  PetscBool on = PETSC_TRUE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_partial_relax", &on, nullptr));
  return on == PETSC_TRUE;
}
double partial_relax_rtol() {
  PetscReal r = 1e-2;
  SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, "-softdeca_partial_relax_rtol", &r, nullptr));
  return r;
}

/// Adds the work of `from` to `into`: Newton iterations, seconds, assembly and linear-solve
/// seconds (the figures a solve's tries sum to; cutbacks and the start stay the caller's).
void add_work(SolveStats& into, const SolveStats& from) {
  into.newton_iterations += from.newton_iterations;
  into.seconds += from.seconds;
  into.assembly_seconds += from.assembly_seconds;
  into.linear_solve_seconds += from.linear_solve_seconds;
}

struct PartialStart {
  double beta = -1.0;  ///< the jaw's fraction; < 0: none admissible
  Eigen::VectorXd start;
  int folded = 0;  ///< inverted tets the untangling smoothed there
  bool whole = false;  ///< beta scales the whole start, not only the jaw (contact: crossing_free_fraction)
};

/// The largest admissible fraction beta in [0, 1) of the jaw's prescribed motion for the warm
/// start (`admissible(beta, u)`, `start_at(beta, folded)`), when the full motion (beta = 1) is not:
/// beta = 0 first (none admissible if that is not), then bisection on (lo, hi) with `steps` steps,
/// lo admissible, hi not. Deterministic: the fractions tried depend only on the sample.
template <class StartAt, class Admissible>
PartialStart largest_admissible_fraction(StartAt& start_at, Admissible& admissible, int steps) {
  PartialStart best;
  if (steps <= 0) return best;
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k <= steps; ++k) {
    const double beta = k == 0 ? 0.0 : 0.5 * (lo + hi);
    int folded = 0;
    Eigen::VectorXd u = start_at(beta, folded);
    if (admissible(beta, u)) {
      lo = beta;
      best.beta = beta;
      best.start = std::move(u);
      best.folded = folded;
    } else {
      if (k == 0) return best;
      hi = beta;
    }
  }
  return best;
}

}  // namespace

SampleResult HeadSolver::solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                               const SolveControls& controls, const RowMatX3d* previous) {
  Impl& I = *impl_;
  for (double w : weights)
    if (!std::isfinite(w)) throw InputError("weights", "", "non-finite blendshape weight");
  const SampleSetup setup{materials, weights};
  Timer phase;  // SampleResult::phase_seconds
  for (auto& e : I.effects) e.second->begin_sample(I.problem, setup);
  const double effects_seconds = phase.seconds();
  phase.reset();
  const int T = I.model.mesh.num_tets();
  LoadFunction load = [&I, T](double s, ElasticModel& m) {
    m.prescribed_u.setZero();
    if (m.external_force.size()) m.external_force.setZero();
    if (I.rest_transforms) m.rest_transform.assign(static_cast<std::size_t>(T), Mat3::Identity());
    for (auto& e : I.effects) e.second->apply(s, I.problem);
  };
  SampleResult r;
  // The starts to try, in order (solve()'s comment); the rest continuation closes every list.
  std::vector<std::pair<const char*, Eigen::VectorXd>> starts;
  if (controls.start == SolveStart::kPrevious && previous) {
    if (previous->rows() != I.model.mesh.num_nodes() || previous->cols() != 3)
      throw std::invalid_argument("HeadSolver::solve: previous state must be #N by 3");
    const RowMatX3d U = *previous - I.model.mesh.V;
    starts.emplace_back("previous", Eigen::Map<const Eigen::VectorXd>(U.data(), U.size()));
  }
  std::string repaired;
  bool warm_checked = false;  // the warm start is the first try, admissible at load(1)'s loads, set now
  PartialStart partial_start;  // where the full warm start is not admissible (beta >= 0)
  std::string partial_problem;
  LoadFunction partial_load;
  if (controls.start != SolveStart::kRest && I.extensions) {
    const Eigen::VectorXd extension = blended_extension(*I.extensions, weights);
    // The sample's loads at s = 1 with the jaw at fraction beta0 + (1 - beta0) s of its motion (the
    // mandible nodes and the lower teeth alike: HeadProblem::jaw_fraction): a straight line to the exact end.
    auto jaw_from = [&](double beta0) -> LoadFunction {
      return [&load, &I, beta0](double s, ElasticModel& m) {
        I.problem.jaw_fraction = beta0 + (1.0 - beta0) * s;
        load(1.0, m);
        I.problem.jaw_fraction = 1.0;
      };
    };
    // The start: sum_i w_i u_i on the free DOFs, the jaw at fraction beta on the skull wrap, untangled.
    auto start_at = [&](double beta, int& folded) {
      Eigen::VectorXd u = extension;
      jaw_from(beta)(0.0, I.model);
      for (const DirichletSet& d : I.model.dirichlet)
        for (int dof : d.dofs) u[dof] = I.model.prescribed_u[dof];
      folded = untangle_start(I.model.mesh, I.node_neighbours, I.problem.skull.node_class, u);
      return u;
    };
    int folded = 0;
    Eigen::VectorXd u = start_at(1.0, folded);  // (applies load(1))
    const std::string problem = I.solver->start_problem_at_current_loads(u);
    warm_checked = problem.empty() && starts.empty();
    if (!problem.empty()) {
      auto admissible = [&](double beta, const Eigen::VectorXd& v) {
        return I.solver->start_problem(v, [&](double, ElasticModel& m) { jaw_from(beta)(0.0, m); }).empty();
      };
      PartialStart partial = largest_admissible_fraction(start_at, admissible, partial_warm_steps());
      // Contact: where no jaw fraction helps (the lips cross in sum_i w_i u_i itself), the
      // largest fraction of the whole start whose path from rest crosses nothing (fem/contact.hpp).
      // Not where the jaw moves: its prescribed motion from t to 1 has no step bound (L3
      // jawOpen=0.5 + mouthClose=1 ended with 7 lip face pairs crossing in the embedded skin).
      auto jaw_moves = [&] {
        load(1.0, I.model);
        return I.model.prescribed_u.size() > 0 && I.model.prescribed_u.cwiseAbs().maxCoeff() > 0.0;
      };
      if (partial.beta < 0.0 && I.model.node_term && partial_warm_steps() > 0 && !jaw_moves()) {
        partial.beta = contact::crossing_free_fraction(*I.model.node_term, I.model.mesh, u, admissible,
                                                       partial_warm_steps(), &partial.start);
        partial.folded = folded;
        partial.whole = true;
      }
      if (partial.beta >= 0.0) {
        partial_load = jaw_from(partial.beta);
        partial_start = std::move(partial);
        partial_problem = problem;
      }
    }
    if (folded) repaired = "warm start untangled (" + std::to_string(folded) + " inverted tets smoothed)";
    if (partial_start.beta < 0.0) starts.emplace_back("warm", std::move(u));
  }
  r.phase_seconds.effects = effects_seconds;
  r.phase_seconds.start = phase.seconds();
  phase.reset();
  SolveStats prior;  // summed figures of the tries that did not give a valid state
  int failed_tries = 0;
  auto with_prior = [&](SolveStats st, const char* start) {
    st.start = start;
    if (failed_tries == 0) return st;
    st.start_note = prior.start_note;
    st.start_newton_iterations = prior.newton_iterations;
    add_work(st, prior);
    return st;
  };
  // A try that gave no valid state: its note and work go into `prior`.
  auto record_failed_try = [&](const std::string& note, const SolveStats& st) {
    log::info("%s: continuing", note.c_str());
    prior.start_note += (prior.start_note.empty() ? "" : "; ") + note;
    add_work(prior, st);
    ++failed_tries;
  };
  bool solved = false;
  for (const auto& [name, start] : starts) {
    const bool checked = warm_checked && &start == &starts.front().second;
    const SolveStats st = checked ? I.solver->solve_from_checked(start, controls) : I.solver->solve_from(start, load, controls);
    if (st.valid) {
      r.stats = with_prior(st, name);
      solved = true;
      break;
    }
    const std::string note = st.converged ? std::string(name) + " start converged to " +
                                                std::to_string(st.inverted_tets) + " inverted tets"
                                          : std::string(name) + " " + st.start_note;
    record_failed_try(note, st);
  }
  // The partial warm start: the jaw's continuation from its admissible fraction, with the
  // sample's other loads in full from the start.
  if (!solved && partial_start.beta >= 0.0) {
    const std::string beta = format_value("%.4g", partial_start.beta);
    const std::string what = (partial_start.whole ? "the warm start at " : "the jaw at ") + beta +
                             (partial_start.whole ? " (a path from rest without crossings)" : " of its motion");
    log::info("warm start not admissible (%s): %s, then the jaw's continuation", partial_problem.c_str(), what.c_str());
    // Near the solution (the sample's loads in full, only the jaw's rest to go): the whole
    // remainder as one step first (the predictor lifts it), cut back as any continuation; the
    // linear solver of a warm start (contact, the whole start scaled: the continuation's, as
    // Eisenstat-Walker's loose early solves against the barrier's stiff pairs cost Newton steps).
    SolveControls partial_controls = controls;
    partial_controls.initial_step = 1.0;
    partial_controls.linear_solver = resolve_linear_solver(controls.linear_solver, I.model.num_dofs(), !partial_start.whole);
    // The one step first, without cutbacks. Where it fails, the start is the cause: the largest
    // admissible fraction sits at the edge of admissibility (the untangling stops at the first
    // pass without an inverted tet, so tets next to the mandible are nearly flat) and the start
    // is not in equilibrium, so the predictor cannot lift the jaw's remainder into the free nodes
    // and any further jaw motion inverts those tets (classic NH: ln J undefined, every cut-back
    // step DIVERGED_FUNCTION_DOMAIN at its first iterate; the demo sweep's jawOpen 0.8: 6-8
    // cutbacks, 46-62 Newton its). Then: relax at the fraction's loads (Newton, warm solver),
    // and continue the jaw from that equilibrium.
    const bool relax_on_failure = partial_relax();
    SolveControls one_step = partial_controls;
    if (relax_on_failure) one_step.min_step = 1.0;
    SolveStats st = I.solver->solve_continuation_from(partial_start.start, partial_load, one_step);
    bool relaxed = false;
    if (!st.valid && relax_on_failure) {
      log::info("partial warm start: the remainder in one step failed (%s), so the state is relaxed first at %s",
                st.snes_reason.c_str(), what.c_str());
      const SolveStats direct = st;
      const LoadFunction at_fraction = [&partial_load](double, ElasticModel& m) { partial_load(0.0, m); };
      SolveControls relax_controls = controls;
      relax_controls.rtol = std::max(controls.rtol, partial_relax_rtol());
      st = I.solver->solve_from(partial_start.start, at_fraction, relax_controls);
      if (st.valid) {
        relaxed = true;
        const SolveStats relax = st;
        const Eigen::VectorXd equilibrium = I.solver->assembler().gather(I.solver->displacement());
        st = I.solver->solve_continuation_from(equilibrium, partial_load, partial_controls);
        add_work(st, relax);
      }
      add_work(st, direct);
      st.cutbacks += direct.cutbacks;
    }
    if (st.valid) {
      r.stats = with_prior(st, "warm");
      solved = true;
      repaired = (failed_tries ? r.stats.start_note + "; " : std::string()) + "partial warm start: " + what +
                 (relaxed ? ", relaxed there" : "") + (partial_start.whole ? ", the jaw continued" : ", continued") +
                 " to 1 (full start: " + partial_problem + ")";
      if (partial_start.folded)
        repaired += "; warm start untangled (" + std::to_string(partial_start.folded) + " inverted tets smoothed)";
      r.stats.start_note.clear();
    } else {
      const std::string note = "partial warm start (" + std::string(partial_start.whole ? "whole " : "jaw ") + beta + ") " +
                               (st.converged ? "converged to " + std::to_string(st.inverted_tets) + " inverted tets"
                                             : "failed: " + st.snes_reason);
      record_failed_try(note, st);
    }
  }
  if (!solved) {
    I.solver->reset();
    r.stats = with_prior(I.solver->solve(load, controls), failed_tries ? "fallback" : "rest continuation");
    if (failed_tries == 0 && controls.start != SolveStart::kRest)
      r.stats.start_note = "no activation extensions (effect \"muscles\" off)";
  }
  if (!repaired.empty() && r.stats.start == "warm")
    r.stats.start_note += (r.stats.start_note.empty() ? "" : "; ") + repaired;
  r.phase_seconds.solve = phase.seconds();
  phase.reset();
  {  // effects with a state carried from solve to solve (inertia) record this one
    const Eigen::VectorXd u = I.solver->assembler().gather(I.solver->displacement());
    for (auto& e : I.effects) e.second->end_sample(I.problem, u, r.stats.valid);
  }
  r.embedded = skin_from_nodes(node_positions());
  r.linear = lhm::linear_rig(I.head, weights);
  r.skin = r.embedded;
  // Detail layer: + D(w) - B sum_i w_i u_i = linear - embedding of (X + sum_i w_i u_i), scaled per
  // skin vertex by the activation scale of its tet (effect "paralysis": a paralysed region gets
  // none of the rig's motion back).
  if (I.skin_detail && I.extensions) {
    const Eigen::VectorXd u = blended_extension(*I.extensions, weights);
    const RowMatX3d X = I.model.mesh.V + Eigen::Map<const RowMatX3d>(u.data(), I.model.mesh.num_nodes(), 3);
    const RowMatX3d detail = r.linear - skin_from_nodes(X);
    const std::vector<double>& scale = I.problem.activation_scale;
    if (scale.empty()) {
      r.skin += detail;
    } else {
      for (Eigen::Index v = 0; v < detail.rows(); ++v) r.skin.row(v) += scale[I.head.embedding.tet[v]] * detail.row(v);
    }
  }
  for (auto& e : I.effects) e.second->finish_skin(I.problem, r.embedded, r.skin);  // contact: no detail intersection
  r.phase_seconds.skin = phase.seconds();
  return r;
}

void HeadSolver::restart_sequence() {
  for (auto& e : impl_->effects) e.second->restart();
}

void HeadSolver::set_skin_detail(bool on) { impl_->skin_detail = on; }
bool HeadSolver::skin_detail() const { return impl_->skin_detail && impl_->extensions != nullptr; }

void HeadSolver::set_project_psd(bool on) { impl_->model.project_psd = on; }

RowMatX3d HeadSolver::node_positions() const {
  const Eigen::VectorXd u = impl_->solver->assembler().gather(impl_->solver->displacement());
  return impl_->model.mesh.V + Eigen::Map<const RowMatX3d>(u.data(), impl_->model.mesh.num_nodes(), 3);
}

void HeadSolver::tet_fields(std::vector<double>* det_F, std::vector<double>* psi) const {
  impl_->solver->assembler().tet_fields(impl_->solver->displacement(), det_F, psi);
}

bool HeadSolver::energies(double* at_rest, double* at_solution) const {
  Assembler& a = impl_->solver->assembler();
  VecHandle rest = a.create_vector();
  const bool ok_rest = a.energy(rest, at_rest);
  const bool ok_solution = a.energy(impl_->solver->displacement(), at_solution);
  return ok_rest && ok_solution && std::isfinite(*at_rest) && std::isfinite(*at_solution);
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
