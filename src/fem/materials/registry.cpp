// Material registry and the parameter validation shared by every material.
#include "fem/materials/registry.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "fem/parameters.hpp"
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
const MaterialEntry* find_entry(const std::string& name) {
  for (const auto& e : material_registry())
    if (name == e.name) return &e;
  return nullptr;
}
}  // namespace

void validate_material_params(const MaterialParams& p, const std::string& source,
                              const std::string& prefix) {
  // Names and ranges declared once in fem/parameters.cpp (the same text in scenes, sweeps and here).
  scene_parameter("MATERIAL", "model").check_name(p.model, source, prefix + ".model");
  scene_parameter("MATERIAL", "youngs_kpa").check(p.youngs_kpa, source, prefix + ".youngs_kpa");
  scene_parameter("MATERIAL", "poisson").check(p.poisson, source, prefix + ".poisson");
  scene_parameter("MATERIAL", "density").check(p.density, source, prefix + ".density");
}

MaterialPtr make_material(const MaterialParams& p, const std::string& source, const std::string& prefix) {
  validate_material_params(p, source, prefix);
  const Lame classic = lame_from_young_poisson(units::mpa_from_kpa(p.youngs_kpa), p.poisson);
  return with_inversion_barrier(find_entry(p.model)->make(classic, units::tonne_per_mm3_from_kg_per_m3(p.density)),
                                inversion_barrier_from_options());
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
