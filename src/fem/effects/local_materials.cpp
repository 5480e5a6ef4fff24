// Effect "local-materials": spatially varying stiffness and muscle strength. Every tet e gets
//     E_e   = m_E(e) E_region(e)                       (fat / muscle material of its layer)
//     k_m,e = m_S(e) k_m          (actuated tets, effect "muscles": E = k_m,e m_E(e) E_muscle)
//     m_E(e) = youngs[face region of e] * youngs_map[v_e]^s
//     m_S(e) = strength[face region of e] * strength_map[v_e]^s
// with v_e the skin vertex nearest e's centroid and its face region (face_regions.hpp), s the
// maps' exponent local_materials.map_scale (default 1: the map as read; 0: none; a sweep samples
// it per row); a region or map not given contributes 1. Poisson's ratio and density stay. Materials are built
// once per distinct (layer, multiplier) pair and the tets re-slotted (model.tet_material), after
// elasticity and muscles set up their slots (registry order).
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/effects/settings.hpp"

#include <cmath>
#include <map>
#include <optional>

#include "core/error.hpp"
#include "fem/material.hpp"
#include "fem/parameters.hpp"

namespace softdeca::fem {
namespace {

/// A per-vertex map's value at v with the maps' exponent s: m_v^s (1 where there is no map; the
/// value itself at s = 1, so a scene without map_scale multiplies exactly as before).
double map_value(const std::vector<double>& map, int v, double s) {
  if (map.empty()) return 1.0;
  return s == 1.0 ? map[static_cast<std::size_t>(v)] : std::pow(map[static_cast<std::size_t>(v)], s);
}

/// Per-region multipliers (label order) from a name -> value map, each checked against `p`.
std::vector<double> region_multipliers(const std::map<std::string, double>& m, const Param& p, const std::string& table) {
  std::vector<double> out(face_region_names().size(), 1.0);
  for (const auto& [name, f] : m)
    out[face_region_index(name, "materials", table)] = p.check(f, "materials", table + "." + name);
  return out;
}

class LocalMaterials : public HeadEffect {
 public:
  void build(HeadProblem& p) override { base_slot_ = p.model.tet_material; }

  void begin_sample(HeadProblem& p, const SampleSetup& s) override {
    const LocalMaterialSettings& cfg = s.materials.local_materials;
    settings_ = cfg;
    const std::vector<double> youngs =
        region_multipliers(cfg.youngs_factor, scene_parameter("local_materials.youngs", "REGION"), "local_materials.youngs");
    const std::vector<double> strength = region_multipliers(
        cfg.strength_factor, scene_parameter("local_materials.strength", "REGION"), "local_materials.strength");
    static const std::vector<double> none;
    const std::vector<double>& youngs_map = cfg.maps ? cfg.maps->youngs : none;
    const std::vector<double>& strength_map = cfg.maps ? cfg.maps->strength : none;
    check_local_material_maps(cfg, p.head.skin.num_vertices());
    const double s_map = scene_parameter("local_materials", "map_scale").check(cfg.map_scale, "materials", "local_materials.map_scale");
    const bool any = !cfg.youngs_factor.empty() || !cfg.strength_factor.empty() || !youngs_map.empty() ||
                     !strength_map.empty();
    p.model.tet_material = base_slot_;
    materials_ = static_cast<long long>(p.model.materials.size());
    if (!any) return;
    if (!regions_) regions_ = face_regions(p.head);  // once per identity
    // Base parameters of the three slots of effects/elasticity.cpp.
    MaterialParams actuated = s.materials.muscle;
    actuated.youngs_kpa *= s.materials.muscle_strength;
    const MaterialParams base[3] = {s.materials.fat, s.materials.muscle, actuated};
    p.model.materials.resize(3);
    std::map<std::pair<int, double>, int> slot;  // (base slot, multiplier) -> material slot
    min_e_ = max_e_ = 1.0;
    for (std::size_t e = 0; e < base_slot_.size(); ++e) {
      const int b = base_slot_[e];
      const int v = regions_->tet_skin_vertex[e], r = regions_->tet[e];
      double m = youngs[r] * map_value(youngs_map, v, s_map);
      if (b == HeadProblem::kActuatedMaterial) m *= strength[r] * map_value(strength_map, v, s_map);
      min_e_ = std::min(min_e_, m), max_e_ = std::max(max_e_, m);
      if (m == 1.0) continue;
      auto [it, fresh] = slot.try_emplace({b, m}, static_cast<int>(p.model.materials.size()));
      if (fresh) {
        MaterialParams q = base[b];
        q.youngs_kpa *= m;
        p.model.materials.push_back(make_material(q, "materials", "local_materials"));
      }
      p.model.tet_material[e] = it->second;
    }
    materials_ = static_cast<long long>(p.model.materials.size());
  }

  Json report() const override {
    Json j = {{"materials", materials_}, {"min_multiplier", min_e_}, {"max_multiplier", max_e_}};
    Json y = Json::object(), k = Json::object();
    for (const auto& [n, f] : settings_.youngs_factor) y[n] = f;
    for (const auto& [n, f] : settings_.strength_factor) k[n] = f;
    j["youngs"] = y;
    j["strength"] = k;
    j["map_file"] = settings_.map_file;
    j["map_scale"] = settings_.map_scale;
    if (regions_) j["regions"] = regions_->to_json();
    return j;
  }

 private:
  std::vector<int> base_slot_;  ///< per tet: the slot elasticity/muscles gave it
  std::optional<FaceRegions> regions_;
  LocalMaterialSettings settings_;
  long long materials_ = 0;
  double min_e_ = 1.0, max_e_ = 1.0;
};

}  // namespace

std::unique_ptr<HeadEffect> make_local_materials_effect() { return std::make_unique<LocalMaterials>(); }

}  // namespace softdeca::fem
