// SNES newtonls + energy line search, newtontr retry, load continuation with cutback/growth.
#include "fem/nonlinear_solver.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "fem/petsc_session.hpp"

namespace softdeca::fem {

struct SolverContext {
  Assembler* assembler;
  std::string error;  ///< message of the last C++ exception a callback caught (empty: none)
  int limited_steps = 0;  ///< Newton directions the node-set term's step bound shortened (this solve)
  // The last objective evaluation of this SNESSolve (the loads do not change inside one): the bt
  // line search evaluates the objective at each Newton step's start, which is the point its
  // last accepted trial evaluated (copied into the iterate). Off with remember_energy = false.
  bool remember_energy = false;
  bool energy_known = false;
  double energy = 0.0;
  VecHandle energy_at;
  // With remember_energy (and no node-set term): the objective callback computes the gradient in
  // the same element pass (Assembler::energy_and_gradient) and the function callback returns it
  // for a bitwise-equal iterate: bt evaluates the function at the point its accepted trial's
  // objective was evaluated at. Off with -softdeca_gradient_with_objective 0.
  bool gradient_with_energy = false;
  bool gradient_known = false;
  bool gradient_finite = false;
  VecHandle gradient;
};

namespace {
using Ctx = SolverContext;

// The SNES callbacks. They run inside PETSc's C frames, which a C++ exception must not cross:
// each catches everything, logs it, keeps the message in the context and returns PETSC_ERR_LIB
// (SNESSolve then returns that error; run_snes turns it into a failed step). Outside a material's
// domain is not an error: +inf objective (bt backtracks) or a SNES domain error.
PetscErrorCode callback_failed(Ctx* ctx, const char* callback, const char* what) {
  ctx->error = std::string(callback) + ": " + what;
  log::error("SNES %s callback: %s", callback, what);
  SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "%s", ctx->error.c_str());
}

PetscErrorCode objective_cb(SNES, Vec u, PetscReal* E, void* p) {
  PetscFunctionBeginUser;
  Ctx* ctx = static_cast<Ctx*>(p);
  try {
    if (ctx->energy_known) {
      PetscBool same = PETSC_FALSE;
      PetscCall(VecEqual(u, ctx->energy_at, &same));  // bitwise, all ranks
      if (same) {
        *E = ctx->energy;
        PetscFunctionReturn(0);
      }
    }
    double e = 0.0;
    ctx->gradient_known = false;
    if (ctx->remember_energy && ctx->gradient_with_energy) {
      if (!ctx->gradient) PetscCall(VecDuplicate(u, ctx->gradient.out()));
      bool finite = false;
      *E = ctx->assembler->energy_and_gradient(u, &e, ctx->gradient, &finite) ? e : PETSC_INFINITY;
      ctx->gradient_finite = finite;
      ctx->gradient_known = true;
    } else {
      *E = ctx->assembler->energy(u, &e) ? e : PETSC_INFINITY;
    }
    if (ctx->remember_energy) {
      if (!ctx->energy_at) PetscCall(VecDuplicate(u, ctx->energy_at.out()));
      PetscCall(VecCopy(u, ctx->energy_at));
      ctx->energy = *E;
      ctx->energy_known = true;
    }
  } catch (const std::exception& e) {
    return callback_failed(ctx, "objective", e.what());
  } catch (...) {
    return callback_failed(ctx, "objective", "unknown exception");
  }
  PetscFunctionReturn(0);
}

PetscErrorCode function_cb(SNES snes, Vec u, Vec g, void* p) {
  PetscFunctionBeginUser;
  Ctx* ctx = static_cast<Ctx*>(p);
  try {
    if (ctx->gradient_known) {  // computed with the last objective, at energy_at
      PetscBool same = PETSC_FALSE;
      PetscCall(VecEqual(u, ctx->energy_at, &same));  // bitwise, all ranks
      if (same) {
        PetscCall(VecCopy(ctx->gradient, g));
        if (!ctx->gradient_finite) PetscCall(SNESSetFunctionDomainError(snes));
        PetscFunctionReturn(0);
      }
    }
    if (!ctx->assembler->gradient(u, g)) PetscCall(SNESSetFunctionDomainError(snes));
  } catch (const std::exception& e) {
    return callback_failed(ctx, "function", e.what());
  } catch (...) {
    return callback_failed(ctx, "function", "unknown exception");
  }
  PetscFunctionReturn(0);
}

PetscErrorCode jacobian_cb(SNES snes, Vec u, Mat /*H*/, Mat P, void* p) {
  PetscFunctionBeginUser;
  Ctx* ctx = static_cast<Ctx*>(p);
  try {
    if (!ctx->assembler->hessian(u, P)) PetscCall(SNESSetJacobianDomainError(snes));
  } catch (const std::exception& e) {
    return callback_failed(ctx, "Jacobian", e.what());
  } catch (...) {
    return callback_failed(ctx, "Jacobian", "unknown exception");
  }
  PetscFunctionReturn(0);
}

// Line-search pre-check of newtonls (which steps u -> u - lambda y): y is shortened to the largest
// fraction of the step that the model's node-set term admits (contact: no intersection along it),
// so every line-search trial stays on the safe segment.
PetscErrorCode step_limit_cb(SNESLineSearch, Vec u, Vec y, PetscBool* changed, void* p) {
  PetscFunctionBeginUser;
  Ctx* ctx = static_cast<Ctx*>(p);
  *changed = PETSC_FALSE;
  try {
    PetscCall(VecScale(y, -1.0));
    const double t = ctx->assembler->node_term_step_bound(u, y);
    PetscCall(VecScale(y, -1.0));
    if (t < 1.0) {
      PetscCall(VecScale(y, t));
      *changed = PETSC_TRUE;
      ++ctx->limited_steps;
    }
  } catch (const std::exception& e) {
    return callback_failed(ctx, "step limit", e.what());
  } catch (...) {
    return callback_failed(ctx, "step limit", "unknown exception");
  }
  PetscFunctionReturn(0);
}

bool user_set(const char* name) {
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsHasName(nullptr, nullptr, name, &set));
  return set;
}

