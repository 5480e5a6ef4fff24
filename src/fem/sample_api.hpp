#pragma once
// The FEM as the sweep sees it: one head, many (material, weights) samples.
// Implemented in src/fem (head_simulator.cpp). The sweep (src/sweep, mpi/) uses only this header.
#include <mpi.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem {

/// Version of what a head sample computes: the FEM result of the same (identity, material,
/// weights, spec) under this build. Bump it with any change that moves a default sample's skin by
/// more than the solver tolerance (a material, a target, a constraint, a warm start that finds
/// another equilibrium), so that results of different physics are never mixed: a sweep restart
/// or merge refuses them, `softdeca train` refuses to train on them together. Results files
/// record it as /meta/physics_version; files written before it existed read as 0.
/// 1: the head FEM of 2026-12-20 (from commit 93beffa; an L3 sweep of 13:50 that day differs
///    from it by 0.16 mm mean, 20 mm max on the same samples).
/// 2: the jaw share across the cranium/mandible seam counted in wrap-edge rings
///    ([skull] seam_metric = "wrap_edges", commit dc54d11): frames with jaw motion move.
/// 3: the template of lhm::kTemplateVersion 3 (issue 11: ramus capsule, spine part, lower
///    vertex, nasal bones): another skin, skull and tet mesh, so every sample moves.
/// 4: combinations target the stretch of their blended extension, bounded per tet by the
///    strongest weighted shape (effects/muscles.cpp, -softdeca_target_blend "extension"): frames
///    of two or more shapes (or a weight other than 0 and 1) move; one shape at 1 does not.
/// 5: the defaults of issue 9 items 3, 5, 6 (docs/fem-head.md, "The defaults"): volumetric
///    muscle-layer targets, isochoric fat through the thickness ([materials] isochoric_muscle =
///    false, isochoric_fat = true, isochoric_projection = "thickness"), [skull] seam_width 60 mm
///    (was 45) and lip_release 22 mm (was 0): every sample moves.
/// 6: the activation's harmonic extension fits the skin of the 48 non-jaw shapes with weight 3
///    (ActivationOptions::skin_weight, was 100; the four jaw shapes keep 100): the extension no
///    longer folds thin muscle-layer tets at the mouth corners (L4-K2 mouthSmileLeft's rig share
///    0.760 -> 0.923; docs/fem-head.md): every frame with a non-jaw shape moves.
/// 7: [skull] lip_release 22 -> 18 mm (kDefaultLipRelease): the released drum under the mouth
///    slit sank into the wrap as the jaw opened, so the demo frame's skin lost more volume than
///    the rig (issue 9 item 3: -0.605 % against -0.545 %; now -0.515 %); every sample moves a little
///    (the smile's share 0.923 -> 0.927), jaw frames most (docs/fem-head.md).
inline constexpr int kPhysicsVersion = 7;

/// The PETSc options set in this process that change what a sample computes beyond the solver
/// tolerance (not only how it is solved), each as "-name value" in the list's order, values
/// normalised (a flag reads 1) and options at their default left out; "" when none is set. A
/// results file records it beside kPhysicsVersion (/meta/physics_options) and a restart, merge
/// or training refuses rows of another; head-scene summaries report it. The list is
/// kPhysicsOptions in physics_options.cpp: an option that changes results is one line there.
/// Needs PETSc initialised.
std::string physics_options();

/// Every option in the PETSc options database ("-name value ..."; PetscOptionsGetAll), the
/// defaults softdeca inserts included: a record of how a result was solved. Needs PETSc initialised.
std::string petsc_options_in_use();

/// Parameters of one material (units: E in kPa, density in kg/m^3). Validated on parse.
struct MaterialParams {
  std::string model = "stable-neo-hookean";  ///< registered material name
  double youngs_kpa = 5.0;
  double poisson = 0.45;
  double density = 1000.0;
};

/// Settings of effect "gravity" (effects/gravity.cpp). The captured neutral is under the
/// reference gravity (upright, 1 g along -Y); the effect applies the change g - g_ref.
struct GravitySettings {
  std::array<double, 3> acceleration{0.0, -9810.0, 0.0};  ///< g (mm/s^2); default = the reference
};

