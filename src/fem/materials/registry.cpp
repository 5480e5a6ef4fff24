// Material registry and the parameter validation shared by every material.
#include "fem/materials/registry.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "fem/units.hpp"

namespace softdeca::fem {

const std::vector<MaterialEntry>& material_registry() {
  static const std::vector<MaterialEntry> list = {
      {"stable-neo-hookean", &make_stable_neo_hookean},  // default (Smith, de Goes, Kim 2018)
      {"neo-hookean", &make_neo_hookean},                // classic compressible
  };
  return list;
}

std::vector<std::string> material_names() {
  std::vector<std::string> names;
  for (const auto& e : material_registry()) names.emplace_back(e.name);
  return names;
}

Lame lame_from_young_poisson(double E, double nu) {
  return {E / (2.0 * (1.0 + nu)), E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))};
}

namespace {
std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
const MaterialEntry* find_entry(const std::string& name) {
  for (const auto& e : material_registry())
    if (name == e.name) return &e;
  return nullptr;
}
}  // namespace

void validate_material_params(const MaterialParams& p, const std::string& source,
                              const std::string& prefix) {
  if (!find_entry(p.model)) {
    std::string known;
    for (const auto& n : material_names()) known += (known.empty() ? "" : ", ") + n;
    throw InputError(source, prefix + ".model", "unknown material '" + p.model + "' (expected one of: " + known + ")");
  }
  if (!std::isfinite(p.youngs_kpa) || p.youngs_kpa <= 0.0)
    throw InputError(source, prefix + ".youngs_kpa", "E = " + fmt(p.youngs_kpa) + " kPa (expected a finite E > 0)");
  if (!std::isfinite(p.poisson) || p.poisson <= -1.0 || p.poisson >= 0.5)
    throw InputError(source, prefix + ".poisson", "nu = " + fmt(p.poisson) + " (expected -1 < nu < 0.5)");
  if (!std::isfinite(p.density) || p.density <= 0.0)
    throw InputError(source, prefix + ".density", "density = " + fmt(p.density) + " kg/m^3 (expected a finite density > 0)");
}

MaterialPtr make_material(const MaterialParams& p, const std::string& source, const std::string& prefix) {
  validate_material_params(p, source, prefix);
  const Lame classic = lame_from_young_poisson(units::mpa_from_kpa(p.youngs_kpa), p.poisson);
  return find_entry(p.model)->make(classic, units::tonne_per_mm3_from_kg_per_m3(p.density));
}

double Material::energy(const Mat3& F) const {
  MaterialEval e;
  evaluate(F, kEnergy, e);
  return e.psi;
}
Mat3 Material::stress(const Mat3& F) const {
  MaterialEval e;
  evaluate(F, kStress, e);
  return e.P;
}
Mat9 Material::tangent(const Mat3& F) const {
  MaterialEval e;
  evaluate(F, kTangent, e);
  return e.dPdF;
}

}  // namespace softdeca::fem
