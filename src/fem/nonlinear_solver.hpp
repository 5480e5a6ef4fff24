#pragma once
// Quasi-static hyperelastic solve with PETSc SNES and load continuation.
//
// Each load step solves min_u E(u; s) with SNES newtonls and a backtracking line search on the
// energy (SNESSetObjective); non-finite energy/residual/Hessian are PETSc domain errors, not
// crashes. A failed step (any SNES_DIVERGED_* reason, KSP failure included) is retried from the
// same start with PSD-projected element tangents (newtonls), then with newtontr; if that fails too the step is cut by 0.5 (down to
// controls.min_step, then the solve stops and reports failure). After an easy step (at most
// `easy_newton_iterations` Newton iterations) the step grows by `growth` (capped at 1 - s).
//
// Tolerances: SNES stops a load step when ||g||_2 < max(atol k L, rtol ||g_0||_2), g_0 the step's
// first residual and k L the model's force scale (Assembler::force_scale(): mean element
// stiffness times bounding-box diagonal), so atol is a displacement relative to the part's size
// (SolveControls). Unless -snes_rtol / -snes_atol / -snes_max_it are given. With the opt-in
// inversion barrier, ||g_0|| is the start's residual without the barrier (reference_residual):
// the barrier's forces at a start with nearly flat tets would loosen the test by orders of
// magnitude (docs/stability.md); without the barrier the test is the one above, unchanged.
//
// Every solve() is independent of the ones before it (a sample's result depends only on the
// sample): it builds its own SNES (with its KSP and PC) and destroys it at the end, and starts
// from the loads at s = 0.
//
// A C++ exception inside a SNES callback (assembler, material) does not cross PETSc's C frames:
// the callback logs it and returns PETSC_ERR_LIB, SNESSolve returns the error and the step counts
// as failed (snes_reason "PETSC_ERROR (message)"), so the continuation retries and cuts back.
//
// KSP/PC come from the options database (no prefix: -ksp_type, -pc_type, ...). Project default
// (set only where the user did not): CG + GAMG with the rigid-body near-null space, see
// docs/fem.md for the measurements behind it.
#include <mpi.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/timer.hpp"
#include "fem/assembly.hpp"
#include "fem/model.hpp"
#include "fem/petsc_util.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

struct ContinuationOptions {
  double growth = 1.5;             ///< step growth after an easy step
  int easy_newton_iterations = 5;  ///< at most this many Newton iterations = easy step
  bool retry_trust_region = true;  ///< retry a failed step with newtontr before cutting back
  bool retry_with_psd_projection = true;  ///< first retry: newtonls with PSD-projected tangents
  /// Predictor: before each step, one linear solve that lifts the change of the loads (prescribed
  /// values, forces, rest shapes) into the free DOFs: K_FF du = -g_F(u; new loads, old Dirichlet
  /// values) - K_FD delta_D. Keeps a moving boundary from inverting the tets next to it.
  bool predictor = true;
};

struct SolverContext;  // SNES callback context (nonlinear_solver.cpp)

class NonlinearSolver {
 public:
  /// `model` must outlive the solver; its loads are set by the LoadFunction given to solve().
  NonlinearSolver(ElasticModel& model, MPI_Comm comm);
  ~NonlinearSolver();
  NonlinearSolver(const NonlinearSolver&) = delete;
  NonlinearSolver& operator=(const NonlinearSolver&) = delete;

  /// Continuation from s = 0 (the current displacement as start, see reset(); load(0, model) is
  /// applied first) to s = 1. Never throws for non-convergence or for an exception inside the
  /// SNES callbacks: stats.converged = false and snes_reason say why.
  SolveStats solve(const LoadFunction& load, const SolveControls& controls = {},
                   const ContinuationOptions& options = {});