/// Settings of effect "paralysis" (effects/paralysis.cpp): the shape targets of the paralysed
/// tets are scaled by 1 - level.
struct ParalysisSettings {
  std::string side = "none";         ///< "none", "left" (subject's left, +X), "right" (-X), "both"
  std::vector<std::string> muscles;  ///< muscle names or groups of HeadModel::muscle_table
  double level = 1.0;                ///< in [0, 1]: 0 = unaffected, 1 = no activation at all
  std::string source = "paralysis";  ///< where the settings were read (error messages)
};

/// Settings of effect "weight-change" (effects/weight_change.cpp): fat rest volume factors.
struct WeightChangeSettings {
  double fat_volume_factor = 1.0;              ///< every fat tet, in [0.7, 1.5]
  std::map<std::string, double> region_factor; ///< face region -> factor (multiplies), in [0.7, 1.5]
};

/// Settings of effect "local-materials" (effects/local_materials.cpp): multipliers of Young's
/// modulus E (every tet) and of the muscle strength k_m (actuated tets) per face region
/// (effects/face_regions.hpp) and per skin vertex; region and vertex factors multiply.
struct LocalMaterialSettings {
  std::map<std::string, double> youngs_factor, strength_factor;  ///< face region -> multiplier
  /// Per skin vertex multipliers: each empty or #skin vertices. Shared (a sweep's samples all
  /// point at one copy).
  struct VertexMaps {
    std::vector<double> youngs, strength;
  };
  std::shared_ptr<const VertexMaps> maps;  ///< null = none
  std::string map_file;                    ///< where the maps were read ("" = none)
  /// Exponent s of the maps: a map value m enters as m^s (0: no map, 1: the map as read; a sweep
  /// can sample it per row, [materials.local_materials] map_scale).
  double map_scale = 1.0;
};

/// Settings of effect "inertia" (effects/inertia.cpp, fem/time_integration.hpp): the frames of a
/// [sequence] become time steps of an implicit integrator (the first frame: static, at rest).
struct InertiaSettings {
  std::string scheme = "bdf2";  ///< "euler" (order 1), "bdf2", "newmark" (order 2)
  double damping = 0.0;         ///< mass-proportional Rayleigh damping alpha (1/s), >= 0
  double stiffness_damping = 0.0;  ///< stiffness-proportional Rayleigh damping beta (s), >= 0
  int substeps = 1;             ///< time steps per frame (weights linear in between)
  /// Seconds between frames; 0 = the sequence's (its frame times). A scene sets it.
  double frame_interval = 0.0;
  /// The time step h (s) of every solve: frame_interval / substeps (set by the scene or the
  /// sweep's sequence); 0 = a lone static frame (a sweep's expression: no term, no history).
  double time_step = 0.0;
};

/// Settings of effect "contact" (effects/contact.cpp, fem/contact.hpp): the IPC barrier on the
/// lip surface's close pairs.
struct ContactSettings {
  double dhat_mm = 0.5;   ///< barrier distance dhat (mm): pairs closer than it repel
  double stiffness = 1e-3;  ///< kappa (N mm): b(s) = -kappa (s - dhat^2)^2 ln(s / dhat^2), s in mm^2
  bool teeth = false;       ///< the lips against the model's teeth too (a rigid obstacle)
  bool eyelids = false;     ///< the eyelids too: upper against lower lid and each lid's folds, per eye
};