/// -snes_rtol, -snes_atol or -snes_max_it on the command line: they replace the solve's own
/// stopping test (SolveControls) and select the former retries instead of the phases.
bool tolerances_from_command_line() {
  return user_set("-snes_rtol") || user_set("-snes_atol") || user_set("-snes_max_it");
}

/// Newton steps of solve_from's first PSD-projected phase (0: the former retry, one projected solve
/// from the start); -softdeca_psd_phase_its overrides it.
int psd_phase_iterations() {
  PetscInt n = 2;  // measured (docs/fem.md, "Warm start: projected Newton only while needed")
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetInt(nullptr, nullptr, "-softdeca_psd_phase_its", &n, &set));
  return static_cast<int>(n);
}

/// Whether solve_phased begins with its PSD-projected phase: SolveControls::projected_first,
/// unless -softdeca_psd_first says otherwise.
bool psd_phase_first(const SolveControls& c) {
  PetscBool first = c.projected_first ? PETSC_TRUE : PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_psd_first", &first, nullptr));
  return first == PETSC_TRUE;
}

/// Newton with PSD-projected phases where exact Newton fails (solve_phased), rather than the
/// former retry: unless the tangents are projected anyway (`projected`), the phases are switched
/// off (-softdeca_psd_phase_its 0) or the stopping test comes from the command line.
bool phases_on(bool projected) {
  return !projected && psd_phase_iterations() > 0 && !tolerances_from_command_line();
}

/// -softdeca_log_load_steps: log every failed load step of a continuation (its retries and its
/// cut), as well as the one summary line of a continuation that had to cut its step.
bool log_load_steps() {
  PetscBool on = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_log_load_steps", &on, nullptr));
  return on == PETSC_TRUE;
}

/// Whether the objective callback returns the energy it computed last for the same iterate
/// (SolverContext): with SolveControls::keep_warm_solver, unless -softdeca_remember_objective 0.
bool remember_objective(const SolveControls& c) {
  PetscBool on = PETSC_TRUE, set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_remember_objective", &on, &set));
  return c.keep_warm_solver && on;
}

/// Whether the objective callback computes the gradient too (SolverContext::gradient_with_energy;
/// with remember_objective), unless -softdeca_gradient_with_objective 0.
bool gradient_with_objective() {
  PetscBool on = PETSC_TRUE, set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_gradient_with_objective", &on, &set));
  return on == PETSC_TRUE;
}

/// Whether solve_from keeps its SNES (KSP, PC) for the next warm solve: asked for by the controls,
/// not switched off by -softdeca_keep_warm_pc 0, and no node-set term (contact adds and drops
/// pair blocks: the preconditioner's graph is not the same from frame to frame).
bool keep_warm_solver(const SolveControls& c, const ElasticModel& model) {
  PetscBool on = PETSC_TRUE, set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_keep_warm_pc", &on, &set));
  return c.keep_warm_solver && on && !model.node_term;
}

/// -softdeca_ksp_newton_floor (default on for cg-gamg-once, the warm start's preset of "auto"; off
/// for the other iterative presets; 0 / 1 sets it for all of them): CG measures the true residual ||F + J s|| (KSP norm
/// "unpreconditioned", the quantity Eisenstat-Walker's forcing bounds) and stops once it is below
/// half of the Newton stopping test, max(atol, rtol ||F(start)||): a linear solve past that point
/// cannot lower the Newton residual below what the test asks (F(x + s) = F + J s + O(|s|^2)),
/// and Eisenstat-Walker's forcing alone asks for 3e-3 at a single shape's last Newton step, where
/// 2e-2 would pass the test (Kelley, "Iterative Methods for Linear and Nonlinear Equations" 6.3).
bool ksp_newton_floor(const std::string& preset) {
  if (preset == "cholmod" || preset == "mumps") return false;
  PetscBool on = preset == "cg-gamg-once" ? PETSC_TRUE : PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetBool(nullptr, nullptr, "-softdeca_ksp_newton_floor", &on, nullptr));
  return on == PETSC_TRUE;
}

/// SNES update at each Newton step's start (ksp_newton_floor): at step 0 (||F|| of the start
/// known) the KSP absolute tolerance becomes half the Newton stopping test; Eisenstat-Walker sets
/// only the relative one (KSPSetTolerances keeps what it is given PETSC_DEFAULT for).
PetscErrorCode newton_floor_update_cb(SNES snes, PetscInt step) {
  PetscFunctionBeginUser;
  if (step == 0) {
    PetscReal fnorm = 0.0, atol = 0.0, rtol = 0.0, stol = 0.0;
    PetscInt maxit = 0, maxf = 0;
    KSP ksp = nullptr;
    PetscCall(SNESGetFunctionNorm(snes, &fnorm));
    PetscCall(SNESGetTolerances(snes, &atol, &rtol, &stol, &maxit, &maxf));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPSetTolerances(ksp, PETSC_DEFAULT, 0.5 * std::max(atol, rtol * fnorm), PETSC_DEFAULT, PETSC_DEFAULT));
  }
  PetscFunctionReturn(0);
}

