// Effect "inertia": the frames of a [sequence] as time steps of an implicit integrator
// (fem/time_integration.hpp). Each solve minimises the incremental potential
//     E(u) = W(u) + 1/2 sum_a q_a |u_a - ubar_a|^2,   q_a = m_a (c_a + alpha c_v)
// (lumped masses m_a = sum_e rho_e c_e V_e / 4 from the tets' materials, c_e the tet's share
// inside the rest skin as gravity counts it (inside_skin_shares, once per identity, shared with
// gravity): the tets between the skin and its covering wrap are air and carry no mass; alpha the
// mass-proportional damping; c_a, c_v, ubar per scheme: euler, bdf2, newmark), written into the model's lumped
// mass term (ElasticModel::inertia_weight / inertia_target) once per solve, plus with
// stiffness_damping beta > 0 the term 1/2 beta c_v (u - uv)^T K_0 (u - uv) (K_0 the stiffness at
// rest of the sample's materials, rebuilt each solve: ElasticModel::damping_*); constant over the
// load steps of a continuation (a convex quadratic: it needs no ramp). The first solve of a
// sequence has no history: it is static, and its state is the initial condition at rest
// (v = 0, a = 0). After each solve end_sample() advances the integrator; an invalid state is no
// history (the next solve is static again, counted in "restarts").
// The time step h = materials.inertia.time_step (the scene: frame interval / substeps); 0 marks a
// lone static frame (a sweep's expression beside its sequences): no term, no history kept.
#include "fem/effects/effect.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "fem/parameters.hpp"
#include "fem/time_integration.hpp"

namespace softdeca::fem {
namespace {

class Inertia : public HeadEffect {
 public:
  // Once per identity: each tet's share inside the rest skin (shared with gravity).
  void build(HeadProblem& p) override { inside_skin_shares(p); }
  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const InertiaSettings& cfg = s.materials.inertia;
    if (!(cfg.time_step >= 0.0) || !std::isfinite(cfg.time_step))
      throw InputError("materials", "inertia.time_step",
                       "got " + format_number(cfg.time_step) +
                           ", expected a time step > 0 s (effect 'inertia' runs on the frames of a sequence), or 0 "
                           "for a lone static frame");
    lone_static_ = cfg.time_step == 0.0;
    if (lone_static_) {  // a sweep's expression beside its sequences: static, no history before or after
      if (integrator_) integrator_->reset();
      clear_terms(p.model);
      return;
    }
    scene_parameter("inertia", "damping").check(cfg.damping, "materials", "inertia.damping");
    scene_parameter("inertia", "stiffness_damping").check(cfg.stiffness_damping, "materials", "inertia.stiffness_damping");
    const TimeScheme scheme = time_scheme_from_name(
        scene_parameter("inertia", "scheme").check_name(cfg.scheme, "materials", "inertia.scheme"));
    // A changed step or scheme starts a new integrator from the last state (as a rest state).
    if (!integrator_ || integrator_->time_step() != cfg.time_step || integrator_->scheme() != scheme ||
        integrator_->damping() != cfg.damping || integrator_->stiffness_damping() != cfg.stiffness_damping) {
      std::optional<Eigen::VectorXd> last;
      if (integrator_ && integrator_->started()) last = integrator_->displacement();
      integrator_.emplace(scheme, cfg.time_step, cfg.damping, cfg.stiffness_damping);
      if (last) integrator_->start(*last);
    }
    settings_ = cfg;
    // The sample's densities (materials set by elasticity), the tissue inside the skin only.
    node_mass_ = lumped_node_masses(p.model, inside_skin_shares(p));
    count_masses(p);
    if (integrator_->started()) {
      integrator_->set_step_term(node_mass_, p.model);
      // K_0 from the sample's materials (set by elasticity and local-materials before this effect).
      if (cfg.stiffness_damping > 0.0) p.model.damping_matrix = rest_stiffness_matrices(p.model);
    } else {  // no history: a static solve
      clear_terms(p.model);
    }
  }