/// Materials of a head: per region, optionally per named local region later.
struct HeadMaterials {
  MaterialParams fat;
  MaterialParams muscle;
  double muscle_strength = 1.0;  ///< k_m: scales the activation stiffness
  /// Share of the blendshape's volumetric deformation the fat takes as its own rest-shape change
  /// (effect "muscles"): 0 = passive fat dragged by the muscle layer, 1 = the whole soft tissue
  /// targets the blendshape (volumetric blendshapes). In [0, 1].
  double fat_targeting = 1.0;
  /// Isochoric shape targets (effect "muscles"): the region's target drops the volume change
  /// tr(L) of the blended log-stretch (isochoric_projection), so det A = 1 (the harmonic
  /// extension is not volume-preserving; soft tissue nearly is). Default (issue 9, physics
  /// version 5): the fat only, through the thickness; the muscle layer targets the volumetric
  /// extension. Measured at L4-K2 (docs/fem-head.md, "Defaults"): the smile's rig share 0.428 ->
  /// 0.777 and the demo's fat volume -0.11 % against the rig's -0.23 % (the former default,
  /// isochoric muscle: 0.428 and a fat change larger than the rig's).
  bool isochoric_muscle = false;
  bool isochoric_fat = true;
  /// How an isochoric target sheds the blended log-stretch's volume change tr(L):
  /// "deviatoric": L - tr(L)/3 I (every direction gives up a third); "thickness": L - tr(L) n n^T
  /// with n the tet's through-the-layers direction (the tissue keeps the extension's stretch
  /// along the layers and thins or thickens for it, as incompressible soft tissue does).
  std::string isochoric_projection = "thickness";
  // Settings of the optional effects; each is read only by its effect, when the scene lists it.
  GravitySettings gravity;
  ParalysisSettings paralysis;
  WeightChangeSettings weight_change;
  LocalMaterialSettings local_materials;
  InertiaSettings inertia;
  ContactSettings contact;
};

/// Why/how a solve ended.
struct SolveStats {
  bool converged = false;
  int newton_iterations = 0;
  int load_steps = 0;
  int cutbacks = 0;
  std::string snes_reason;       ///< PETSc's SNESConvergedReason name of the last solve
  double residual_norm = 0.0;
  double min_det_F = 0.0;
  int inverted_tets = 0;          ///< tets with det F <= 0 in the returned state
  bool valid = false;             ///< converged, finite, and no inverted tet (the result is usable)
  double seconds = 0.0;
  double assembly_seconds = 0.0, linear_solve_seconds = 0.0;
  /// Where the solve started (head solves, HeadSolver::solve): "warm" (one Newton solve from
  /// X + sum_i w_i u_i with the jaw's motion), "previous" (from the state given, e.g. the last
  /// frame), "rest continuation" (load continuation from rest, as asked or without extensions),
  /// "fallback" (a warm/previous start was not admissible or did not converge: continuation from
  /// rest; start_note says why). Mesh scenes: "rest continuation".
  std::string start = "rest continuation";
  std::string start_note;
  int start_newton_iterations = 0;  ///< Newton iterations of a failed warm try (in newton_iterations too)
  std::string linear_solver;        ///< the preset asked for (nonlinear_solver.hpp linear_solver_names)
  std::string ksp_pc;               ///< what ran after the options database: "KSP/PC[/factor package]", e.g. "cg/gamg"
  /// Newton directions and predictor steps shortened by the model's step limit (effect
  /// "contact": no step creates an intersection); -1 = the model has none.
  int step_limited = -1;
  Json to_json() const;
};

/// Wall seconds of a head sample's phases (HeadSolver::solve; bench solve's breakdown).
struct SamplePhaseSeconds {
  double effects = 0.0;  ///< the effects' per-sample set-up (begin_sample: the muscles' blended targets)
  double start = 0.0;    ///< the warm start: extension, untangling, admissibility, the partial start's bisection
  double solve = 0.0;    ///< the nonlinear solves (SolveStats::seconds, the failed tries included)
  double skin = 0.0;     ///< after the solve: embedded skin, linear rig, detail layer, effects' end of sample
};

struct SampleResult {
  RowMatX3d skin;       ///< #S by 3 simulated skin positions (mm), with the skin detail layer when on
  RowMatX3d embedded;   ///< #S by 3 skin through the embedding alone (FEM nodes, no detail layer)
  RowMatX3d linear;     ///< #S by 3 linear-rig positions for the same weights (mm)
  SolveStats stats;
  SamplePhaseSeconds phase_seconds;
};

/// Share of the rig's motion the simulated skin reproduces:
///   sum_v u_v . d_v / sum_v |d_v|^2,  u = sim - rest, d = linear - rest (all #S by 3),
/// over the vertices the rig moves by at least `min_fraction` of its largest offset.
/// 1 = the rig's motion exactly (along it), 0 = none; 0 when the rig does not move.
double rig_share(const RowMatX3d& rest, const RowMatX3d& sim, const RowMatX3d& linear, double min_fraction = 0.2);