/// What a kept warm SNES was made with: the preset and every option in the database (its
/// SNESSetFromOptions read them), so that a solve under other options (bench solve's per-config
/// options, study accuracy's -ksp_rtol) makes its own instead of inheriting the last one's.
constexpr std::size_t kKeptWarmSolvers = 8;  // bench solve interleaves a few configurations
std::string warm_solver_key(const std::string& preset) { return preset + " " + petsc_options_in_use(); }

}  // namespace

void set_default_linear_solver_options() {
  // Shared by the presets (which set KSP and PC types through the API, see apply_linear_solver):
  // GAMG's Chebyshev smoothers with a 20-iteration eigenvalue estimate and a 1.2 safety factor
  // (PETSc's default estimate let CG report an "indefinite" preconditioner on stretched steps).
  // (KSP rtol: per preset, through the API in apply_linear_solver, so -ksp_rtol overrides it.)
  set_default_option("-ksp_max_it", "2000");
  set_default_option("-mg_levels_ksp_chebyshev_esteig", "0,0.2,0,1.2");
  set_default_option("-pc_gamg_esteig_ksp_max_it", "20");  // GAMG computes the estimate itself
}

namespace {
const char* const kPresets[] = {"auto",         "cg-gamg",  "cg-gamg-plain", "cg-gamg-ew", "cg-gamg-lag",
                                "cg-gamg-once", "cholmod", "mumps"};

/// KSP relative tolerance of the iterative presets (Eisenstat-Walker's replace it), and the looser
/// one of cg-gamg-plain: Newton's convergence did not need more (block problem: the same Newton
/// its at 1e-4 as at 1e-6; 1e-3 added Newton its; docs/fem.md, "Measured").
constexpr PetscReal kKspRtol = 1e-6;
constexpr PetscReal kKspRtolPlain = 1e-4;

/// cg-gamg-once's preconditioner lag: larger than any Newton step count, so SNES rebuilds the
/// preconditioner only at the first step of each SNESSolve ((iteration) mod lag == 0; the lag does
/// not persist over solves, PETSc's default), i.e. once per solve or projected phase.
constexpr PetscInt kLagOncePerSolve = 1000000;

/// The preset's KSP/PC/SNES settings, through the API (SNESSetFromOptions afterwards lets the
/// options database override each of them).
void apply_linear_solver(const std::string& preset, SNES snes) {
  KSP ksp = nullptr;
  PC pc = nullptr;
  SOFTDECA_PETSC(SNESGetKSP(snes, &ksp));
  SOFTDECA_PETSC(KSPGetPC(ksp, &pc));
  if (preset == "cholmod" || preset == "mumps") {
    SOFTDECA_PETSC(KSPSetType(ksp, KSPPREONLY));
    SOFTDECA_PETSC(PCSetType(pc, PCCHOLESKY));
    SOFTDECA_PETSC(PCFactorSetMatSolverType(pc, preset == "cholmod" ? MATSOLVERCHOLMOD : MATSOLVERMUMPS));
    return;
  }
  SOFTDECA_PETSC(KSPSetType(ksp, KSPCG));
  SOFTDECA_PETSC(PCSetType(pc, PCGAMG));
  const bool plain = preset == "cg-gamg-plain";
  SOFTDECA_PETSC(KSPSetTolerances(ksp, plain ? kKspRtolPlain : kKspRtol, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
  if (preset == "cg-gamg") return;
  if (plain) {
    // Plain aggregation: P is the aggregates' rigid-body modes, sparser than the smoothed P, so the
    // Galerkin products of every Newton step's set-up cost a fifth (block: PCSetUp 2.5 -> 0.6 s)
    // for 2x the CG iterations at 82,944 tets.
    SOFTDECA_PETSC(PCGAMGSetNSmooths(pc, 0));
    return;
  }
  SOFTDECA_PETSC(PCGAMGSetReuseInterpolation(pc, PETSC_TRUE));
  SOFTDECA_PETSC(SNESKSPSetUseEW(snes, PETSC_TRUE));
  if (preset == "cg-gamg-lag") SOFTDECA_PETSC(SNESSetLagPreconditioner(snes, 2));
  if (preset == "cg-gamg-once") {
    SOFTDECA_PETSC(SNESSetLagPreconditioner(snes, kLagOncePerSolve));
    SOFTDECA_PETSC(PCGAMGSetNSmooths(pc, 0));  // plain aggregation: a fifth of the set-up's cost (measured)
  }
}

/// With a node-set term (the contact barrier): the Chebyshev smoothers estimate D^-1 H's extreme
/// eigenvalues themselves, again whenever their matrix changes, instead of taking GAMG's
/// smoothed-aggregation estimates. Within one SNES, GAMG keeps its first set-up's prolongators
/// and those estimates (-info: "RAP after first solve"); once the lips touch, the barrier's pair
/// blocks raise the largest eigenvalue of a coarse level's D^-1 A far past that bound (L2
/// contact_mouth_close, 2 ranks: 1.83 estimated at rest, 10.3 in contact), the smoother amplifies
/// those modes and CG stops with DIVERGED_INDEFINITE_PC (docs/stability.md).
/// A no-op for the direct solvers; -pc_gamg_use_sa_esteig overrides it.
void use_current_smoother_bounds(SNES snes) {
  KSP ksp = nullptr;
  PC pc = nullptr;
  SOFTDECA_PETSC(SNESGetKSP(snes, &ksp));
  SOFTDECA_PETSC(KSPGetPC(ksp, &pc));
  SOFTDECA_PETSC(PCGAMGSetUseSAEstEig(pc, PETSC_FALSE));
}

/// "KSP/PC[/package]" of a SNES after SNESSetFromOptions (what the options database made of the preset).
std::string ksp_pc_text(SNES snes) {
  KSP ksp = nullptr;
  PC pc = nullptr;
  SOFTDECA_PETSC(SNESGetKSP(snes, &ksp));
  SOFTDECA_PETSC(KSPGetPC(ksp, &pc));
  KSPType kt = nullptr;
  PCType pt = nullptr;
  SOFTDECA_PETSC(KSPGetType(ksp, &kt));
  SOFTDECA_PETSC(PCGetType(pc, &pt));
  std::string text = std::string(kt ? kt : "?") + "/" + (pt ? pt : "?");
  PetscBool factor = PETSC_FALSE;
  SOFTDECA_PETSC(PetscObjectTypeCompareAny(reinterpret_cast<PetscObject>(pc), &factor, PCCHOLESKY, PCLU, ""));
  if (factor) {
    MatSolverType package = nullptr;
    SOFTDECA_PETSC(PCFactorGetMatSolverType(pc, &package));
    if (package) text += std::string("/") + package;
  }
  return text;
}

}  // namespace

const std::vector<std::string>& linear_solver_names() {
  static const std::vector<std::string> names(std::begin(kPresets), std::end(kPresets));
  return names;
}

// Measured (docs/fem.md, "Linear solver" and "Measured"): from a warm start (a few Newton steps
// near the solution) GAMG with Eisenstat-Walker tolerances, plain aggregation and one
// preconditioner per solve is fastest (half the time of cg-gamg-lag, the default before it, over
// the 20 bench expressions at L4-K2); inside the continuation Eisenstat-Walker's loose early
// solves doubled the Newton iterations (8 -> 15 on the head), so there plain CG + GAMG stays
// (mesh scenes default to cg-gamg-plain instead: fem/scene.hpp mesh_scene_controls()).
// Sparse Cholesky lost at every size measured (reference BLAS).
std::string resolve_linear_solver(const std::string& preset, int /*num_dofs*/, bool warm_start) {
  if (preset != "auto") return preset;
  return warm_start ? "cg-gamg-once" : "cg-gamg";
}

std::map<std::string, double> solver_event_seconds() {
  static const char* const kEvents[] = {"SNESSolve",  "SNESJacobianEval", "SNESLineSearch",  "KSPSolve",
                                        "PCSetUp",    "MatPtAPSymbolic",  "MatPtAPNumeric",  "MatCoarsen",
                                        "SNESFunctionEval", "SNESObjectiveEval"};
  PetscBool active = PETSC_FALSE;
  SOFTDECA_PETSC(PetscLogIsActive(&active));
  if (!active) SOFTDECA_PETSC(PetscLogDefaultBegin());
  // The packages register their events when first initialised.
  SOFTDECA_PETSC(SNESInitializePackage());
  SOFTDECA_PETSC(KSPInitializePackage());
  SOFTDECA_PETSC(PCInitializePackage());
  SOFTDECA_PETSC(MatInitializePackage());
  std::map<std::string, double> out;
  for (const char* name : kEvents) {
    PetscLogEvent id = 0;
    SOFTDECA_PETSC(PetscLogEventGetId(name, &id));
    PetscEventPerfInfo info{};
    SOFTDECA_PETSC(PetscLogEventGetPerfInfo(0, id, &info));
    out[name] = info.time;
  }
  return out;
}

void check_linear_solver_name(const std::string& preset, const std::string& source, const std::string& field) {
  const auto& n = linear_solver_names();
  if (std::find(n.begin(), n.end(), preset) != n.end()) return;
  std::string known;
  for (const auto& k : n) known += (known.empty() ? "" : ", ") + k;
  throw InputError(source, field, "unknown linear solver '" + preset + "' (expected one of: " + known + ")");
}

NonlinearSolver::NonlinearSolver(ElasticModel& model, MPI_Comm comm) : model_(model), comm_(comm) {
  set_default_linear_solver_options();
  assembler_ = std::make_unique<Assembler>(model_, comm_);
  u_ = assembler_->create_vector();
  r_ = assembler_->create_vector();
  u_start_ = assembler_->create_vector();
  ctx_ = std::make_unique<Ctx>(Ctx{assembler_.get(), {}});
}

NonlinearSolver::~NonlinearSolver() = default;

SNESHandle NonlinearSolver::make_snes(const char* type) const {
  SNESHandle snes;
  SOFTDECA_PETSC(SNESCreate(comm_, snes.out()));
  SOFTDECA_PETSC(SNESSetType(snes, SNESNEWTONLS));
  SOFTDECA_PETSC(SNESSetObjective(snes, objective_cb, ctx_.get()));
  SOFTDECA_PETSC(SNESSetFunction(snes, r_, function_cb, ctx_.get()));
  SOFTDECA_PETSC(SNESSetJacobian(snes, assembler_->matrix(), assembler_->matrix(), jacobian_cb, ctx_.get()));
  SNESLineSearch ls = nullptr;
  SOFTDECA_PETSC(SNESGetLineSearch(snes, &ls));
  SOFTDECA_PETSC(SNESLineSearchSetType(ls, SNESLINESEARCHBT));
  apply_linear_solver(linear_solver_, snes);
  if (model_.node_term) use_current_smoother_bounds(snes);
  if (ksp_newton_floor(linear_solver_)) {
    KSP ksp = nullptr;
    SOFTDECA_PETSC(SNESGetKSP(snes, &ksp));
    SOFTDECA_PETSC(KSPSetNormType(ksp, KSP_NORM_UNPRECONDITIONED));
    SOFTDECA_PETSC(SNESSetUpdate(snes, newton_floor_update_cb));
  }
  SOFTDECA_PETSC(SNESSetFromOptions(snes));
  if (model_.node_term) {
    SOFTDECA_PETSC(SNESGetLineSearch(snes, &ls));  // after SetFromOptions: the line search it chose
    SOFTDECA_PETSC(SNESLineSearchSetPreCheck(ls, step_limit_cb, ctx_.get()));
  }
  if (std::string(type) != SNESNEWTONLS) SOFTDECA_PETSC(SNESSetType(snes, type));  // the retry: newtontr
  return snes;
}

void NonlinearSolver::reset() { SOFTDECA_PETSC(VecSet(u_, 0.0)); }

bool NonlinearSolver::run_snes(SNESHandle& snes, const char* type, const SolveControls& c, SolveStats& stats,
                               bool set_tolerances) {
  if (!snes) snes = make_snes(type);
  if (stats.ksp_pc.empty()) stats.ksp_pc = ksp_pc_text(snes);
  if (set_tolerances && !tolerances_from_command_line()) {
    if (has_inversion_barrier(model_)) {  // SNES's own rtol would take the barrier's forces at the start
      const double g0 = reference_residual();
      const double stop = std::isfinite(g0) ? std::max(abs_tol_, c.rtol * g0) : abs_tol_;
      SOFTDECA_PETSC(SNESSetTolerances(snes, stop, 0.0, PETSC_DEFAULT, c.max_newton, 1000000));
    } else {
      SOFTDECA_PETSC(SNESSetTolerances(snes, abs_tol_, c.rtol, PETSC_DEFAULT, c.max_newton, 1000000));
    }
  }
  assembler_->apply_dirichlet(u_);
  const double assembly_before = assembler_->times().assembly;
  ctx_->error.clear();
  ctx_->energy_known = false;  // the loads or the tangent kind may have changed since the last SNESSolve
  ctx_->gradient_known = false;
  ctx_->remember_energy = remember_objective(c);
  ctx_->gradient_with_energy = gradient_with_objective() && !model_.node_term;
  Timer timer;
  const PetscErrorCode ierr = SNESSolve(snes, nullptr, u_);  // an error is a failed step, not a throw
  const double inside = timer.seconds();
  const double assembly = assembler_->times().assembly - assembly_before;
  stats.linear_solve_seconds += std::max(0.0, inside - assembly);
  PetscInt its = 0;
  SOFTDECA_PETSC(SNESGetIterationNumber(snes, &its));
  stats.newton_iterations += static_cast<int>(its);
  last_iterations_ = static_cast<int>(its);
  if (ierr != 0) {
    const std::string why = ctx_->error.empty() ? petsc_error_text(ierr, "SNESSolve") : ctx_->error;
    stats.snes_reason = "PETSC_ERROR (" + why + ")";
    stats.residual_norm = NAN;
    snes.reset();  // left mid-iteration: the next try gets a new one
    return false;
  }
  SNESConvergedReason reason = SNES_CONVERGED_ITERATING;
  SOFTDECA_PETSC(SNESGetConvergedReason(snes, &reason));
  stats.snes_reason = SNESConvergedReasons[reason];
  PetscReal fnorm = 0.0;
  SOFTDECA_PETSC(SNESGetFunctionNorm(snes, &fnorm));
  stats.residual_norm = fnorm;
  return reason > 0;
}

void NonlinearSolver::predict(const Eigen::VectorXd& old_prescribed, SolveStats& stats) {
  Assembler& a = *assembler_;
  const Eigen::VectorXd new_prescribed = model_.prescribed_u;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(model_.num_dofs());
  if (old_prescribed.size() == new_prescribed.size()) delta = new_prescribed - old_prescribed;
  else if (new_prescribed.size() == model_.num_dofs()) delta = new_prescribed;
  // Linearise at the previous state (old Dirichlet values), with the new forces / rest shapes.
  if (old_prescribed.size() == model_.num_dofs()) model_.prescribed_u = old_prescribed;
  else model_.prescribed_u = Eigen::VectorXd::Zero(model_.num_dofs());
  const VecHandle rhs = a.create_vector(), coupling = a.create_vector(), du = a.create_vector();
  const double assembly_before = a.times().assembly;
  Timer timer;
  bool ok = false;
  try {
    ok = a.gradient(u_, rhs) && a.dirichlet_coupling(u_, delta, coupling) && a.hessian(u_, a.matrix());
  } catch (...) {
    model_.prescribed_u = new_prescribed;
    throw;
  }
  model_.prescribed_u = new_prescribed;
  if (ok) {
    SOFTDECA_PETSC(VecAXPY(rhs, 1.0, coupling));
    SOFTDECA_PETSC(VecScale(rhs, -1.0));
    KSP ksp = nullptr;
    SOFTDECA_PETSC(SNESGetKSP(snes_, &ksp));
    SOFTDECA_PETSC(KSPSetOperators(ksp, a.matrix(), a.matrix()));
    SOFTDECA_PETSC(KSPSolve(ksp, rhs, du));
    KSPConvergedReason reason;
    SOFTDECA_PETSC(KSPGetConvergedReason(ksp, &reason));
    ok = reason > 0;
  }
  if (ok) {
    // Accept the largest of 1, 1/2, 1/4, 1/8 of the step that lowers the energy (with the new
    // loads); a linear prediction of a large force step can overshoot far into distortion.
    a.apply_dirichlet(u_);
    double E0 = 0.0;
    const bool start_finite = a.energy(u_, &E0);
    const VecHandle trial = a.create_vector();
    bool accepted = false;
    // The node-set term's step limit (contact: no intersection created by the prediction).
    const double limit = a.node_term_step_bound(u_, du);
    if (limit < 1.0) {
      SOFTDECA_PETSC(VecScale(du, limit));
      ++ctx_->limited_steps;
    }
    for (double alpha = 1.0; alpha >= 0.125 && !accepted; alpha *= 0.5) {
      SOFTDECA_PETSC(VecWAXPY(trial, alpha, du, u_));
      double E = 0.0;
      accepted = a.energy(trial, &E) && (!start_finite || E < E0);
    }
    if (accepted) SOFTDECA_PETSC(VecCopy(trial, u_));
  }
  stats.linear_solve_seconds += std::max(0.0, timer.seconds() - (a.times().assembly - assembly_before));
}

SolveStats NonlinearSolver::solve(const LoadFunction& load, const SolveControls& controls,
                                  const ContinuationOptions& options) {
  Timer total;
  SolveStats stats;
  const double assembly0 = assembler_->times().assembly;
  // Nothing of an earlier solve may reach this one: the loads of the start state (not those the
  // last solve ended with: the first predictor step lifts their difference), a new SNES with a
  // new KSP and PC (GAMG hierarchy, Chebyshev eigenvalue estimates and their random start
  // vectors), the absolute tolerance from the current materials.
  load(0.0, model_);
  last_iterations_ = 0;
  abs_tol_ = controls.atol * assembler_->force_scale();
  linear_solver_ = resolve_linear_solver(controls.linear_solver, model_.num_dofs(), false);
  stats.linear_solver = linear_solver_;
  snes_ = make_snes(SNESNEWTONLS);
  snes_tr_.reset();
  double s = 0.0, ds = std::clamp(controls.initial_step, controls.min_step, 1.0);
  bool failed = false;
  // The per-step lines go to -softdeca_log_load_steps; by default one summary line (below).
  const bool step_lines = log_load_steps();
  quiet_steps_ = !step_lines;
  struct QuietSteps {  // back to false also when a step throws
    bool& quiet;
    ~QuietSteps() { quiet = false; }
  } quiet_while_solving{quiet_steps_};
  double smallest_failed_step = 1.0;
  std::string first_failure;
  while (s < 1.0 && !failed) {
    double s_try = std::min(1.0, s + ds);
    if (1.0 - s_try < 1e-12) s_try = 1.0;
    SOFTDECA_PETSC(VecCopy(u_, u_start_));
    const Eigen::VectorXd old_prescribed = model_.prescribed_u;
    load(s_try, model_);
    if (options.predictor) {
      if (!snes_) snes_ = make_snes(SNESNEWTONLS);  // its KSP solves the predictor
      try {
        predict(old_prescribed, stats);
      } catch (const std::exception& e) {
        log::warn("load step s=%.4g: predictor failed (%s); solving without it", s_try, e.what());
        SOFTDECA_PETSC(VecCopy(u_start_, u_));
      }
    }
    const bool projected = model_.project_psd;
    const bool phased = options.retry_with_psd_projection && phases_on(projected);
    bool ok = phased ? solve_phased(controls, psd_phase_iterations(), stats)
                     : run_snes(snes_, SNESNEWTONLS, controls, stats);
    // Retries from the last converged state: (1) newtonls with PSD-projected element tangents
    // (an indefinite Hessian is the usual reason CG fails inside Newton under compression or
    // large rotation), (2) newtontr, also projected.
    if (!ok && options.retry_with_psd_projection && !projected) {
      if (step_lines)
        log::info("load step s=%.4g: %s; retrying with PSD-projected tangents", s_try, stats.snes_reason.c_str());
      ok = retry_projected_from_start(controls, stats);
    }
    // (not with a node-set term: newtontr's steps bypass the line search and its step limit)
    if (!ok && options.retry_trust_region && !model_.node_term) {
      if (step_lines) log::info("load step s=%.4g: %s; retrying with newtontr", s_try, stats.snes_reason.c_str());
      SOFTDECA_PETSC(VecCopy(u_start_, u_));
      model_.project_psd = options.retry_with_psd_projection || projected;
      ok = run_snes(snes_tr_, SNESNEWTONTR, controls, stats);
      model_.project_psd = projected;
    }
    if (ok) {
      s = s_try;
      ++stats.load_steps;
      if (last_iterations_ <= options.easy_newton_iterations) ds = std::min(1.0, ds * options.growth);
      continue;
    }
    SOFTDECA_PETSC(VecCopy(u_start_, u_));
    load(s, model_);  // back to the loads of the last converged state
    ++stats.cutbacks;
    smallest_failed_step = std::min(smallest_failed_step, s_try - s);
    if (first_failure.empty()) first_failure = stats.snes_reason;
    ds *= 0.5;
    if (step_lines)
      log::info("load step s=%.4g failed (%s): cutting the step to %.4g", s_try, stats.snes_reason.c_str(), ds);
    if (ds < controls.min_step) failed = true;
  }
  quiet_steps_ = false;  // the Newton phases of whatever follows log again
  // One line per continuation that cut its step: how often, the smallest step that failed, the
  // last failure's SNES reason and the first one's where it differs (each step:
  // -softdeca_log_load_steps).
  const std::string first_note = first_failure == stats.snes_reason ? "" : "; the first failure " + first_failure;
  if (failed)
    log::info("load continuation failed at s=%.4g after %d cutbacks: the smallest step tried %.4g failed (%s%s), "
              "half of it is below min_step %.4g%s", s, stats.cutbacks, smallest_failed_step, stats.snes_reason.c_str(),
              first_note.c_str(), controls.min_step, step_lines ? "" : "; -softdeca_log_load_steps logs each step");
  else if (stats.cutbacks > 0)
    log::info("load continuation: %d load steps after %d cutbacks (the smallest failed step %.4g, the first failure %s)",
              stats.load_steps, stats.cutbacks, smallest_failed_step, first_failure.c_str());
  snes_.reset();
  snes_tr_.reset();
  if (failed) load(s, model_);  // the loads the returned state is in equilibrium with
  stats.converged = !failed;
  finish(stats, assembly0, total.seconds());
  return stats;
}

SolveStats NonlinearSolver::solve_continuation_from(const Eigen::VectorXd& start, const LoadFunction& load,
                                                    const SolveControls& controls) {
  load(0.0, model_);
  assembler_->scatter(start, u_);
  assembler_->apply_dirichlet(u_);
  return solve(load, controls);
}

std::string NonlinearSolver::start_problem(const Eigen::VectorXd& start, const LoadFunction& load) {
  load(1.0, model_);
  return admissible_start_problem(start);
}

// Admissible: finite energy (classic NH: no det F <= 0) and no inverted tet (stable NH is
// finite there, but Newton would have to un-invert it). Leaves the start in u_start_.
std::string NonlinearSolver::admissible_start_problem(const Eigen::VectorXd& start) {
  assembler_->scatter(start, u_start_);
  assembler_->apply_dirichlet(u_start_);
  double E = 0.0;
  if (!(assembler_->energy(u_start_, &E) && std::isfinite(E))) return "non-finite energy";
  const int inverted = assembler_->inverted_tets(u_start_);
  if (inverted > 0) return std::to_string(inverted) + " inverted tets";
  return assembler_->node_term_state_problem(u_start_);
}

SolveStats NonlinearSolver::solve_from(const Eigen::VectorXd& start, const LoadFunction& load,
                                       const SolveControls& controls) {
  Timer total;
  SolveStats stats;
  stats.start = "warm";
  const double assembly0 = assembler_->times().assembly;
  load(1.0, model_);
  last_iterations_ = 0;
  abs_tol_ = controls.atol * assembler_->force_scale();
  linear_solver_ = resolve_linear_solver(controls.linear_solver, model_.num_dofs(), true);
  stats.linear_solver = linear_solver_;
  if (std::string why = admissible_start_problem(start); !why.empty()) {
    SOFTDECA_PETSC(VecCopy(u_start_, u_));
    stats.converged = false;
    stats.snes_reason = "not solved";
    stats.start_note = "start not admissible: " + why;
    finish(stats, assembly0, total.seconds());
    return stats;
  }
  return solve_from_admissible(controls, total, assembly0);
}

SolveStats NonlinearSolver::solve_from_checked(const Eigen::VectorXd& start, const SolveControls& controls) {
  Timer total;
  const double assembly0 = assembler_->times().assembly;
  // u_start_ holds `start` with the Dirichlet values of these loads (admissible_start_problem);
  // the vector given is the caller's promise that it is the one checked.
  if (start.size() != model_.num_dofs()) throw std::invalid_argument("solve_from_checked: start must have 3#V entries");
  return solve_from_admissible(controls, total, assembly0);
}

SolveStats NonlinearSolver::solve_from_admissible(const SolveControls& controls, Timer& total, double assembly0) {
  SolveStats stats;
  stats.start = "warm";
  last_iterations_ = 0;
  abs_tol_ = controls.atol * assembler_->force_scale();
  linear_solver_ = resolve_linear_solver(controls.linear_solver, model_.num_dofs(), true);
  stats.linear_solver = linear_solver_;
  SOFTDECA_PETSC(VecCopy(u_start_, u_));
  // The last warm solve's SNES where kept: its PC's first set-up here (the first Newton step)
  // reuses GAMG's aggregation and prolongators (-pc_gamg_reuse_interpolation) and computes only
  // the Galerkin products and the smoothers' eigenvalue estimates (Chebyshev re-estimates for a
  // changed matrix; its start vector is a fixed hash, not random). Plain aggregation builds them
  // from the matrix graph (its pattern never changes) and the near-null space: measured, the
  // result does not depend on the solves before (other weights and materials; bench solve's
  // ":fresh" against the kept solver: skins bitwise equal on its 20 expressions, docs/fem.md).
  const bool keep = keep_warm_solver(controls, model_);
  const std::string key = keep ? warm_solver_key(linear_solver_) : std::string();
  if (auto kept = warm_snes_.find(key); keep && kept != warm_snes_.end() && kept->second) snes_ = std::move(kept->second);
  else snes_ = make_snes(SNESNEWTONLS);
  const bool projected = model_.project_psd;
  bool ok = phases_on(projected) ? solve_phased(controls, psd_phase_iterations(), stats)
                                 : run_snes(snes_, SNESNEWTONLS, controls, stats);
  // The former retry, from the start: what converged before the phases still does.
  if (!ok && !projected) {
    log::info("warm start: %s; retrying from the start with PSD-projected tangents", stats.snes_reason.c_str());
    ok = retry_projected_from_start(controls, stats);
  }
  if (keep && snes_) {  // (a PETSc error destroyed it: the next warm solve makes a new one)
    if (warm_snes_.size() >= kKeptWarmSolvers && !warm_snes_.count(key)) warm_snes_.clear();
    warm_snes_[key] = std::move(snes_);
  }
  snes_.reset();
  stats.converged = ok;
  stats.load_steps = ok ? 1 : 0;
  if (!ok) stats.start_note = "warm solve failed: " + stats.snes_reason;
  finish(stats, assembly0, total.seconds());
  return stats;
}

bool NonlinearSolver::retry_projected_from_start(const SolveControls& controls, SolveStats& stats) {
  SOFTDECA_PETSC(VecCopy(u_start_, u_));
  const bool projected = model_.project_psd;
  model_.project_psd = true;
  const bool ok = run_snes(snes_, SNESNEWTONLS, controls, stats);
  model_.project_psd = projected;
  return ok;
}

// Projected Newton only while needed. Exact Newton (quadratic near the solution) from the start;
// where its tangent is indefinite (CG fails) or its line search stalls, `phase` Newton steps with
// PSD-projected element tangents (always a descent direction, but only linear convergence: the
// clamped negative curvature is missing from the model) from the last accepted iterate, then the
// exact tangent again; each later projected phase twice as long. All phases share one stopping
// test, that of a single solve: ||g|| < max(atol k L, rtol ||g(start)||), and one budget of
// controls.max_newton iterations per tangent kind (exact, projected). Gives up when a projected
// phase accepts no step (stalled), a phase ends in a PETSc error, or both budgets are spent; the
// caller then takes the former retries (a projected solve from the start, ...).
bool NonlinearSolver::solve_phased(const SolveControls& c, int phase, SolveStats& stats) {
  const double g0 = reference_residual();
  const double stop = std::isfinite(g0) ? std::max(abs_tol_, c.rtol * g0) : abs_tol_;
  const bool projected = model_.project_psd;
  int exact_left = c.max_newton, projected_left = c.max_newton;
  bool use_projection = psd_phase_first(c);
  bool ok = false;
  const VecHandle last = assembler_->create_vector();
  const int iterations_before = stats.newton_iterations;
  while (!ok) {
    int& left = use_projection ? projected_left : exact_left;
    if (left <= 0) {
      if (exact_left <= 0 && projected_left <= 0) break;
      use_projection = !use_projection;
      continue;
    }
    const int budget = use_projection ? std::min(left, phase) : left;
    SOFTDECA_PETSC(VecCopy(u_, last));
    model_.project_psd = use_projection;
    // rtol 0: the phase's first residual is not the solve's; stop is absolute for every phase.
    SOFTDECA_PETSC(SNESSetTolerances(snes_, stop, 0.0, PETSC_DEFAULT, budget, 1000000));
    ok = run_snes(snes_, SNESNEWTONLS, c, stats, /*set_tolerances=*/false);
    model_.project_psd = projected;
    left -= std::max(1, last_iterations_);
    if (ok) break;
    if (!snes_) snes_ = make_snes(SNESNEWTONLS);  // a PETSc error destroyed it
    // u_ is SNES's last accepted iterate (its energy is not above the phase's start), unless the
    // phase ended in a PETSc error: then go back to the phase's start.
    if (stats.snes_reason.rfind("PETSC_ERROR", 0) == 0) {
      SOFTDECA_PETSC(VecCopy(last, u_));
      break;  // an error is the caller's to retry (from its start), not the next phase's
    }
    if (use_projection && last_iterations_ == 0) break;  // no projected step accepted: stalled
    if (!use_projection) {
      if (!quiet_steps_)
        log::info("Newton: %s after %d exact steps; %d with PSD-projected tangents", stats.snes_reason.c_str(),
                  last_iterations_, std::min(projected_left, phase));
    } else {
      phase = std::min(2 * phase, c.max_newton);
    }
    use_projection = !use_projection;
  }
  last_iterations_ = stats.newton_iterations - iterations_before;  // the step's, for the step growth
  return ok;
}

// ||g(u_)||_2 without the opt-in inversion barrier (model.hpp WithoutInversionBarrier): the
// reference of the relative stop test. The barrier's forces at a start with nearly flat tets are
// no scale of the problem (L4-K2 jawOpen's partial warm start: 5.5e5 N with them, 94.5 N without;
// Newton stopped 4.8 mm from the equilibrium, docs/stability.md). Without the barrier this is the
// start's own residual, as before. NaN where it is not finite (the SNES callback meets that
// again and fails the step).
double NonlinearSolver::reference_residual() {
  double g0 = NAN;
  const WithoutInversionBarrier plain(model_);
  const VecHandle g = assembler_->create_vector();
  try {
    if (assembler_->gradient(u_, g)) SOFTDECA_PETSC(VecNorm(g, NORM_2, &g0));
  } catch (const std::exception&) {
  }
  return g0;
}

void NonlinearSolver::finish(SolveStats& stats, double assembly0, double seconds) {
  Timer timer;
  assembler_->apply_dirichlet(u_);
  try {
    const VecHandle g = assembler_->create_vector();
    stats.residual_norm = NAN;
    if (assembler_->gradient(u_, g)) SOFTDECA_PETSC(VecNorm(g, NORM_2, &stats.residual_norm));
  } catch (const std::exception& e) {
    log::warn("residual of the returned state: %s", e.what());
    stats.residual_norm = NAN;
  }
  stats.min_det_F = assembler_->min_det_F(u_);
  stats.inverted_tets = assembler_->inverted_tets(u_);
  // Converged to an equilibrium of the discrete energy is not enough: inverted elements make the
  // state physically invalid (stable neo-Hookean has finite energy at det F <= 0).
  stats.valid = stats.converged && stats.inverted_tets == 0 && std::isfinite(stats.residual_norm);
  if (stats.converged && !stats.valid)
    log::warn("converged, but the state is not valid: %d inverted tets (min det F %.3g)", stats.inverted_tets,
              stats.min_det_F);
  stats.assembly_seconds = assembler_->times().assembly - assembly0;
  if (model_.node_term) stats.step_limited = ctx_->limited_steps;
  ctx_->limited_steps = 0;
  stats.seconds = seconds + timer.seconds();
}

}  // namespace softdeca::fem
