#pragma once
// What accuracy costs in time (`softdeca study accuracy`, docs/accuracy-cost.md): the same frames
// (fem/expression_set.hpp) solved by FEM configurations of several costs, compared on the skin
// against a reference, the finest FEM with a tight tolerance.
//
//   error of point p on frame f at skin vertex v:   e_fv = |x^p_fv - x^ref_fv|   (mm)
//   over the face (every skin vertex whose face region, effects/face_regions.hpp, is not neck
//   or scalp) and per region: mean, 95th percentile (nearest rank) and max over the (f, v) pairs
//   of the frames where the reference is valid.
//   cost of p: wall milliseconds per frame of the solve (mean over the same frames), on the
//   ranks of the communicator (one core when run without mpirun).
//
// A point is a FEM setting (resolution L-K, tolerance, linear solver), its skin without the
// detail layer (the same solve), the linear rig, or a trained network (added by the CLI through
// the inference library). The Pareto front: the points no other point beats in both cost and
// error (the reference's own solve, the yardstick, is not a candidate).
#include <mpi.h>

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/error_stats.hpp"
#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "fem/expression_set.hpp"
#include "fem/sample_api.hpp"
#include "lhm/head_model.hpp"
#include "lhm/mouth_cut.hpp"

namespace softdeca::fem {

/// One FEM configuration of the study.
struct FemSetting {
  int level = 4, layers = 2;
  /// 0: the head frames' defaults (SNES rtol 1e-5, head_frame_controls(); atol 1e-10, KSP rtol
  /// 1e-6). T > 0: SNES rtol T,
  /// atol 1e-2 T (the defaults' ratio), KSP rtol T (-ksp_rtol for the duration of the solves).
  double tolerance = 0.0;
  std::string linear_solver = "auto";  ///< nonlinear_solver.hpp linear_solver_names()
  /// "L4-K2", "L4-K2 tol 1e-06", "L4-K2 mumps", "L4-K2 tol 1e-09 mumps".
  std::string label() const;
  SolveControls controls() const;
  Json to_json() const;
};

/// The runs of a study: a resolution grid at the default tolerance and solver, and around one
/// base resolution the tolerances and linear solvers one at a time; the reference last.
struct AccuracyDesign {
  FemSetting reference{5, 2, 1e-9, "auto"};
  std::vector<std::pair<int, int>> resolutions{{3, 1}, {3, 2}, {4, 1}, {4, 2}, {5, 1}};  ///< (level, layers)
  std::pair<int, int> base{4, 2};
  std::vector<double> tolerances{1e-3, 1e-6, 1e-9};
  std::vector<std::string> solvers{"cg-gamg", "mumps"};  ///< besides "auto"
  /// Every FEM setting, without duplicates, grouped by resolution (coarse first), the reference's
  /// resolution last with the reference as its last setting.
  std::vector<FemSetting> settings() const;
};

/// One setting's solves of every frame.
struct FemRun {
  FemSetting setting;
  int tets = 0, dofs = 0, ranks = 1;
  double build_seconds = 0.0;               ///< template (or cache) and simulator build
  std::vector<RowMatX3d> skin, embedded, linear;  ///< per frame, #S by 3 (SampleResult)
  std::vector<double> seconds;              ///< per frame, wall seconds of HeadSolver::solve
  std::vector<SolveStats> stats;            ///< per frame
};

/// Called after each solve: (settings done, frames done of all, the run, frame index).
using AccuracyProgress = std::function<void(std::size_t, std::size_t, const FemRun&, std::size_t)>;

/// Solves every frame for every setting (one HeadSolver per resolution, effects elasticity,
/// muscles, jaw; default materials; skin detail layer on). The template of each resolution comes
/// from cached_template(CACHE/L<l>-K<k>) when `cache` is given. `rest_skin` (if given) gets the
/// rest skin; std::runtime_error when two resolutions have different skins (the comparison needs
/// one skin topology).
std::vector<FemRun> run_fem_settings(const std::vector<FemSetting>& settings, const std::vector<NamedExpression>& frames,
                                     const std::filesystem::path& cache, MPI_Comm comm, const AccuracyProgress& progress,
                                     lhm::HeadModel* reference_head = nullptr, const lhm::ModelOptions& model_options = {});

/// One point of the accuracy-cost plot.
struct AccuracyPoint {
  std::string label;   ///< "L4-K2", "L4-K2 no detail", "linear rig", "model:NAME"
  std::string kind;    ///< "reference", "fem", "fem-no-detail", "linear", "model"
  std::string factor;  ///< what it varies: "reference", "resolution", "tolerance", "linear_solver", "skin_detail", "rig", "network"
  Json settings;       ///< level, layers, tolerance, linear solver, skin detail, model file, ...
  int tets = 0, ranks = 1;
  std::vector<RowMatX3d> skin;  ///< per frame, #S by 3
  std::vector<double> ms;       ///< per frame, wall milliseconds
  std::vector<char> valid;      ///< per frame: a usable state (FEM: SolveStats::valid)
  double newton_iterations = 0.0;  ///< mean per frame (FEM)
  /// A candidate of the Pareto front: not the reference's own solve (with or without the detail
  /// layer: the yardstick, at the yardstick's cost).
  bool candidate = true;
};

/// The points of FEM runs: every run with the detail layer (kind "fem"; the reference's
/// setting "reference"), and for the resolution grid and the reference their skin without it.
std::vector<AccuracyPoint> fem_points(const std::vector<FemRun>& runs, const AccuracyDesign& design);

/// The linear rig (lhm::linear_rig) for every frame; ms = median of `repeats` evaluations.
AccuracyPoint linear_rig_point(const lhm::HeadModel& head, const std::vector<NamedExpression>& frames, int repeats = 20);

/// Mean of p.ms over the frames with frame_used[f] != 0 (the frames the errors are over).
double ms_per_frame(const AccuracyPoint& p, const std::vector<char>& frame_used);

using softdeca::ErrorStats;   // core/error_stats.hpp: mean, p95 (nearest rank), max
using softdeca::error_stats;

/// Errors of one point against the reference skins over the frames with frame_used[f] != 0.
struct PointErrors {
  ErrorStats face;                  ///< vertices of the face regions (not neck, scalp)
  std::vector<ErrorStats> regions;  ///< per face region (face_region_names() order)
  std::vector<ErrorStats> frames;   ///< per frame, over the face (count 0 where not used)
};
/// `region`: #S face region label per skin vertex (FaceRegions::skin).
PointErrors skin_errors(const std::vector<RowMatX3d>& skin, const std::vector<RowMatX3d>& reference,
                        const std::vector<char>& frame_used, const Eigen::VectorXi& region);

/// For cost c and error e (same length): true where no other point j has c_j <= c_i and
/// e_j <= e_i with one of them strictly smaller. Points with exclude[i] are neither candidates
/// nor dominate others.
std::vector<char> pareto_front(const std::vector<double>& cost, const std::vector<double>& error,
                               const std::vector<char>& exclude);

/// Convergence under mesh refinement: for each resolution (L, K) of the grid whose (L+1, K) was
/// solved too (the reference counting as its own resolution), the error of L against L+1.
struct ConvergenceStep {
  std::string coarse, fine;
  ErrorStats face;
};
std::vector<ConvergenceStep> convergence_steps(const std::vector<FemRun>& runs, const AccuracyDesign& design,
                                               const std::vector<char>& frame_used, const Eigen::VectorXi& region);

/// The tables of a finished study: one CSV row per point (accuracy.csv), the Markdown report
/// (accuracy.md) and the JSON rows of summary.json.
struct AccuracyTables {
  std::string csv, markdown;
  Json rows;
};
AccuracyTables accuracy_tables(const std::vector<AccuracyPoint>& points, const std::vector<PointErrors>& errors,
                               const std::vector<char>& pareto, const std::vector<ConvergenceStep>& convergence,
                               const std::vector<NamedExpression>& frames, const std::vector<char>& frame_used,
                               const std::string& title);

}  // namespace softdeca::fem