/// Solver controls for one sample (retries shrink `initial_step`).
///
/// A load step has converged when the residual (net nodal force, N) ||g||_2 falls below
/// rtol ||g_0||_2 (g_0: the step's first residual) or below atol k L, where k L is the model's
/// force scale: k = mean over tets of (|lambda| + 2 mu) V^(1/3) (a typical element stiffness,
/// N/mm, from the sample's materials) and L the diagonal of the mesh's bounding box (mm). A
/// residual atol k L is what a typical element stiffness turns into a displacement of atol L,
/// so atol is dimensionless: a displacement relative to the part's size; the tolerance scales
/// with the part's size and stiffness, not with its load (sphere test head, default materials:
/// k L = 51 N, so atol = 1e-10 stops at 5e-9 N). docs/fem.md, "Solve".
/// Where a head solve starts (SolveControls::start, scene key head.start).
enum class SolveStart {
  kShapes,    ///< "shapes": X + sum_i w_i u_i (activation extensions) and the jaw's motion; else rest continuation
  kPrevious,  ///< "previous": the state given to HeadSolver::solve (a sequence's last frame); else shapes
  kRest,      ///< "rest": load continuation from rest (the only start before issue 9)
};
const char* solve_start_name(SolveStart s);

struct SolveControls {
  double initial_step = 0.25;  ///< pseudo-time step of the load continuation (0, 1]
  double min_step = 1.0 / 256;
  double rtol = 1e-8;          ///< relative to each load step's first residual, (0, 1)
  double atol = 1e-10;         ///< relative to the force scale k L (see above), > 0
  int max_newton = 50;
  SolveStart start = SolveStart::kShapes;  ///< head solves only
  /// Linear solver preset of the Newton steps ("auto": by problem size; fem/nonlinear_solver.hpp).
  std::string linear_solver = "auto";
  /// Warm-started solves keep their SNES, KSP and preconditioner for the next warm solve of the
  /// same solver (GAMG's plain aggregation and prolongators, built from the matrix graph and the
  /// near-null space; measured: results bitwise equal to a new solver's, NonlinearSolver::
  /// solve_from); false: a new one per solve (bench solve's ":fresh", -softdeca_keep_warm_pc 0).
  bool keep_warm_solver = true;
  /// The phased Newton (NonlinearSolver::solve_phased) begins with its PSD-projected phase
  /// instead of exact Newton: for starts far from the solution, where the first exact tangent is
  /// indefinite and its CG fails (mesh scenes' whole load from rest; -softdeca_psd_first overrides).
  bool projected_first = false;
};

/// One identity's FEM, built once (tets, activation data, PETSc objects) and reused for any
/// number of samples. Every PETSc object lives on `comm` (PETSC_COMM_SELF for one rank).
class HeadSimulator {
 public:
  HeadSimulator(const lhm::HeadModel& model, const std::vector<std::string>& effects, MPI_Comm comm);
  ~HeadSimulator();
  HeadSimulator(const HeadSimulator&) = delete;
  HeadSimulator& operator=(const HeadSimulator&) = delete;

  /// Quasi-static solve for one expression. Never throws for non-convergence: the result's
  /// stats say converged=false and why.
  SampleResult solve(const HeadMaterials& materials, const std::array<double, 52>& weights,
                     const SolveControls& controls = {});

  /// Starts a new sequence: the next solve_frame() is its first frame (static, no history).
  void restart_sequence();
  /// The next frame of a sequence, as `softdeca simulate` solves it (fem/sequence.hpp
  /// solve_sequence_frame): from the last valid frame's state (start "previous"; the first frame
  /// from the shapes start), with the effect "inertia" a time step (materials.inertia: h,
  /// substeps K; K > 1: K steps with the weights linear from `previous_weights`). Never throws
  /// for non-convergence. A result depends on the frames since restart_sequence() only.
  SampleResult solve_frame(const HeadMaterials& materials, const std::array<double, 52>& weights,
                           const std::array<double, 52>* previous_weights, const SolveControls& controls = {});

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace softdeca::fem
