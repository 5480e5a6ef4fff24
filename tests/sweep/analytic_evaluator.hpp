#pragma once
// TEST ONLY: a deterministic, closed-form stand-in for the FEM so that scheduling, HDF5 output,
// restart, signals and Slurm jobs can be tested without the physics. Never linked into softdeca.
#include <string>

#include "sweep/evaluator.hpp"

namespace softdeca::sweep::testing {

struct AnalyticOptions {
  double cost_ms = 0;         ///< busy compute per sample, scaled by 0.5..1.5 from the sample seed
  double sleep_ms = 0;        ///< plus this much sleep per sample (a floor for kill-timing tests)
  int retry_every = 0;        ///< rows with row % retry_every == 1 converge only at initial_step <= 1/16
  int fail_every = 0;         ///< rows with row % fail_every == 2 never converge
  int stop_after = -1;        ///< after this many evaluations on this rank, raise SIGUSR1 (tests)
  int physics_version = 1;    ///< what layout() records (a "newer build" in the physics-version tests)
  std::string physics_options;  ///< what layout() records as fem::physics_options() would
  /// Pretend identities are costly and cached: prepare_identity() "builds" (counted by
  /// identity_builds()) only when CACHE/analytic-<key> is absent, then writes that marker.
  bool cache_identities = false;
};

/// Identity builds of this process's analytic evaluators so far (with cache_identities).
int identity_builds();

/// Skin = icosphere of radius 90 mm at the spec's level, stretched per identity; "linear" =
/// skin + sum_i w_i D_i(x) with smooth fields D_i; "positions" = a material-dependent nonlinear
/// map of the linear result. Per-vertex closed form, so a group of k ranks (each computing a
/// block of vertices, then MPI_Allgatherv) gives bitwise the same rows as one rank.
std::unique_ptr<SampleEvaluator> make_analytic_evaluator(const SweepSpec& spec, MPI_Comm group,
                                                         const AnalyticOptions& options);

}  // namespace softdeca::sweep::testing