  /// Warm start: one SNES solve at s = 1 (no continuation) from `start` (3#V displacement, model
  /// order; its constrained DOFs are replaced by load(1, model)'s prescribed values). The start
  /// must be admissible (finite energy, no inverted tet); otherwise nothing is solved,
  /// stats.converged = false and stats.start_note says why. Where exact Newton fails (indefinite
  /// tangent, stalled line search) it takes a few PSD-projected Newton steps from its last iterate,
  /// then the exact tangent again (solve_phased; -softdeca_psd_phase_its 0: the former retry, one
  /// projected solve from the start). The same fresh-SNES rule as solve(): the result depends only
  /// on the loads and `start`.
  SolveStats solve_from(const Eigen::VectorXd& start, const LoadFunction& load, const SolveControls& controls = {});
  /// solve_from where the caller has just set load(1, model)'s loads and found `start` admissible
  /// at them (start_problem or start_problem_at_current_loads, nothing solved or loaded since):
  /// neither the loads nor the admissibility test are computed again. The same result.
  SolveStats solve_from_checked(const Eigen::VectorXd& start, const SolveControls& controls = {});

  /// Load continuation from s = 0 to 1 as solve(), but from `start` (3#V displacement, model
  /// order; its constrained DOFs replaced by load(0, model)'s prescribed values) instead of the
  /// current displacement.
  SolveStats solve_continuation_from(const Eigen::VectorXd& start, const LoadFunction& load,
                                     const SolveControls& controls = {});

  /// Why `start` (3#V displacement, model order) is not an admissible start of solve_from at
  /// load(1, model)'s loads (its constrained DOFs replaced by their prescribed values): "non-finite
  /// energy" or "<n> inverted tets"; empty if admissible. One energy evaluation; solves nothing.
  std::string start_problem(const Eigen::VectorXd& start, const LoadFunction& load);
  /// start_problem at the loads the model has now (the caller just applied load(1, model)).
  std::string start_problem_at_current_loads(const Eigen::VectorXd& start) { return admissible_start_problem(start); }

  /// Sets the displacement to zero (the rest state).
  void reset();

  /// Current displacement u (PETSc vector, owned by the solver; model-ordered copy via
  /// assembler().gather(displacement())).
  Vec displacement() const { return u_; }
  Assembler& assembler() { return *assembler_; }

 private:
  /// One SNESSolve from u_ with `snes` (made as `type` if empty; destroyed after a PETSc error).
  /// True if it converged.
  bool run_snes(SNESHandle& snes, const char* type, const SolveControls& controls, SolveStats& stats,
                bool set_tolerances = true);
  /// Newton from u_ (solve_from, each load step of solve): exact tangents, PSD-projected phases of `phase` steps (doubled
  /// each time) where the exact step fails (nonlinear_solver.cpp).
  bool solve_phased(const SolveControls& controls, int phase, SolveStats& stats);
  /// The former retry: one newtonls solve with PSD-projected element tangents from u_start_ (the
  /// solve's or load step's start). True if it converged.
  bool retry_projected_from_start(const SolveControls& controls, SolveStats& stats);
  void predict(const Eigen::VectorXd& old_prescribed, SolveStats& stats);
  SNESHandle make_snes(const char* type) const;
  /// start_problem at the loads already set; leaves the start (Dirichlet values applied) in u_start_.
  std::string admissible_start_problem(const Eigen::VectorXd& start);
  /// solve_from's solve from u_start_ (admissible, at load(1)'s loads).
  SolveStats solve_from_admissible(const SolveControls& controls, Timer& total, double assembly0);
  /// ||g(u_)|| without the inversion barrier: the relative stop test's reference (NaN if not finite).
  double reference_residual();
  /// The end of every solve: residual, det F, inverted tets and validity of u_, times.
  void finish(SolveStats& stats, double assembly0, double seconds);
  std::string linear_solver_ = "auto";  // preset of this solve (SolveControls::linear_solver)
  ElasticModel& model_;
  MPI_Comm comm_;
  std::unique_ptr<Assembler> assembler_;
  std::unique_ptr<SolverContext> ctx_;
  // Per solve(): newtonls, and the newtontr retry (made on demand); destroyed at its end.
  SNESHandle snes_, snes_tr_;
  // solve_from's SNESes kept for the next warm solves (SolveControls::keep_warm_solver), by what
  // each was made with: its preset and the options database then (warm_solver_key); a few at most.
  std::map<std::string, SNESHandle> warm_snes_;
  VecHandle u_, r_, u_start_;
  double abs_tol_ = 0.0;  // SNES absolute tolerance of this solve (N): atol * force scale
  int last_iterations_ = 0;
  // Inside solve() without -softdeca_log_load_steps: its load steps' failures, retries and Newton
  // phase switches are summed up in one line at the end instead of logged one by one.
  bool quiet_steps_ = false;
};

