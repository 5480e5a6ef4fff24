#include "lhm/template_key.hpp"

#include <CGAL/version.h>

#include <cstdint>
#include <cstdio>
#include <cstring>

#include "core/error.hpp"
#include "core/hash.hpp"
#include "core/h5.hpp"
#include "lhm/generator_sources_hash.hpp"  // generated: kGeneratorSourcesHash

namespace softdeca::lhm {

std::string template_key(const TemplateOptions& options) {
  Fnv1a64 f;
  f.text("softdeca-template");
  f.integer(kTemplateVersion);
  f.integer(options.level);
  f.integer(options.layers);
  f.bytes(&options.skin_edge_mm, sizeof options.skin_edge_mm);
  f.text(kGeneratorSourcesHash);
  f.integer(static_cast<long long>(CGAL_VERSION_NR));
  return f.hex();
}

std::string stored_template_key(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "model.h5";
  if (!std::filesystem::exists(path)) return "";
  h5::Handle f = h5::open_file(path.string(), false);
  if (H5Aexists(f, "template_key") <= 0) return "";
  return h5::read_attr_string(f, "template_key", path.string());
}

void store_template_key(const std::filesystem::path& dir, const std::string& key) {
  h5::Handle f = h5::open_file((dir / "model.h5").string(), true);
  h5::write_attr(f, "template_key", key);
}

std::optional<HeadModel> load_keyed_model(const std::filesystem::path& dir, const std::string& key, std::string* why) {
  auto refuse = [&](const std::string& reason) -> std::optional<HeadModel> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (!std::filesystem::exists(dir / "model.h5")) return refuse("no model.h5");
  try {
    const std::string stored = stored_template_key(dir);
    if (stored.empty()) return refuse("no template_key (written before keys or by another tool; expected " + key + ")");
    if (stored != key)
      return refuse("template_key " + stored + ", this build's " + key + " (another template generator, level, layers or format)");
    return load_model(dir);
  } catch (const InputError& e) {
    return refuse(e.what());
  }
}

}  // namespace softdeca::lhm
