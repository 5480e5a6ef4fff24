// The effect registry: one line per effect (application order).
#include <algorithm>

#include "core/error.hpp"
#include "fem/effects/effect.hpp"

namespace softdeca::fem {

const std::vector<EffectEntry>& effect_registry() {
  static const std::vector<EffectEntry> entries = {
      {"elasticity", make_elasticity_effect, "passive hyperelastic fat and muscle layers (required)"},
      {"muscles", make_muscles_effect, "shape-targeting muscle activation from the 52 weights"},
      {"jaw", make_jaw_effect, "rigid mandible motion from jawOpen/jawLeft/jawRight/jawForward"},
  };
  return entries;
}

void validate_effect_names(const std::vector<std::string>& names, const std::string& source) {
  const auto& reg = effect_registry();
  std::string known;
  for (const auto& e : reg) known += (known.empty() ? "" : ", ") + std::string(e.name);
  for (const auto& n : names)
    if (std::none_of(reg.begin(), reg.end(), [&](const EffectEntry& e) { return n == e.name; }))
      throw InputError(source, "effects", "unknown effect '" + n + "' (known: " + known + ")");
  if (std::find(names.begin(), names.end(), "elasticity") == names.end())
    throw InputError(source, "effects", "'elasticity' must be listed (known: " + known + ")");
}

std::vector<std::string> default_effect_names() {
  std::vector<std::string> names;
  for (const auto& e : effect_registry()) names.emplace_back(e.name);
  return names;
}

std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> make_effects(
    const std::vector<std::string>& names, const std::string& source) {
  validate_effect_names(names, source);
  std::vector<std::pair<std::string, std::unique_ptr<HeadEffect>>> out;
  for (const auto& e : effect_registry())
    if (std::find(names.begin(), names.end(), e.name) != names.end()) out.emplace_back(e.name, e.make());
  return out;
}

}  // namespace softdeca::fem
