// SolveStats -> summary.json fields.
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
  j["wall_seconds"] = seconds;
  j["wall_seconds_split"] = {{"assembly", assembly_seconds},
                             {"linear_solve", linear_solve_seconds},
                             {"other", std::max(0.0, seconds - assembly_seconds - linear_solve_seconds)}};
  return j;
}

}  // namespace softdeca::fem
