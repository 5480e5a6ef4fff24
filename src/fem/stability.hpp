#pragma once
// Hard cases of the head FEM (docs/stability.md): what must stay numerically stable with the
// default material. One list for the ctest label `stability` (the quick set, small resolution)
// and `softdeca study stability` (the full set at any resolution).
//
// Each case is one solve of HeadSolver (materials + weights) from the rest state. Its outcome
// is judged by one rule (stability_ok):
//   converged:  min det F > 0 (no inverted tet), every value finite, and the energy at the
//               solution at most the energy of the rest state under the same loads (the solve
//               went downhill);
//   not converged: a graceful failure, i.e. valid = false with a non-empty reason.
#include <array>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/head_solver.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

struct StabilityCase {
  std::string name;   ///< e.g. "single_jawOpen", "all_52", "nu_0.495"
  std::string group;  ///< "single", "jaw", "combination", "material"
  HeadMaterials materials;
  std::array<double, 52> weights{};
};

/// The full set: each of the 52 shapes alone at weight 1, jawOpen = 1, jawOpen = 1 with
/// mouthSmileLeft/Right = 1, all 52 at 1, and on the demo expression (jawOpen 0.5 + smile L/R):
/// nu 0.49 and 0.495, fat 1000x softer and 1000x stiffer than muscle, 10x muscle strength.
std::vector<StabilityCase> stability_cases();
/// The quick set for CI: all 52 at 1, jawOpen = 1 with the smile, nu 0.49 and 0.495, fat 1000x
/// softer than muscle, 10x muscle strength.
std::vector<StabilityCase> quick_stability_cases();

struct StabilityOutcome {
  std::string name, group;
  std::string status;  ///< "valid", "invalid" (converged, inverted tets or non-finite), "failed" (not converged)
  std::string reason;  ///< SNES reason, and why invalid ("" when valid)
  std::string start;   ///< where the solve started (SolveStats::start: warm, fallback, ...)
  bool converged = false, valid = false, finite = false;
  int newton_iterations = 0, load_steps = 0, cutbacks = 0;
  double min_det_F = 0.0;
  long long inverted_tets = 0;
  double energy_rest = 0.0, energy_solution = 0.0;  ///< N mm, under the final loads
  bool energy_decreased = false;                    ///< energy_solution <= energy_rest, both finite
  double rig_share = 0.0;  ///< of the embedded FEM skin (no detail layer): what the tets carry
  /// Volume changes against rest (%): FEM fat tets, the skin enclosed by the embedded FEM skin,
  /// and by the linear rig's skin for the same weights.
  double fat_volume_change_percent = 0.0, skin_volume_change_percent = 0.0, linear_skin_volume_change_percent = 0.0;
  double seconds = 0.0;
  Json to_json() const;
};

/// Solves `c` on `solver` and judges the state it ends in.
StabilityOutcome run_stability_case(HeadSolver& solver, const StabilityCase& c, const SolveControls& controls = {});

/// True when the outcome meets the rule above; `why` (if given) says what failed.
bool stability_ok(const StabilityOutcome& o, std::string* why = nullptr);

}  // namespace softdeca::fem