  void end_sample(HeadProblem& p, const Eigen::VectorXd& u, bool valid) override {
    clear_terms(p.model);  // the terms belong to this solve only
    if (!integrator_ || lone_static_) return;
    if (!valid) {
      if (integrator_->started()) ++restarts_;
      integrator_->reset();
      return;
    }
    if (!integrator_->started()) {
      integrator_->start(u);
      return;
    }
    integrator_->advance(u);
    ++steps_;
    const double kinetic = integrator_->kinetic_energy(node_mass_);
    peak_kinetic_ = std::max(peak_kinetic_, kinetic);
    last_kinetic_ = kinetic;
    double speed = 0.0;
    const Eigen::VectorXd& v = integrator_->velocity();
    // Nodes with tissue only: a node of air tets only (m_a = 0) follows the elastic equilibrium, and
    // its difference velocity carries no energy (Newmark's rings undamped there).
    for (Eigen::Index n = 0; n < node_mass_.size(); ++n)
      if (node_mass_[n] > 0.0) speed = std::max(speed, v.segment<3>(3 * n).norm());
    max_speed_ = std::max(max_speed_, speed);
    last_speed_ = speed;
  }

  void restart() override {  // a new sequence: no history, its own figures
    if (integrator_) integrator_->reset();
    steps_ = restarts_ = 0;
    peak_kinetic_ = last_kinetic_ = max_speed_ = last_speed_ = 0.0;
  }

  Json report() const override {
    return {{"scheme", settings_.scheme},
            {"time_step_s", settings_.time_step},
            {"substeps", settings_.substeps},
            {"damping_per_s", settings_.damping},
            {"stiffness_damping_s", settings_.stiffness_damping},
            {"mass_kg", node_mass_.sum() * 1e3},  // what the term uses: inside the skin
            {"mass_kg_by_region", {{"fat", fat_mass_ * 1e3}, {"muscle", muscle_mass_ * 1e3}}},
            {"shell_mass_kg", shell_mass_ * 1e3},  // every tet whole, inside the skin or not
            {"inside_skin_share", shell_mass_ > 0 ? node_mass_.sum() / shell_mass_ : 0.0},
            {"steps", steps_},
            {"restarts", restarts_},
            {"peak_kinetic_energy_mJ", peak_kinetic_},
            {"final_kinetic_energy_mJ", last_kinetic_},
            {"final_to_peak_kinetic_energy", peak_kinetic_ > 0 ? last_kinetic_ / peak_kinetic_ : 0.0},
            {"max_node_speed_mm_s", max_speed_},
            {"final_max_node_speed_mm_s", last_speed_}};
  }

 private:
  static void clear_terms(ElasticModel& m) {
    m.inertia_weight.resize(0);
    m.inertia_target.resize(0);
    m.damping_weight = 0.0;
    m.damping_target.resize(0);
    m.damping_matrix.clear();
  }

  /// The report's figures: the mass inside the skin per tissue layer (HeadModel tet region) and
  /// the whole tet shell's, from the same densities and shares as node_mass_.
  void count_masses(HeadProblem& p) {
    const TetMesh& m = p.model.mesh;
    const std::vector<double>& share = inside_skin_shares(p);
    fat_mass_ = muscle_mass_ = shell_mass_ = 0.0;
    for (int e = 0; e < m.num_tets(); ++e) {
      const double rho_V = p.model.materials[p.model.tet_material[e]]->density() *
                           std::abs(tet_signed_volume(m.V.row(m.T(e, 0)), m.V.row(m.T(e, 1)), m.V.row(m.T(e, 2)), m.V.row(m.T(e, 3))));
      (p.head.tets.region[e] == lhm::kFat ? fat_mass_ : muscle_mass_) += share[static_cast<std::size_t>(e)] * rho_V;
      shell_mass_ += rho_V;
    }
  }

  std::optional<TimeIntegrator> integrator_;
  InertiaSettings settings_;
  bool lone_static_ = false;  // time_step 0: this solve is a static frame of its own
  Eigen::VectorXd node_mass_;  // t
  double fat_mass_ = 0.0, muscle_mass_ = 0.0, shell_mass_ = 0.0;  // t
  int steps_ = 0, restarts_ = 0;
  double peak_kinetic_ = 0.0, last_kinetic_ = 0.0, max_speed_ = 0.0, last_speed_ = 0.0;  // mJ, mm/s
};

}  // namespace

std::unique_ptr<HeadEffect> make_inertia_effect() { return std::make_unique<Inertia>(); }

}  // namespace softdeca::fem
