#pragma once
// What the sweep driver needs from "the physics": one object per rank group that is told which
// identity comes next (built once, reused for all of its samples) and evaluates samples.
// Production: FemEvaluator (fem_evaluator.cpp: LHM fit + fem::HeadSimulator). Tests use an
// analytic stand-in (tests/sweep/), never linked into the softdeca program.
#include <mpi.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "fem/sample_api.hpp"
#include "sweep/spec.hpp"

namespace softdeca::sweep {

/// Identity-independent shape of one result row, plus what /meta records.
struct ResultsLayout {
  int num_vertices = 0;                      ///< V: skin vertices (template topology)
  RowMatX3i faces;                           ///< #F by 3 skin faces
  std::vector<std::string> blendshape_names; ///< 52 ARKit names, Apple's order
  int template_version = 0;
  int physics_version = 0;                   ///< fem::kPhysicsVersion for "fem" (what a sample computes)
  std::string physics_options;               ///< fem::physics_options() for "fem" ("" = none set)
  std::string petsc_options;                 ///< fem::petsc_options_in_use() for "fem" (a record only)
  std::string evaluator;                     ///< e.g. "fem" (recorded in /meta)
  std::vector<std::string> identity_code_names;  ///< C coefficient names of /identities/code
};

/// An identity's linear rig as the results file records it (/identities): what a learner needs
/// to compute linear(w) and an identity descriptor without re-running anything.
struct IdentityRig {
  RowMatX3d neutral;              ///< V by 3 neutral skin (mm, template topology)
  std::vector<RowMatX3d> deltas;  ///< 52 entries, each V by 3 (mm), Apple's order
  Eigen::VectorXd code;           ///< C identity-space coefficients; empty when it has none
};

/// Every method is collective over the evaluator's group communicator (all ranks of the group
/// call it with the same arguments); results are complete on the group's rank 0.
/// Determinism contract: evaluate() depends only on (identity, sample, controls) and the group
/// size, never on which group runs it, in which order samples arrive, or whether the identity
/// was built here or loaded from the cache.
class SampleEvaluator {
 public:
  virtual ~SampleEvaluator() = default;
  /// The run's identity cache folder (empty: none), given once by the driver before layout();
  /// an evaluator may keep what every identity shares there too (the FEM evaluator: the template).
  virtual void use_cache_dir(const std::filesystem::path& /*cache_dir*/) {}
  virtual ResultsLayout layout() = 0;
  /// True when prepare_identity() is costly and caches its result in `cache_dir`: the driver
  /// then prepares each identity once, on one group, before the samples run (the other groups
  /// only load it).
  virtual bool caches_identities() const { return false; }
  /// Make `identity` the current one: build what its samples need or, when `cache_dir` is not
  /// empty and holds a fresh entry for it, load that. A build writes the entry (write-then-rename,
  /// so concurrent builders of one identity are harmless). Throws on failure; the driver then
  /// records that identity's samples as failed.
  virtual void prepare_identity(const IdentitySpec& identity, const std::filesystem::path& cache_dir) = 0;
  /// The current identity's rig (after prepare_identity); complete on the group's rank 0.
  virtual IdentityRig identity_rig() = 0;
  /// One solve of the prepared identity. Reports non-convergence in stats (never throws for it).
  virtual fem::SampleResult evaluate(const Sample& sample, const fem::SolveControls& controls) = 0;
  /// The frames of one sequence unit (`frames`: its samples, in order, frame 0 first), solved
  /// in order from a fresh start, each from the last. Stops after the first frame that does not
  /// converge (the result then has fewer entries than `frames`). The result depends only on the
  /// frames, never on what was solved before. Default: evaluate() per frame (independent solves,
  /// an evaluator without time dependence).
  virtual std::vector<fem::SampleResult> evaluate_sequence(const std::vector<const Sample*>& frames,
                                                           const fem::SolveControls& controls) {
    std::vector<fem::SampleResult> out;
    for (const Sample* s : frames) {
      out.push_back(evaluate(*s, controls));
      if (!out.back().stats.converged) break;
    }
    return out;
  }
};

/// Creates the evaluator of one rank group (collective over `group`).
using EvaluatorFactory = std::function<std::unique_ptr<SampleEvaluator>(const SweepSpec&, MPI_Comm group)>;

/// The production evaluator (LHM fit + fem::HeadSimulator), fem_evaluator.cpp.
std::unique_ptr<SampleEvaluator> make_fem_evaluator(const SweepSpec& spec, MPI_Comm group);

}  // namespace softdeca::sweep
