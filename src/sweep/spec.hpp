#pragma once
// The sweep spec (TOML, inputs/sweeps/*.toml): identities x expressions x materials, the scene's
// effects and resolution, solver retry controls. Parsed strictly: unknown keys, empty ranges,
// min > max, counts <= 0 or non-physical values throw InputError(file, key, expected).
// Every rank parses the same file to the same samples (no communication needed).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/parameters.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::sweep {

/// One identity of the sweep.
struct IdentitySpec {
  enum class Kind { kTemplate, kProcedural, kFile, kModel };
  Kind kind = Kind::kTemplate;
  std::string name;          ///< "template", "proc-<seed>-<i>", the file's stem or the model folder's name
  std::uint64_t seed = 0;    ///< procedural: the seed of sample_identities(seed, count)
  int count = 0;             ///< procedural: count passed to sample_identities
  int index = 0;             ///< procedural: which of the `count` coefficient vectors
  std::filesystem::path file;  ///< file: skin in template topology (OBJ/PLY); model: the folder
  std::uint64_t key = 0;     ///< hash of the above (file: of its bytes; model: of model.h5's bytes)
};

/// One expression frame: 52 ARKit weights (Apple's order, lhm::arkit_names()).
struct ExpressionSpec {
  std::string name;  ///< e.g. "neutral", "jawOpen@0.5", "random-3-1", "smile.csv#12"
  std::array<double, 52> weights{};
};

/// One sequence ([[sequences]]): frames in time, solved in order as one unit of work per
/// (identity, material), each frame from the last (and, with the effect "inertia", a time step).
struct SequenceSpec {
  std::string name;    ///< `name`, else the take's stem or "keys-<i>"
  std::string source;  ///< the take's file name, or "keys" (a procedural sequence)
  double fps = 0;      ///< frames per second of the source
  std::vector<double> times;                    ///< F frame times, s from the first frame
  std::vector<std::array<double, 52>> weights;  ///< F frames of 52 ARKit weights
  /// Effect "inertia": the time step h (s) = frame interval ([inertia] frame_interval or the
  /// frames' uniform spacing) / substeps; 0 without it.
  double time_step = 0;
};

/// A material parameter: fixed (min == max) or a range sampled on a linear or log scale.
struct ParamRange {
  std::string name;   ///< e.g. "fat.youngs_kpa"
  std::string unit;   ///< e.g. "kPa"
  double min = 0, max = 0;
  bool log_scale = false;
  bool varied() const { return max > min; }
  /// Map u in [0,1) to the range.
  double at(double u) const;
};

enum class MaterialSampling { kSobol, kLatinHypercube, kGrid };

/// A setting of an optional effect sampled like a material parameter ([materials.gravity] g,
/// [materials.paralysis] level, [materials.weight_change] fat_volume_factor and regions.REGION,
/// [materials.local_materials] youngs.REGION, strength.REGION and map_scale): which field of
/// fem::HeadMaterials a column of /samples/params sets.
struct EffectParam {
  enum class Field { kGravityG, kParalysisLevel, kFatVolumeFactor, kFatRegionFactor, kYoungsRegion, kStrengthRegion, kMapScale };
  Field field = Field::kGravityG;
  std::string region;  ///< face region of the *Region fields
  /// Gravity: the unit direction of the spec's [gravity] (default -Y), scaled by g * 9810 mm/s^2.
  std::array<double, 3> direction{0.0, -1.0, 0.0};
  /// Sets the field to `value` in `m` (after the spec's fixed effect settings were copied in).
  void apply(double value, fem::HeadMaterials& m) const;
};

struct MaterialSpec {
  MaterialSampling sampling = MaterialSampling::kSobol;
  int count = 1;          ///< sobol / lhs: number of material samples
  int points = 2;         ///< grid: nodes per varied parameter
  std::uint64_t seed = 1; ///< sobol: digital shift (0 = none); lhs: permutations and jitter
  std::string fat_model = "stable-neo-hookean", muscle_model = "stable-neo-hookean";
  /// First these 8, in this order: fat.{youngs_kpa, poisson, density}, muscle.{youngs_kpa,
  /// poisson, density}, muscle_strength, fat_targeting. They are the columns of /samples/params.
  /// Then the effect settings given in [materials.EFFECT] tables, in the order of
  /// effect_params (one column each; none without such tables, so earlier specs keep 8 columns).
  std::vector<ParamRange> params;
  std::vector<EffectParam> effect_params;  ///< params[8 + k] sets effect_params[k]
  /// Isochoric shape targets per region (fixed for the sweep, not sampled; fem::HeadMaterials).
  bool isochoric_muscle = fem::HeadMaterials{}.isochoric_muscle;
  bool isochoric_fat = fem::HeadMaterials{}.isochoric_fat;
};

/// The sweep's solver controls: SolveControls' fields and defaults, plus retries.
struct SolverSpec {
  double initial_step = fem::SolveControls{}.initial_step;  ///< of the first try
  double min_step = fem::SolveControls{}.min_step;
  int retries = 3;                                          ///< further tries, each halving initial_step
  /// Newton tolerance: head frames' default (fem::kHeadFrameRtol) unless [solver] rtol is given.
  /// The canonical spec holds the resolved value, so a spec that relied on the default before
  /// (1e-8, fem::kHistoricalHeadFrameRtol) hashes differently now; a restart of its results
  /// file is refused with a message that names the fix (historical_rtol_hash()).
  double rtol = fem::head_frame_controls().rtol, atol = fem::SolveControls{}.atol;
  int max_newton = fem::SolveControls{}.max_newton;
  bool rtol_given = false;  ///< [solver] rtol was in the file (not part of the canonical spec)
};

