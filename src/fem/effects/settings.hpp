#pragma once
// The scene tables of the optional head effects: [gravity], [paralysis], [weight_change],
// [local_materials], [inertia] (syntax: docs/fem-head.md, "Effects"; example scenes inputs/scenes/). Each is
// read into its settings in HeadMaterials (sample_api.hpp). A table whose effect is not listed is
// an InputError (it would be silently ignored); names, vectors and ranges are checked here
// (declared keys, fem/parameters.cpp), muscle names and per-vertex map lengths once the head is
// known (the effects' begin_sample), all before anything is written.
#include <filesystem>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include "core/summary.hpp"
#include "fem/sample_api.hpp"

namespace softdeca::fem {

/// Reads every effect table of `scene` into `m`. `effects`: the scene's effect list. Relative
/// paths (local_materials.map_file) resolve against `file`'s folder.
void parse_effect_tables(const toml::table& scene, const std::vector<std::string>& effects,
                         const std::filesystem::path& file, HeadMaterials& m);

/// The settings of the listed optional effects that differ from their defaults, as JSON (sorted
/// keys; per-vertex maps as their file, row count and a content hash): {} when none differs. The
/// sweep spec canonicalises and hashes it (so a restart reproduces the settings, and earlier
/// specs keep their hashes).
Json effect_settings_json(const HeadMaterials& m, const std::vector<std::string>& effects);

/// Copies the optional effects' settings (gravity, paralysis, weight_change, local_materials, inertia) of
/// `from` into `to`, leaving the materials as they are.
void copy_effect_settings(const HeadMaterials& from, HeadMaterials& to);

/// Per-vertex multiplier maps (CSV): a header naming the columns, youngs_factor and/or
/// strength_factor, then one row per skin vertex (template order). InputError naming the line
/// and column of a non-numeric cell, an unknown or repeated column, or a file without rows.
void read_local_material_maps(const std::filesystem::path& file, LocalMaterialSettings& s);

/// The per-vertex maps of `s` (none: nothing to check) against a skin of `skin_vertices`
/// vertices: InputError(map file, column, "expected N rows ...") for a map of another length, or
/// naming the skin vertex of a value outside the declared range. Effect local-materials checks
/// them against each head; the sweep against the results' skin before it writes anything.
void check_local_material_maps(const LocalMaterialSettings& s, int skin_vertices);

}  // namespace softdeca::fem
