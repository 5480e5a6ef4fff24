#pragma once
// The head FEM behind HeadSimulator (sample_api.hpp), with the extra outputs the simulate command
// writes (node positions, per-tet fields, volumes). One identity, many samples.
//
// Energy (DESIGN.md §4), with the effects "elasticity" and "muscles": every muscle-layer tet
// det(A_e) V Psi_muscle,k_m(F A_e^-1) (muscle material, E scaled by k_m, the muscle id plays no
// part), every fat tet det(A_f) V Psi_fat(F A_f^-1), with the shape targets
// A_e = exp(s sum_i w_i log S_ie) and A_f = exp(f s sum_i w_i log S_ie), f = fat_targeting
// (effects/muscles.cpp, fem/activation.hpp); without "muscles" A = I and muscle-layer tets use
// Psi_muscle unscaled. Skull-wrap nodes Dirichlet: cranium fixed, mandible rigid (effect "jaw"),
// blended across the seam, unsupported wrap nodes free (skull_constraints.hpp). Solved by
// fem-core's NonlinearSolver (SNES newtonls + continuation): activation and jaw ramp with s in
// [0, 1]. Each solve() is independent of the samples solved before it (nonlinear_solver.hpp),
// except with the effect "inertia", whose solves are the time steps of a sequence.
#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/sample_api.hpp"
#include "fem/skull_constraints.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

class HeadSolver {
 public:
  /// `effects`: names from effect_registry(); InputError(source, "effects") on unknown ones.
  /// `skull`: how the skull wrap is constrained (seam blend, freed nodes; skull_constraints.hpp).
  HeadSolver(const lhm::HeadModel& model, const std::vector<std::string>& effects, MPI_Comm comm,
             const std::string& source = "effects", const SkullConstraintOptions& skull = {});
  ~HeadSolver();
  HeadSolver(const HeadSolver&) = delete;
  HeadSolver& operator=(const HeadSolver&) = delete;

  /// Quasi-static solve. Never throws for non-convergence. Where it starts (controls.start,
  /// reported in result.stats.start):
  ///   kShapes (default): the warm start X + sum_i w_i u_i (activation extensions; the jaw's
  ///     prescribed motion on the skull wrap), one Newton solve at s = 1, if that start is
  ///     admissible (finite energy, no inverted tet; NonlinearSolver::solve_from). When it is
  ///     not: the partial warm start (still "warm"), the extension with the jaw at the largest
  ///     admissible fraction of its motion (bisection), then the jaw's continuation to 1
  ///     (docs/fem-head.md). Load continuation from rest when neither is admissible, when the
  ///     warm solve fails or ends with inverted tets ("fallback"), or without the "muscles"
  ///     effect ("rest continuation").
  ///   kPrevious: from `previous` (#N by 3 node positions, e.g. the last frame's
  ///     node_positions()), then as kShapes. Without `previous` the same as kShapes.
  ///   kRest: load continuation from rest (the only start before issue 9).
  /// Each start is a function of the sample (and `previous`), so the result is too.
  SampleResult solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                     const SolveControls& controls = {}, const RowMatX3d* previous = nullptr);
  /// With the effect "inertia" each solve is the next time step of a sequence (its first solve
  /// static); this starts a new sequence (the next solve is static again).
  void restart_sequence();

  /// Skin detail layer (default on): result.skin = embedded FEM skin + D(w) - B sum_i w_i u_i,
  /// D(w) the linear rig's skin displacement, B the embedding, u_i the activation extensions:
  /// the part of the rig's motion the tets cannot carry rides on the FEM skin. Off (or without
  /// the "muscles" effect): result.skin = the embedded FEM skin. result.embedded is always the
  /// latter.
  void set_skin_detail(bool on);
  bool skin_detail() const;

  /// Clamp element tangents to PSD (solver option; default off).
  void set_project_psd(bool on);

  // ---- state of the last solve ----
  /// Deformed node positions, #N by 3 (every rank).
  RowMatX3d node_positions() const;
  /// Per-tet det F and energy density (MPa), model tet order.
  void tet_fields(std::vector<double>* det_F, std::vector<double>* psi) const;
  /// Total energy E (N mm) under the last solve's loads (s = 1): at its solution, and at the rest
  /// state (free nodes at rest, constrained nodes at their prescribed values). False where a
  /// value is not finite. For stability checks: a solution's energy lies below the rest state's.
  bool energies(double* at_rest, double* at_solution) const;

  /// Sum of fat-tet volumes (mm^3) for node positions X (#N by 3).
  double fat_volume(const RowMatX3d& X) const;
  /// Skin positions (#S by 3) from node positions through the embedding:
  /// skin_rest + sum_a b_a (X_a - X_rest_a) (exact at rest, also for vertices outside the tets).
  RowMatX3d skin_from_nodes(const RowMatX3d& X) const;

  const lhm::HeadModel& head() const;
  /// The effective skull-wrap constraints (Dirichlet classes and jaw shares).
  const SkullConstraints& skull() const;
  const std::vector<std::string>& effect_names() const;
  /// Per-effect reports (activation figures, ...), and the build time of the simulator (s).
  Json report() const;
  double build_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace softdeca::fem
