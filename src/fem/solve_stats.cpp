// SolveStats -> summary.json fields; rig_share.
#include <algorithm>

#include "fem/sample_api.hpp"

namespace softdeca::fem {

Json SolveStats::to_json() const {
  Json j;
  j["converged"] = converged;
  j["newton_iterations"] = newton_iterations;
  j["load_steps"] = load_steps;
  j["cutbacks"] = cutbacks;
  j["snes_reason"] = snes_reason;
  j["residual_norm"] = residual_norm;
  j["min_det_F"] = min_det_F;
  j["inverted_tets"] = inverted_tets;
  j["valid"] = valid;
  j["start"] = start;
  if (!start_note.empty()) j["start_note"] = start_note;
  if (start_newton_iterations) j["start_newton_iterations"] = start_newton_iterations;
  j["linear_solver"] = linear_solver;
  j["ksp_pc"] = ksp_pc;
  if (step_limited >= 0) j["step_limited"] = step_limited;
  j["wall_seconds"] = seconds;
  j["wall_seconds_split"] = {{"assembly", assembly_seconds},
                             {"linear_solve", linear_solve_seconds},
                             {"other", std::max(0.0, seconds - assembly_seconds - linear_solve_seconds)}};
  return j;
}

const char* solve_start_name(SolveStart s) {
  switch (s) {
    case SolveStart::kShapes: return "shapes";
    case SolveStart::kPrevious: return "previous";
    case SolveStart::kRest: return "rest";
  }
  return "?";
}

double rig_share(const RowMatX3d& rest, const RowMatX3d& sim, const RowMatX3d& linear, double min_fraction) {
  const RowMatX3d d = linear - rest, u = sim - rest;
  const Eigen::VectorXd len = d.rowwise().norm();
  const double cut = min_fraction * (len.size() ? len.maxCoeff() : 0.0);
  double ud = 0.0, dd = 0.0;
  for (Eigen::Index v = 0; v < d.rows(); ++v)
    if (len[v] > 0.0 && len[v] >= cut) ud += u.row(v).dot(d.row(v)), dd += d.row(v).squaredNorm();
  return dd > 0.0 ? ud / dd : 0.0;
}

}  // namespace softdeca::fem
