// SNES newtonls + energy line search, newtontr retry, load continuation with cutback/growth.
#include "fem/nonlinear_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/log.hpp"
#include "core/timer.hpp"
#include "fem/petsc_session.hpp"

namespace softdeca::fem {

struct SolverContext {
  Assembler* assembler;
};

namespace {
using Ctx = SolverContext;

PetscErrorCode objective_cb(SNES, Vec u, PetscReal* E, void* ctx) {
  double e = 0.0;
  const bool ok = static_cast<Ctx*>(ctx)->assembler->energy(u, &e);
  *E = ok ? e : PETSC_INFINITY;  // bt backtracks on an infinite objective
  return 0;
}
PetscErrorCode function_cb(SNES snes, Vec u, Vec g, void* ctx) {
  if (!static_cast<Ctx*>(ctx)->assembler->gradient(u, g)) SNESSetFunctionDomainError(snes);
  return 0;
}
PetscErrorCode jacobian_cb(SNES snes, Vec u, Mat H, Mat P, void* ctx) {
  if (!static_cast<Ctx*>(ctx)->assembler->hessian(u, P)) SNESSetJacobianDomainError(snes);
  (void)H;
  return 0;
}

void check(PetscErrorCode ierr, const char* what) {
  if (ierr) throw std::runtime_error(std::string("PETSc error in ") + what);
}

bool user_set(const char* name) {
  PetscBool set = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, name, &set);
  return set;
}

SNES make_snes(MPI_Comm comm, Assembler& a, Vec r, Ctx* ctx, SNESType type) {
  SNES snes = nullptr;
  check(SNESCreate(comm, &snes), "SNESCreate");
  SNESSetType(snes, SNESNEWTONLS);
  SNESSetObjective(snes, objective_cb, ctx);
  SNESSetFunction(snes, r, function_cb, ctx);
  SNESSetJacobian(snes, a.matrix(), a.matrix(), jacobian_cb, ctx);
  SNESLineSearch ls = nullptr;
  SNESGetLineSearch(snes, &ls);
  SNESLineSearchSetType(ls, SNESLINESEARCHBT);
  check(SNESSetFromOptions(snes), "SNESSetFromOptions");
  if (std::string(type) != SNESNEWTONLS) SNESSetType(snes, type);  // the retry is always newtontr
  return snes;
}

}  // namespace

void set_default_linear_solver_options() {
  // Project default: CG + GAMG (rigid-body near-null space from the assembler). Chebyshev
  // smoothers with a 20-iteration eigenvalue estimate and a 1.2 safety factor (PETSc's default
  // estimate let CG report an "indefinite" preconditioner on stretched steps).
  set_default_option("-ksp_type", "cg");
  set_default_option("-pc_type", "gamg");
  set_default_option("-ksp_rtol", "1e-6");
  set_default_option("-ksp_max_it", "2000");
  set_default_option("-mg_levels_ksp_chebyshev_esteig", "0,0.2,0,1.2");
  set_default_option("-pc_gamg_esteig_ksp_max_it", "20");  // GAMG computes the estimate itself
}

NonlinearSolver::NonlinearSolver(ElasticModel& model, MPI_Comm comm) : model_(model), comm_(comm) {
  set_default_linear_solver_options();
  assembler_ = std::make_unique<Assembler>(model_, comm_);
  u_ = assembler_->create_vector();
  r_ = assembler_->create_vector();
  u_start_ = assembler_->create_vector();
  ctx_ = std::make_unique<Ctx>(Ctx{assembler_.get()});
  snes_ = make_snes(comm_, *assembler_, r_, ctx_.get(), SNESNEWTONLS);
}

NonlinearSolver::~NonlinearSolver() {
  SNESDestroy(&snes_);
  SNESDestroy(&snes_tr_);
  VecDestroy(&u_);
  VecDestroy(&r_);
  VecDestroy(&u_start_);
}

void NonlinearSolver::reset() { VecSet(u_, 0.0); }

bool NonlinearSolver::run_snes(SNES snes, const SolveControls& c, SolveStats& stats) {
  if (!user_set("-snes_rtol") && !user_set("-snes_atol") && !user_set("-snes_max_it"))
    SNESSetTolerances(snes, c.atol, c.rtol, PETSC_DEFAULT, c.max_newton, 1000000);
  assembler_->apply_dirichlet(u_);
  const double assembly_before = assembler_->times().assembly;
  Timer timer;
  const PetscErrorCode ierr = SNESSolve(snes, nullptr, u_);
  const double inside = timer.seconds();
  const double assembly = assembler_->times().assembly - assembly_before;
  stats.linear_solve_seconds += std::max(0.0, inside - assembly);
  PetscInt its = 0;
  SNESGetIterationNumber(snes, &its);
  stats.newton_iterations += static_cast<int>(its);
  last_iterations_ = static_cast<int>(its);
  SNESConvergedReason reason = SNES_CONVERGED_ITERATING;
  SNESGetConvergedReason(snes, &reason);
  stats.snes_reason = SNESConvergedReasons[reason];
  PetscReal fnorm = 0.0;
  SNESGetFunctionNorm(snes, &fnorm);
  stats.residual_norm = fnorm;
  return ierr == 0 && reason > 0;
}

