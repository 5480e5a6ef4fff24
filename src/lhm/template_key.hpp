#pragma once
// The key of a cached template (issue 13): a hash of everything that determines what
// build_template builds, stored on the cache's model.h5 (attribute `template_key`) and compared
// on load, so a cache written by another generator is rebuilt instead of used. The generator is
// named by the hash of src/lhm's sources (generated at build time), since a template version
// (kTemplateVersion) can change in the tree before it is bumped: a pre-release version-3 cache
// passed every other check and gave other figures (docs/stability.md).
#include <filesystem>
#include <optional>
#include <string>

#include "lhm/head_model.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

/// 16 hex digits: FNV-1a 64 of the model-format version (kTemplateVersion), options.level,
/// options.layers, options.skin_edge_mm, the hash of src/lhm's sources and the CGAL version
/// (its meshers make the anatomy). Any change of one of them changes the key.
std::string template_key(const TemplateOptions& options);

/// DIR/model.h5's `template_key` attribute; "" when the file or the attribute is absent.
std::string stored_template_key(const std::filesystem::path& dir);

/// Adds the attribute `template_key` = key to DIR/model.h5 (a file without it, e.g. one just
/// written by save_model into a staging folder, before it is renamed into place).
void store_template_key(const std::filesystem::path& dir, const std::string& key);

/// DIR/model.h5 when it carries `key` and loads; otherwise nullopt with the reason in `why`
/// (no model, no key, another key, or the loader's InputError). Never a model of another key.
std::optional<HeadModel> load_keyed_model(const std::filesystem::path& dir, const std::string& key, std::string* why);

}  // namespace softdeca::lhm
