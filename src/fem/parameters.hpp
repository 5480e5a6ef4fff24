#pragma once
// Parameters declared once (the deal.II step-44 `Parameters` pattern): every scalar key of the
// scene files (kind = "mesh", kind = "head") with its unit, default, range and help text. The
// defaults are read from the C++ structs (MaterialParams{}, HeadMaterials{}, SolveControls{},
// lhm::TemplateOptions{}, SkullConstraintOptions{}), never written twice. The scene parsers,
// validate_material_params, the sweep spec parser (sweep::spec_parameters() reuses these
// declarations) and the CLI options check values against these ranges, so one value is accepted
// or rejected with the same message everywhere. `softdeca info --parameters` prints the table.
//
// Ranges (physically sound, stated once):
//   MATERIAL.youngs_kpa  E > 0 kPa        MATERIAL.poisson   -1 < nu < 0.5 (stable elastic solid)
//   MATERIAL.density     > 0 kg/m^3       materials.muscle_strength  0 < k_m <= 100
//   materials.fat_targeting  [0, 1]        solver.initial_step (0, 1], min_step (0, initial_step]
//   solver.rtol (0, 1), atol >= 0          solver.max_newton 1..1000
// Every range excludes NaN and +-inf.
#include <limits>
#include <string>
#include <vector>

#include "core/summary.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

enum class ParamType { kReal, kInteger, kFlag, kName };

/// One key of a scene file or sweep spec: what it is, its default and the values it accepts.
struct Param {
  std::string table;  ///< TOML table holding the key; "MATERIAL" stands for every material table
  std::string key;    ///< key inside the table, e.g. "poisson"
  ParamType type = ParamType::kReal;
  std::string unit;   ///< "kPa", "kg/m^3", "mm"; "" for dimensionless numbers, flags and names
  double default_value = 0.0;       ///< kReal, kInteger, kFlag (0 = false, 1 = true)
  std::string default_name;         ///< kName
  std::vector<std::string> names;   ///< kName: the accepted names
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;  ///< infinite ends are always open (values must be finite)
  std::string hi_key;  ///< when set, the upper bound is this key's value (same table), inclusive
  /// When set, an absent key is not default_value but derived from the input (e.g.
  /// inertia.frame_interval: the sequence's frame times); default_text() returns this text.
  std::string derived_default;
  std::string used_in; ///< which files read it, e.g. "mesh, head, sweep"
  std::string help;

  /// "table.key" ("key" when table is empty).
  std::string full_key() const;
  /// True when v lies in the range; `hi_value` is the bound used when hi_key is set.
  bool contains(double v, double hi_value) const;
  bool contains(double v) const { return contains(v, hi); }
  /// The range as written in messages: "-1 < poisson < 0.5", "youngs_kpa > 0 kPa",
  /// "max_newton in 1..1000" (integers), "0 < min_step <= initial_step", "one of: a, b".
  std::string range_text() const;
  /// The default as text ("0.45", "50", "false", "stable-neo-hookean").
  std::string default_text() const;
  /// `v` when contains(v, hi_value); else InputError(file, field, "got V, expected RANGE").
  double check(double v, const std::string& file, const std::string& field) const;
  double check(double v, double hi_value, const std::string& file, const std::string& field) const;
  /// kName: `name` when it is one of `names`; else InputError(file, field, ...).
  const std::string& check_name(const std::string& name, const std::string& file, const std::string& field) const;
  /// Copy with another table, default and files (a key that appears under another name).
  Param renamed(const std::string& new_table, double new_default, const std::string& new_used_in) const;
  Json to_json() const;
};

/// A real key with range lo (< or <=) v (< or <=) hi (infinite ends open).
Param real_param(const std::string& table, const std::string& key, const std::string& unit, double def, double lo,
                 bool lo_open, double hi, bool hi_open, const std::string& used_in, const std::string& help);
/// An integer key in lo..hi.
Param integer_param(const std::string& table, const std::string& key, int def, int lo, int hi,
                    const std::string& used_in, const std::string& help);

/// Every declared key of the scene files, in the order `softdeca info --parameters` prints them.
const std::vector<Param>& scene_parameters();
/// The declared key `table`.`key` of scene_parameters(); std::logic_error if none (a bug).
const Param& scene_parameter(const std::string& table, const std::string& key);

/// Fixed-width text table of `params` (key, unit, default, range, used in, help).
std::string parameter_table_text(const std::vector<Param>& params);

/// Shortest text that reads back as `v` ("0.45", "1e-08", "inf").
std::string format_number(double v);

/// The Newton tolerance of head frames (head scenes, sweeps, `softdeca bench solve`, the studies):
/// 1e-5 relative to each load step's first residual. Mesh scenes keep SolveControls{}.rtol
/// (1e-8). Measured at L4-K2 over the 20 expressions of `bench solve`: one Newton step fewer
/// (median 1.50 -> 1.09 s) with skins within 2e-4 mm of rtol 1e-8, against a discretisation error
/// of 0.04-0.4 mm at level 4 (docs/fem.md, "Measured"). An explicit [solver] rtol or -snes_rtol
/// still wins.
inline constexpr double kHeadFrameRtol = 1e-5;
/// The Newton tolerance of head frames before issue 9 (SolveControls{}.rtol); a sweep spec
/// without [solver] rtol hashed this value (sweep/spec.hpp).
inline constexpr double kHistoricalHeadFrameRtol = 1e-8;
/// SolveControls{} with the head frames' defaults (rtol = kHeadFrameRtol).
SolveControls head_frame_controls();

}  // namespace softdeca::fem
