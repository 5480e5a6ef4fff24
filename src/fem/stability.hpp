#pragma once
// Hard cases of the head FEM (docs/stability.md): what must stay numerically stable with the
// default material. One list for the ctest label `stability` (the quick set, small resolution)
// and `softdeca study stability` (the full set at any resolution).
//
// Each case is one solve of a HeadSolver built with the case's effect list (materials + weights)
// from the rest state; with the effect "inertia" a two-step sequence: a static solve at
// start_weights, then the jump to `weights` as one time step of materials.inertia.time_step (the
// second is judged). Its outcome is judged by one rule (stability_ok):
//   converged:  min det F > 0 (no inverted tet), every value finite, and the energy at the
//               solution at most the energy of the rest state under the same loads (the solve
//               went downhill);
//   not converged: a graceful failure, i.e. valid = false with a non-empty reason.
#include <mpi.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/head_solver.hpp"
#include "fem/parameters.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

struct StabilityCase {
  std::string name;   ///< e.g. "single_jawOpen", "all_52", "nu_0.495"
  std::string group;  ///< "single", "jaw", "combination", "material", "gravity", "paralysis", "weight", "jump", "effects"
  HeadMaterials materials;
  std::array<double, 52> weights{};
  /// HeadSolver effects (effect_registry names); empty = the default elasticity, muscles, jaw.
  std::vector<std::string> effects;
  /// With "inertia": the weights of the static first solve of the sequence (the state jumped from).
  std::array<double, 52> start_weights{};
  /// Identity (group "identity"): the model fitted (lhm::fit_model) to the template's skin moved
  /// `identity_sigma` sigma along mode `identity_mode` (lhm::identity_mode_names); "" = the template.
  std::string identity_mode;
  double identity_sigma = 0.0;
  /// Imported rig (group "imported"): the model lhm::import_model builds from this rig file on
  /// the template ("" = none); takes precedence over identity_mode.
  std::string rig_file;
  /// The template cut along the lip line (lhm::ModelOptions::mouth_cut; effect "contact" needs
  /// it); only on the template, not with an identity or a rig.
  bool mouth_cut = false;
};

/// The real rig of the imported cases: ../shared/data/external/ict_facekit_arkit53.glb beside the
/// source tree (the folder of expression_set.hpp's default take); "" when absent.
std::string imported_rig_file();

/// The case's effect list (the default when `effects` is empty).
std::vector<std::string> case_effects(const StabilityCase& c);

/// The full set: each of the 52 shapes alone at weight 1, jawOpen = 1, jawOpen = 1 with
/// mouthSmileLeft/Right = 1, all 52 at 1, and on the demo expression (jawOpen 0.5 + smile L/R):
/// nu 0.49 and 0.495, fat 1000x softer and 1000x stiffer than muscle, 10x muscle strength; the
/// effects: 5 g gravity along +-X, +-Y, +-Z (neutral face), the left half paralysed under 5 g
/// (smile), fat volume factors 1.5 and 0.7 (demo), jumps from neutral with inertia and large
/// time steps (smile, bdf2 50 ms; jawOpen, newmark 50 ms; all 52, euler 100 ms), and every effect
/// at once (local materials, weight change, paralysis, gravity, inertia; a 50 ms jump to the demo);
/// identities at +-3 sigma (head width +3, jaw width -3, soft tissue thickness +3 and -3, chin
/// protrusion -3; fitted models, demo expression); the imported ICT rig (imported_rig_file(), when
/// present): jawOpen = 1, the demo, all 52 at 1; lip contact on the cut template (mouthClose = 1,
/// mouthRollUpper = 1; effect contact).
std::vector<StabilityCase> stability_cases();
/// The quick set for CI: all 52 at 1, jawOpen = 1 with the smile, nu 0.49 and 0.495, fat 1000x
/// softer than muscle, 10x muscle strength, 5 g gravity along +Z (face down), the paralysis under
/// gravity, every effect at once.
std::vector<StabilityCase> quick_stability_cases();

/// One HeadSolver per distinct (model, effect list) of the cases, built on first use: on `model`
/// (the template), on the identity's model fitted to it or the rig imported onto it (each built
/// once; their activation is not written to activation_cache_file(), which is the template's).
class StabilitySolvers {
 public:
  StabilitySolvers(const lhm::HeadModel& model, MPI_Comm comm, std::string source = "stability");
  ~StabilitySolvers();
  HeadSolver& for_case(const StabilityCase& c);
  /// {"EFFECTS joined by +": solver report, ...} and the summed build seconds.
  Json report() const;
  double build_seconds() const;

 private:
  const lhm::HeadModel& model_;
  MPI_Comm comm_;
  std::string source_;
  std::vector<std::pair<std::string, std::unique_ptr<lhm::HeadModel>>> identities_;  // key: mode + sigma, or the rig file
  struct Entry {
    std::string key;  // identity key ("" = template) and effects joined by +
    std::unique_ptr<HeadSolver> solver;
  };
  std::vector<Entry> solvers_;
};

struct StabilityOutcome {
  std::string name, group;
  std::string status;  ///< "valid", "invalid" (converged, inverted tets or non-finite), "failed" (not converged)
  std::string reason;  ///< SNES reason, and why invalid ("" when valid)
  std::string start;   ///< where the solve started (SolveStats::start: warm, fallback, ...)
  bool converged = false, valid = false, finite = false;
  int newton_iterations = 0, load_steps = 0, cutbacks = 0;
  double min_det_F = 0.0;
  long long inverted_tets = 0;
  /// The tet of min det F: its rest centroid (mm, model axes) and region ("fat", "muscle layer").
  std::array<double, 3> worst_tet_centroid{};
  std::string worst_tet_region;
  double energy_rest = 0.0, energy_solution = 0.0;  ///< N mm, under the final loads
  bool energy_decreased = false;                    ///< energy_solution <= energy_rest, both finite
  double rig_share = 0.0;  ///< of the embedded FEM skin (no detail layer): what the tets carry
  /// Volume changes against rest (%): FEM fat tets, the skin enclosed by the embedded FEM skin,
  /// and by the linear rig's skin for the same weights.
  double fat_volume_change_percent = 0.0, skin_volume_change_percent = 0.0, linear_skin_volume_change_percent = 0.0;
  /// With effect "contact": face pairs of the lip surface that intersect (CGAL) in the output skin
  /// and in the linear rig's; -1 without contact (not checked).
  long long lip_self_intersections = -1, linear_lip_self_intersections = -1;
  double seconds = 0.0;
  TriMesh skin;  ///< the output skin (SampleResult::skin, mm; the case's head's faces), `study stability --skins`
  Json to_json() const;
};

/// Solves `c` on `solver` (built with case_effects(c)) and judges the state it ends in. With
/// "inertia": restart_sequence, the static solve at start_weights, then the judged time step;
/// `seconds` counts both, the iteration counts are the step's.
StabilityOutcome run_stability_case(HeadSolver& solver, const StabilityCase& c,
                                    const SolveControls& controls = head_frame_controls());

/// True when the outcome meets the rule above; `why` (if given) says what failed.
bool stability_ok(const StabilityOutcome& o, std::string* why = nullptr);

}  // namespace softdeca::fem