/// Sets the project's default linear solver options that every preset shares (-ksp_max_it,
/// GAMG's Chebyshev eigenvalue estimate; the KSP rtol is the preset's, 1e-6 or 1e-4) where the user gave none. Called by
/// NonlinearSolver; exposed for benchmarks.
void set_default_linear_solver_options();

/// Linear solver presets of the Newton steps (SolveControls::linear_solver), measured in
/// docs/fem.md, "Linear solver":
///   "cg-gamg"     CG + GAMG (the default before issue 9), KSP rtol 1e-6
///   "cg-gamg-plain" CG + GAMG with plain (unsmoothed) aggregation (-pc_gamg_agg_nsmooths 0) and
///                 KSP rtol 1e-4: cheaper Galerkin products at every Newton step's set-up (the
///                 mesh scenes' default)
///   "cg-gamg-ew"  CG + GAMG reusing its interpolation over the Newton steps of a solve
///                 (-pc_gamg_reuse_interpolation) and Eisenstat-Walker KSP tolerances (-snes_ksp_ew)
///   "cg-gamg-lag" cg-gamg-ew with the preconditioner rebuilt every 2nd Newton step
///                 (-snes_lag_preconditioner 2)
///   "cg-gamg-once" cg-gamg-ew with plain (unsmoothed) aggregation (-pc_gamg_agg_nsmooths 0) and
///                 the preconditioner built once per SNES solve, at its first Newton step
///                 (-snes_lag_preconditioner 1000000): near the solution the tangent changes little
///                 and the stale preconditioner costs no CG iterations (docs/fem.md, "Measured")
///   "cholmod"     sparse Cholesky (CHOLMOD, preonly), "mumps" sparse LDL^T (MUMPS, preonly); the
///                 symbolic factorisation is kept over the Newton steps of a solve (the pattern
///                 never changes), an indefinite tangent fails and takes the PSD-projected retry
///   "auto"        the measured default (resolve_linear_solver): cg-gamg-once for a warm-started
///                 solve (solve_from), cg-gamg inside the load continuation (solve), at every size
///                 measured on the head (docs/fem.md); mesh scenes default to cg-gamg-plain
///                 (fem/scene.hpp mesh_scene_controls(), measured on the block problem)
/// Applied through the API before SNESSetFromOptions, so -ksp_type, -pc_type, ... override it.
/// InputError(source, field) for an unknown name.
const std::vector<std::string>& linear_solver_names();
std::string resolve_linear_solver(const std::string& preset, int num_dofs, bool warm_start);
void check_linear_solver_name(const std::string& preset, const std::string& source, const std::string& field);

/// Seconds spent so far (main stage, wall) in PETSc's log events of a nonlinear solve, by event
/// name: SNESSolve, and inside it SNESJacobianEval, SNESLineSearch (its objective and function
/// evaluations), KSPSolve, PCSetUp (of it the Galerkin products MatPtAPSymbolic/Numeric and the
/// aggregation MatCoarsen), plus SNESFunctionEval and SNESObjectiveEval wherever they ran.
/// Starts PETSc's default logging if nothing logs yet (then everything before reads 0). A
/// benchmark's breakdown is the difference of two calls (bench solve).
std::map<std::string, double> solver_event_seconds();

}  // namespace softdeca::fem
