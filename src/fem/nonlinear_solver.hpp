#pragma once
// Quasi-static hyperelastic solve with PETSc SNES and load continuation.
//
// Each load step solves min_u E(u; s) with SNES newtonls and a backtracking line search on the
// energy (SNESSetObjective); non-finite energy/residual/Hessian are PETSc domain errors, not
// crashes. A failed step (any SNES_DIVERGED_* reason, KSP failure included) is retried once with
// newtontr (and PSD-projected element tangents) from the same start; if that fails too the step is cut by 0.5 (down to
// controls.min_step, then the solve stops and reports failure). After an easy step (at most
// `easy_newton_iterations` Newton iterations) the step grows by `growth` (capped at 1 - s).
//
// KSP/PC come from the options database (no prefix: -ksp_type, -pc_type, ...). Project default
// (set only where the user did not): CG + GAMG with the rigid-body near-null space, see
// docs/fem.md for the measurements behind it.
#include <mpi.h>
#include <petscsnes.h>

#include <map>
#include <memory>
#include <string>

#include "fem/assembly.hpp"
#include "fem/model.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

struct ContinuationOptions {
  double growth = 1.5;             ///< step growth after an easy step
  int easy_newton_iterations = 5;  ///< at most this many Newton iterations = easy step
  bool retry_trust_region = true;  ///< retry a failed step with newtontr before cutting back
  bool retry_with_psd_projection = true;  ///< the newtontr retry uses PSD-projected element tangents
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

  /// Continuation from s = 0 (the current displacement as start, see reset()) to s = 1.
  /// Never throws for non-convergence: stats.converged = false and snes_reason say why.
  SolveStats solve(const LoadFunction& load, const SolveControls& controls = {},
                   const ContinuationOptions& options = {});

  /// Sets the displacement to zero (the rest state).
  void reset();

  /// Current displacement u (PETSc vector, owned by the solver; model-ordered copy via
  /// assembler().gather(displacement())).
  Vec displacement() const { return u_; }
  Assembler& assembler() { return *assembler_; }
  SNES snes() const { return snes_; }

 private:
  bool run_snes(SNES snes, const SolveControls& controls, SolveStats& stats);
  void predict(const Eigen::VectorXd& old_prescribed, SolveStats& stats);
  ElasticModel& model_;
  MPI_Comm comm_;
  std::unique_ptr<Assembler> assembler_;
  std::unique_ptr<SolverContext> ctx_;
  SNES snes_ = nullptr, snes_tr_ = nullptr;  // newtonls, and the newtontr retry (made on demand)
  Vec u_ = nullptr, r_ = nullptr, u_start_ = nullptr;
  int last_iterations_ = 0;
};

/// Sets the project's default linear solver options (CG + GAMG + esteig settings) where the user
/// gave none. Called by NonlinearSolver; exposed for benchmarks.
void set_default_linear_solver_options();

}  // namespace softdeca::fem
