#pragma once
// Composable effects of a head simulation (DESIGN.md §4): a scene lists effect names; only the
// listed effects are created, build their data and write their terms into the FEM model.
//
// Adding an effect = one file in src/fem/effects/ (a HeadEffect subclass and its factory) plus
// one line in the list in effects/registry.cpp.
//
// Life cycle, driven by HeadSolver (fem/head_solver.hpp):
//   build(problem)                once per identity, in registry order (elasticity first)
//   begin_sample(problem, setup)  once per solve (materials and weights known)
//   apply(s, problem)             at every load step s in [0, 1] of the continuation; before the
//                                 calls the solver resets prescribed_u to 0, external_force to 0
//                                 and (if any effect uses_rest_transform) rest_transform to I.
//   end_sample(problem, u, valid) after every solve, with its displacement (effects with a state
//                                 carried from solve to solve: inertia)
//   restart()                     forget that state (HeadSolver::restart_sequence)
//   finish_skin(problem, embedded, skin)  after every solve, on the composed output skin (contact)
#include <mpi.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/model.hpp"
#include "fem/sample_api.hpp"
#include "fem/skull_constraints.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// What effects read and write: the head, the FEM model built from it, and the node sets.
struct HeadProblem {
  const lhm::HeadModel& head;
  ElasticModel& model;
  MPI_Comm comm;
  SkullConstraints skull;           ///< effective Dirichlet classes and jaw shares (skull_constraints.hpp)
  std::vector<int> cranium_nodes;   ///< fixed skull-wrap nodes (jaw share 0)
  std::vector<int> mandible_nodes;  ///< skull-wrap nodes following (a share of) the jaw motion
  /// Empty, or #T factors on each tet's shape target (effect "paralysis" writes it in
  /// begin_sample, effect "muscles" scales its log-stretch by it in apply).
  std::vector<double> activation_scale;
  /// The fraction f of the jaw's motion at the load step that is prescribed: effect "jaw" moves a
  /// mandible node by f u_n(s), effect "contact" a lower-teeth vertex x by f (m_s(x) - x), so the
  /// teeth stay with the bone. 1 but in the partial warm start (HeadSolver::solve sets it there,
  /// beta0 + (1 - beta0) s, the one place that decides it).
  double jaw_fraction = 1.0;
  /// Empty, or per tet its share of volume inside the rest skin (tet_shares_inside): filled once
  /// per identity by inside_skin_shares(), the first time gravity or inertia asks.
  std::vector<double> inside_skin_share = {};
  /// Material slots in model.materials / model.tet_material.
  static constexpr int kFatMaterial = 0, kMuscleMaterial = 1, kActuatedMaterial = 2;
};

/// One sample's inputs.
struct SampleSetup {
  const HeadMaterials& materials;
  const std::array<double, 52>& weights;
};

class HeadEffect {
 public:
  virtual ~HeadEffect() = default;
  virtual void build(HeadProblem&) {}
  virtual void begin_sample(HeadProblem&, const SampleSetup&) {}
  virtual void apply(double /*s*/, HeadProblem&) {}
  /// `u`: the solve's displacement (3#N, model order); `valid`: whether the state is usable.
  virtual void end_sample(HeadProblem&, const Eigen::VectorXd& /*u*/, bool /*valid*/) {}
  virtual void restart() {}
  /// After every solve, once the output skin is composed (embedding plus the detail layer):
  /// `embedded` #S by 3 (the skin through the tets), `skin` #S by 3 (may be changed: contact).
  virtual void finish_skin(const HeadProblem&, const RowMatX3d& /*embedded*/, RowMatX3d& /*skin*/) {}
  /// True if apply() writes model.rest_transform (multiplying into it, so effects compose).
  virtual bool uses_rest_transform() const { return false; }
  /// True if the skull wrap under the lips stays clamped when the scene leaves [skull]
  /// lip_release unset (contact: pressed lips need it; skull_constraints.hpp).
  virtual bool holds_lip_drum() const { return false; }
  /// Figures of this effect's data for summary.json (e.g. activation precompute time).
  virtual Json report() const { return Json::object(); }
};

using EffectFactory = std::unique_ptr<HeadEffect> (*)();

struct EffectEntry {
  const char* name;
  EffectFactory make;
  const char* summary;  ///< one line for error messages and docs
};

/// All known effects, in application order.
const std::vector<EffectEntry>& effect_registry();

/// Checks an effect list without building anything: InputError(source, "effects", ...) for an
/// unknown name (listing the known ones), when "elasticity" is missing, or for "paralysis"
/// without "muscles" (nothing to paralyse). Scene and sweep spec parsers call it, so a typo
/// fails before any work.
void validate_effect_names(const std::vector<std::string>& names, const std::string& source);

/// The combination `muscles` without `jaw` with an expression that moves the jaw (jawOpen,
/// jawLeft, jawRight, jawForward != 0): the muscles would pull the tissue toward the jaw shapes'
/// stretches while the mandible stays at rest, so it is an InputError(source, field, ...) naming
/// `expression` (list "jaw" too, or drop the jaw weights). Scene and sweep spec parsers call it
/// per expression, before any work.
void check_jaw_weights(const std::vector<std::string>& effects, const std::array<double, 52>& weights,
                       const std::string& source, const std::string& field, const std::string& expression);

/// The effects a head scene or sweep spec gets when it lists none: elasticity, muscles, jaw (the
/// optional effects gravity, paralysis, weight-change, local-materials, inertia only when listed).
std::vector<std::string> default_effect_names();

/// Effects for `names` (in registry order, duplicates ignored), after validate_effect_names.
/// Each comes wrapped in a timer: its report() gains "seconds" {build, frames (begin_sample plus
/// every apply of one solve, per solve), total}.
std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> make_effects(
    const std::vector<std::string>& names, const std::string& source);

/// The gravity the captured neutral hangs under (mm/s^2): upright, 1 g along -Y. Effect
/// "gravity" applies the change from it.
Eigen::Vector3d reference_gravity();

/// Per tet of `mesh`, the share of its volume inside the closed surface `skin` (0..1): the
/// gravity load and inertia's lumped masses count tissue inside the skin only (effects/gravity.cpp).
std::vector<double> tet_shares_inside(const TetMesh& mesh, const TriMesh& skin);

/// p.inside_skin_share: tet_shares_inside(p.model.mesh, p.head.skin), computed on the first call
/// per identity (gravity's and inertia's build share it) and again only if the mesh changed size.
const std::vector<double>& inside_skin_shares(HeadProblem& p);

// Factories (one per file in src/fem/effects/).
std::unique_ptr<HeadEffect> make_elasticity_effect();
std::unique_ptr<HeadEffect> make_muscles_effect();
std::unique_ptr<HeadEffect> make_jaw_effect();
std::unique_ptr<HeadEffect> make_local_materials_effect();
std::unique_ptr<HeadEffect> make_weight_change_effect();
std::unique_ptr<HeadEffect> make_paralysis_effect();
std::unique_ptr<HeadEffect> make_gravity_effect();
std::unique_ptr<HeadEffect> make_inertia_effect();
std::unique_ptr<HeadEffect> make_contact_effect();

}  // namespace softdeca::fem
