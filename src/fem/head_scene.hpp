#pragma once
// Head scenes (kind = "head") of `softdeca simulate`: a head (template or fitted identity folder),
// materials, frames of blendshape weights (or a [sequence]: a Live Link Face take or keys,
// fem/sequence.hpp), effects, solver controls. Documented in inputs/scenes/demo.toml. Outputs per
// frame: skin_NAME.obj, linear_NAME.obj, tets_NAME.vtu (per-tet det_F, energy_density, region,
// muscle; per-node displacement); a sequence writes skin_NAME.obj for every frame, the other two
// for its last frame, and skin.xdmf + skin.h5 (a time series ParaView plays) and
// skin_animation.glb (a morph target per frame, animated); summary.json (per frame
// and overall: converged, valid, inverted_tets, invalid_reason). Scalar keys are the declared ones
// of fem/parameters.hpp; exit code 1 unless every frame is valid (state_is_valid, scene.hpp).
#include <mpi.h>

#include <array>
#include <filesystem>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "fem/effects/effect.hpp"
#include "fem/head_solver.hpp"
#include "fem/parameters.hpp"
#include "fem/sample_api.hpp"
#include "fem/skull_constraints.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

struct HeadFrame {
  std::string name;
  std::array<double, 52> weights{};
};

struct HeadScene {
  std::filesystem::path file;
  std::string head = "template";         ///< "template" or a folder holding model.h5
  lhm::TemplateOptions template_options;  ///< for head = "template"
  std::filesystem::path cache;            ///< template cache folder (model.h5, activation.h5); may be empty
  HeadMaterials materials;
  std::vector<HeadFrame> frames;
  std::vector<std::string> effects = default_effect_names();
  SolveControls controls = head_frame_controls();  ///< [solver]; rtol defaults to kHeadFrameRtol (fem/parameters.hpp)
  bool project_psd = false;
  SkullConstraintOptions skull;           ///< [skull]: seam_band, max_bone_distance
  lhm::ModelOptions model_options;        ///< [head] mouth_cut: the tets cut along the lip line (lhm/mouth_cut.hpp)
  bool skin_detail = true;                ///< [head] skin_detail (HeadSolver::set_skin_detail); start: controls.start
  bool linear_fat_volume = false;         ///< [head] linear_fat_volume: report the linear rig's fat volume (a solve)
  bool sequence = false;                  ///< frames come from [sequence] (fem/sequence.hpp)
  std::vector<double> frame_times;        ///< [sequence]: each frame's time (s)
  Json sequence_info;                     ///< [sequence]: source, fps, frames, duration_s, notes
};

/// Parses and validates a head scene (no model is built yet). InputError on bad input.
HeadScene parse_head_scene(const toml::table& scene, const std::filesystem::path& file);

/// Solves frame `index` of `sc`: one HeadSolver::solve, or, with the effect "inertia" and
/// inertia.substeps K > 1, for every frame after the first K time steps with the weights linear
/// from the last frame's to this frame's (each step starting from the last with head.start =
/// "previous"). The result is the last step's; its stats' Newton iterations, load steps,
/// cutbacks and seconds are the sums over the steps. `previous`: the last frame's nodes or null.
SampleResult solve_head_frame(HeadSolver& solver, const HeadScene& sc, std::size_t index, const RowMatX3d* previous);

/// SceneRunner for kind = "head".
int run_head_scene(const toml::table& scene, const std::filesystem::path& scene_file,
                   const std::filesystem::path& out_dir, MPI_Comm comm);

}  // namespace softdeca::fem
