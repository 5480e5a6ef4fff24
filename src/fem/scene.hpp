#pragma once
// Scene files (TOML). The top-level key `kind` picks the scene type ("mesh" when absent):
//   kind = "mesh": a plain tet mesh with named sets, materials per region, Dirichlet sets,
//                  tractions, gravity (this file; documented in docs/fem.md).
//   kind = "head": a head model (added by the head scene code: one line in scene.cpp's list).
// Every scene type is one SceneRunner; unknown keys or names are InputError(file, key).
#include <mpi.h>

#include <filesystem>
#include <initializer_list>
#include <map>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "fem/fem_mesh.hpp"
#include "fem/model.hpp"
#include "fem/parameters.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

/// Runs one scene, writes its outputs into `out_dir` (staged) and returns the exit code.
using SceneRunner = int (*)(const toml::table& scene, const std::filesystem::path& scene_file,
                            const std::filesystem::path& out_dir, MPI_Comm comm);

/// Parses a TOML file; syntax errors become InputError(file, "line:col", ...).
toml::table load_scene(const std::filesystem::path& file);
/// The scene's kind ("mesh" if the key is absent).
std::string scene_kind(const toml::table& scene, const std::filesystem::path& file);
/// The runner of `kind`; InputError(file, "kind") if none is registered.
SceneRunner find_scene_runner(const std::string& kind, const std::filesystem::path& file);

// ---- TOML helpers shared by scene parsers ----

/// [key] as a table (nullptr if absent); InputError(file, field) if it is not a table.
const toml::table* get_table(const toml::table& t, const char* key, const std::string& file, const std::string& field);
/// key as a string; InputError(file, field) if absent or not a string.
std::string get_string(const toml::table& t, const char* key, const std::string& file, const std::string& field);
/// key as a string, `fallback` if absent; InputError(file, field) if not a string.
std::string get_string_or(const toml::table& t, const char* key, const std::string& fallback, const std::string& file,
                          const std::string& field);

/// Throws InputError(file, prefix + key) for a key of `t` not in `allowed`.
void check_keys(const toml::table& t, std::initializer_list<const char*> allowed, const std::string& file,
                const std::string& prefix);
/// A finite number at t[key] (int or float) or `fallback` when absent; InputError otherwise.
double get_number(const toml::table& t, const std::string& key, double fallback, const std::string& file,
                  const std::string& field);
/// The value of the declared key `p` (fem/parameters.hpp) at t[p.key], or `fallback` when absent:
/// a number (an integer for kInteger, true/false as 1/0 for kFlag) inside p's range, with
/// `hi_value` as the upper bound when p.hi_key is set. InputError(file, field, "got V, expected
/// RANGE") otherwise; NaN and inf reach the range check, so their message names the range too.
double param_at(const toml::table& t, const Param& p, double fallback, const std::string& file,
                const std::string& field, double hi_value = 0.0);
/// The scene's optional [solver] table (the declared solver.* keys: initial_step, min_step, rtol,
/// atol, max_newton, project_psd) into `controls` / `project_psd`; shared by every scene kind.
void parse_solver_table(const toml::table& scene, const std::string& file, SolveControls& controls, bool& project_psd);
/// A 3-vector of finite numbers at t[key]; InputError if absent/wrong.
Eigen::Vector3d get_vec3(const toml::table& t, const std::string& key, const std::string& file,
                         const std::string& field);
/// Material parameters from a table with the declared MATERIAL keys model, youngs_kpa, poisson,
/// density (validated against their declared ranges).
MaterialParams parse_material(const toml::table& t, const MaterialParams& defaults, const std::string& file,
                              const std::string& field);

// ---- kind = "mesh" ----

struct DirichletSpec {
  std::string set;
  std::array<bool, 3> constrained{false, false, false};
  Eigen::Vector3d displacement = Eigen::Vector3d::Zero();  ///< mm at load parameter s = 1
};
struct TractionSpec {
  std::string set;
  Eigen::Vector3d traction_mpa = Eigen::Vector3d::Zero();  ///< at s = 1
};

/// SolveControls{} with the mesh scenes' defaults: the whole load as the continuation's first step
/// (initial_step 1, halved where it fails) and the linear solver cg-gamg-plain (CG + GAMG with
/// plain aggregation, KSP rtol 1e-4). Measured on the block problem of issue 9 (classic NH
/// stretched to 1.5, 24,576 and 82,944 tets): 3 load steps / 9-10 Newton its -> 1 / 4, and the
/// solve 3.5x faster with the same reaction force (docs/fem.md, "Measured"); and the phased Newton
/// begins projected (projected_first), which saves the failed first exact step. An explicit [solver]
/// initial_step and the PETSc options (-ksp_rtol, -pc_gamg_agg_nsmooths, ...) still win.
SolveControls mesh_scene_controls();

struct MeshScene {
  std::filesystem::path file;                     ///< the scene file
  FemMesh mesh;
  std::vector<MaterialParams> region_materials;   ///< per mesh region
  std::vector<DirichletSpec> dirichlet;
  std::vector<TractionSpec> tractions;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< mm/s^2 (0 = off)
  SolveControls controls = mesh_scene_controls();
  bool project_psd = false;
};

/// Parses and validates a kind = "mesh" scene (mesh read, sets resolved). InputError on bad input.
MeshScene parse_mesh_scene(const toml::table& scene, const std::filesystem::path& file);

/// The model and its load path (prescribed displacements and forces at s = 1) of a mesh scene.
ElasticModel build_model(const MeshScene& scene, ScaledLoads* loads);

/// The validity rule of every scene kind: a state is valid when the solve converged, every value
/// is finite and no tet is inverted (det F <= 0). A converged but invalid state is a failed run
/// (exit code 1); its outputs are still written, and summary.json says valid = false and why.
bool state_is_valid(bool converged, bool finite, long long inverted_tets);
/// Tets with det F <= 0 (or NaN) in `det_F` (#T per-tet determinants).
long long count_inverted(const std::vector<double>& det_F);
/// Why a state is not valid ("" when it is): "not converged", "non-finite values", "N inverted tets".
std::string invalid_reason(bool converged, bool finite, long long inverted_tets);

/// SceneRunner for kind = "mesh": writes deformed.vtu (per-tet det_F, energy_density, region;
/// per-node displacement) and summary.json (with valid, inverted_tets, invalid_reason). Exit
/// code 0 only for a valid state (state_is_valid), 1 otherwise.
int run_mesh_scene(const toml::table& scene, const std::filesystem::path& scene_file,
                   const std::filesystem::path& out_dir, MPI_Comm comm);

}  // namespace softdeca::fem