struct SweepSpec {
  std::filesystem::path file;  ///< where it was read from
  std::string text;            ///< the file's bytes (stored in /meta)
  std::string name;
  std::vector<IdentitySpec> identities;
  std::vector<ExpressionSpec> expressions;
  std::vector<SequenceSpec> sequences;  ///< [[sequences]] (may be empty; expressions may be then)
  MaterialSpec materials;
  std::vector<std::string> effects;  ///< checked by the FEM's registry at parse time; absent: elasticity, muscles, jaw
  /// Settings of the optional effects ([gravity], [paralysis], [weight_change], [local_materials];
  /// fem/effects/settings.hpp), the same for every sample; only these fields of it are used.
  fem::HeadMaterials effect_settings;
  int level = 3, layers = 1;         ///< resolution: wrap icosphere level, tet layers per tissue
  /// [resolution] mouth_cut (default false): the heads cut along the lip line on load
  /// (lhm::ModelOptions); in the canonical spec and the samples' ids only when set.
  bool mouth_cut = false;
  SolverSpec solver;
  Json canonical;    ///< resolved spec (defaults filled, CSV frames inlined), sorted keys
  std::string hash;  ///< 16 hex digits: FNV-1a 64 of canonical.dump()
};

/// One FEM solve of the sweep: a result row. Rows are identity-major: identity i's rows are its
/// E x M expression rows, (expression e, material m) at offset e * M + m, then for each sequence
/// q and material m the F_q frames of q in order. The samples of one identity are consecutive
/// (its head model is built once per rank group); a sequence's frames for one material are one
/// unit of work (work_units()).
struct Sample {
  int row = 0;
  int identity = 0, expression = 0, material = 0;  ///< expression: -1 for a sequence's frame
  int sequence = -1;  ///< index into SweepSpec::sequences; -1 for an expression
  int frame = 0;      ///< the frame's index in its sequence (0 for an expression)
  int frames = 1;     ///< frames of its unit: the sequence's F, 1 for an expression
  double time = 0;    ///< s from the sequence's first frame (0 for an expression)
  std::array<double, 52> weights{};
  fem::HeadMaterials materials;
  std::vector<double> params;  ///< P values, MaterialSpec::params order
  std::uint64_t id = 0;        ///< hash of identity key, weights, materials, effects, resolution
  std::uint64_t seed = 0;      ///< splitmix64(id): for anything random inside the solve
};

/// A unit of work: rows [first_row, first_row + frames) solved in order by one rank group (an
/// expression: one row; a sequence for one identity and material: its frames). Restarts and
/// retries redo a unit from its first row.
struct WorkUnit {
  long long first_row = 0;
  int frames = 1;
};
/// The units of `samples` (row order), from each sample's frame and frames.
std::vector<WorkUnit> work_units(const std::vector<Sample>& samples);

/// The declared keys of a sweep spec (the scene keys it shares, fem/parameters.hpp, with the
/// sweep's defaults, plus solver.retries and resolution.level/layers); printed by
/// `softdeca info --parameters`. Fixed values and both ends of [min, max] are checked against them.
const std::vector<fem::Param>& spec_parameters();
/// The declared key `table`.`key` of spec_parameters(); std::logic_error if none (a bug).
const fem::Param& spec_parameter(const std::string& table, const std::string& key);

/// Parse and validate a spec file. Relative paths inside it (identity files, CSVs) resolve
/// against the spec's folder.
SweepSpec parse_spec(const std::filesystem::path& path);
/// Parse from text (tests); `file` names the source in messages and anchors relative paths.
SweepSpec parse_spec_text(const std::string& text, const std::filesystem::path& file);

/// The hash `spec` had when head frames defaulted to rtol 1e-8 (its canonical spec with
/// solver.rtol = fem::kHistoricalHeadFrameRtol); empty when [solver] rtol is given or the
/// historical value equals the default (nothing changed for it).
std::string historical_rtol_hash(const SweepSpec& spec);

/// Material design: M by P parameter values (the sampled design mapped to the ranges).
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
material_values(const MaterialSpec& spec);

/// All samples of the sweep in row order.
std::vector<Sample> expand_samples(const SweepSpec& spec);

/// Live Link Face CSV (Timecode,BlendShapeCount,EyeBlinkLeft,...,HeadYaw,...): one frame per
/// row, head and eye rotation columns ignored. `stride` keeps every stride-th frame, at most
/// `max_frames` (0: all). InputError on unknown columns, bad numbers or weights outside 0..1, and
/// (when `require_all_shapes`, a spec's default) a header without a column for one of the 52 shapes.
std::vector<ExpressionSpec> read_live_link_csv(const std::filesystem::path& path, int stride,
                                               int max_frames, bool require_all_shapes = true);

}  // namespace softdeca::sweep