void NonlinearSolver::predict(const Eigen::VectorXd& old_prescribed, SolveStats& stats) {
  Assembler& a = *assembler_;
  Eigen::VectorXd new_prescribed = model_.prescribed_u;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(model_.num_dofs());
  if (old_prescribed.size() == new_prescribed.size()) delta = new_prescribed - old_prescribed;
  else if (new_prescribed.size() == model_.num_dofs()) delta = new_prescribed;
  // Linearise at the previous state (old Dirichlet values), with the new forces / rest shapes.
  if (old_prescribed.size() == model_.num_dofs()) model_.prescribed_u = old_prescribed;
  else model_.prescribed_u = Eigen::VectorXd::Zero(model_.num_dofs());
  Vec rhs = a.create_vector(), coupling = a.create_vector(), du = a.create_vector();
  const double assembly_before = a.times().assembly;
  Timer timer;
  bool ok = a.gradient(u_, rhs) && a.dirichlet_coupling(u_, delta, coupling) && a.hessian(u_, a.matrix());
  model_.prescribed_u = new_prescribed;
  if (ok) {
    VecAXPY(rhs, 1.0, coupling);
    VecScale(rhs, -1.0);
    KSP ksp = nullptr;
    SNESGetKSP(snes_, &ksp);
    KSPSetOperators(ksp, a.matrix(), a.matrix());
    KSPSolve(ksp, rhs, du);
    KSPConvergedReason reason;
    KSPGetConvergedReason(ksp, &reason);
    ok = reason > 0;
  }
  if (ok) {
    // Accept the largest of 1, 1/2, 1/4, 1/8 of the step that lowers the energy (with the new
    // loads); a linear prediction of a large force step can overshoot far into distortion.
    a.apply_dirichlet(u_);
    double E0 = 0.0;
    const bool start_finite = a.energy(u_, &E0);
    Vec trial = a.create_vector();
    bool accepted = false;
    for (double alpha = 1.0; alpha >= 0.125 && !accepted; alpha *= 0.5) {
      VecWAXPY(trial, alpha, du, u_);
      double E = 0.0;
      accepted = a.energy(trial, &E) && (!start_finite || E < E0);
    }
    if (accepted) VecCopy(trial, u_);
    VecDestroy(&trial);
  }
  stats.linear_solve_seconds += std::max(0.0, timer.seconds() - (a.times().assembly - assembly_before));
  VecDestroy(&rhs);
  VecDestroy(&coupling);
  VecDestroy(&du);
}

SolveStats NonlinearSolver::solve(const LoadFunction& load, const SolveControls& controls,
                                  const ContinuationOptions& options) {
  Timer total;
  SolveStats stats;
  const double assembly0 = assembler_->times().assembly;
  double s = 0.0, ds = std::clamp(controls.initial_step, controls.min_step, 1.0);
  bool failed = false;
  while (s < 1.0 && !failed) {
    double s_try = std::min(1.0, s + ds);
    if (1.0 - s_try < 1e-12) s_try = 1.0;
    VecCopy(u_, u_start_);
    const Eigen::VectorXd old_prescribed = model_.prescribed_u;
    load(s_try, model_);
    if (options.predictor) predict(old_prescribed, stats);
    bool ok = run_snes(snes_, controls, stats);
    // Retries from the last converged state: (1) newtonls with PSD-projected element tangents
    // (an indefinite Hessian is the usual reason CG fails inside Newton under compression or
    // large rotation), (2) newtontr, also projected.
    const bool projected = model_.project_psd;
    if (!ok && options.retry_with_psd_projection && !projected) {
      log::info("load step s=%.4g: %s; retrying with PSD-projected tangents", s_try, stats.snes_reason.c_str());
      VecCopy(u_start_, u_);
      model_.project_psd = true;
      ok = run_snes(snes_, controls, stats);
      model_.project_psd = projected;
    }
    if (!ok && options.retry_trust_region) {
      log::info("load step s=%.4g: %s; retrying with newtontr", s_try, stats.snes_reason.c_str());
      if (!snes_tr_) snes_tr_ = make_snes(comm_, *assembler_, r_, ctx_.get(), SNESNEWTONTR);
      VecCopy(u_start_, u_);
      model_.project_psd = options.retry_with_psd_projection || projected;
      ok = run_snes(snes_tr_, controls, stats);
      model_.project_psd = projected;
    }
    if (ok) {
      s = s_try;
      ++stats.load_steps;
      if (last_iterations_ <= options.easy_newton_iterations) ds = std::min(1.0, ds * options.growth);
      continue;
    }
    VecCopy(u_start_, u_);
    load(s, model_);  // back to the loads of the last converged state
    ++stats.cutbacks;
    ds *= 0.5;
    log::info("load step s=%.4g failed (%s): cutting the step to %.4g", s_try, stats.snes_reason.c_str(), ds);
    if (ds < controls.min_step) failed = true;
  }
  if (failed) load(s, model_);  // the loads the returned state is in equilibrium with
  stats.converged = !failed;
  assembler_->apply_dirichlet(u_);
  Vec g = assembler_->create_vector();
  if (assembler_->gradient(u_, g)) VecNorm(g, NORM_2, &stats.residual_norm);
  VecDestroy(&g);
  stats.min_det_F = assembler_->min_det_F(u_);
  stats.inverted_tets = assembler_->inverted_tets(u_);
  // Converged to an equilibrium of the discrete energy is not enough: inverted elements make the
  // state physically invalid (stable neo-Hookean has finite energy at det F <= 0).
  stats.valid = stats.converged && stats.inverted_tets == 0 && std::isfinite(stats.residual_norm);
  if (stats.converged && !stats.valid)
    log::warn("converged, but the state is not valid: %d inverted tets (min det F %.3g)", stats.inverted_tets,
              stats.min_det_F);
  stats.assembly_seconds = assembler_->times().assembly - assembly0;
  stats.seconds = total.seconds();
  return stats;
}

}  // namespace softdeca::fem
