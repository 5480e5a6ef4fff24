// Scene tables of the optional head effects (settings.hpp).
#include "fem/effects/settings.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/hash.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/parameters.hpp"
#include "fem/scene.hpp"
#include "fem/units.hpp"

namespace softdeca::fem {
namespace {

bool listed(const std::vector<std::string>& effects, const char* name) {
  return std::find(effects.begin(), effects.end(), name) != effects.end();
}

/// The table `key` of the scene, or nullptr; InputError when its effect is not listed.
const toml::table* effect_table(const toml::table& t, const char* key, const char* effect,
                                const std::vector<std::string>& effects, const std::string& file) {
  const toml::table* tab = get_table(t, key, file, key);
  if (tab && !listed(effects, effect))
    throw InputError(file, key, std::string("[") + key + "] is given but the effect '" + effect +
                                    "' is not listed in effects (it would be ignored)");
  return tab;
}

/// A table {REGION = value, ...} under t[key]: face region names checked, values in p's range.
std::map<std::string, double> region_values(const toml::table& t, const char* key, const Param& p,
                                            const std::string& file, const std::string& field) {
  std::map<std::string, double> out;
  const toml::table* r = get_table(t, key, file, field);
  if (!r) return out;
  for (const auto& [k, v] : *r) {
    const std::string name(k.str()), f = field + "." + name;
    face_region_index(name, file, f);
    if (!(v.is_integer() || v.is_floating_point())) throw InputError(file, f, "expected a number (" + p.range_text() + ")");
    out[name] = p.check(v.value<double>().value(), file, f);
  }
  return out;
}

void parse_gravity(const toml::table& g, const std::string& file, GravitySettings& s) {
  check_keys(g, {"direction", "g"}, file, "gravity.");
  Eigen::Vector3d dir(0, -1, 0);
  if (g.get("direction")) {
    dir = get_vec3(g, "direction", file, "gravity.direction");  // finite numbers (NaN: InputError)
    if (!(dir.norm() > 0)) throw InputError(file, "gravity.direction", "expected a non-zero vector");
  }
  const double mag = param_at(g, scene_parameter("gravity", "g"), 1.0, file, "gravity.g");
  const Eigen::Vector3d a = mag * units::kStandardGravity * dir.normalized();
  s.acceleration = {a.x(), a.y(), a.z()};
}

void parse_paralysis(const toml::table& t, const std::string& file, ParalysisSettings& s) {
  check_keys(t, {"side", "muscles", "level"}, file, "paralysis.");
  s.source = file;
  const Param& side = scene_parameter("paralysis", "side");
  s.side = side.check_name(get_string_or(t, "side", s.side, file, "paralysis.side"), file, "paralysis.side");
  s.level = param_at(t, scene_parameter("paralysis", "level"), s.level, file, "paralysis.level");
  if (const toml::node* m = t.get("muscles")) {
    const toml::array* a = m->as_array();
    if (!a) throw InputError(file, "paralysis.muscles", "expected an array of muscle names");
    for (const auto& n : *a) {
      if (!n.is_string()) throw InputError(file, "paralysis.muscles", "expected an array of strings");
      s.muscles.push_back(n.value<std::string>().value());
    }
  }
  if (s.side == "none" && s.muscles.empty())
    throw InputError(file, "paralysis", "nothing paralysed: give side = \"left\"/\"right\"/\"both\" or muscles = [...]");
}

void parse_weight_change(const toml::table& t, const std::string& file, WeightChangeSettings& s) {
  check_keys(t, {"fat_volume_factor", "regions"}, file, "weight_change.");
  s.fat_volume_factor = param_at(t, scene_parameter("weight_change", "fat_volume_factor"), s.fat_volume_factor, file,
                                 "weight_change.fat_volume_factor");
  s.region_factor = region_values(t, "regions", scene_parameter("weight_change.regions", "REGION"), file,
                                  "weight_change.regions");
}

void parse_contact(const toml::table& t, const std::string& file, ContactSettings& s) {
  check_keys(t, {"dhat_mm", "stiffness", "teeth", "eyelids"}, file, "contact.");
  s.dhat_mm = param_at(t, scene_parameter("contact", "dhat_mm"), s.dhat_mm, file, "contact.dhat_mm");
  s.stiffness = param_at(t, scene_parameter("contact", "stiffness"), s.stiffness, file, "contact.stiffness");
  s.teeth = param_at(t, scene_parameter("contact", "teeth"), s.teeth ? 1.0 : 0.0, file, "contact.teeth") != 0.0;
  s.eyelids =
      param_at(t, scene_parameter("contact", "eyelids"), s.eyelids ? 1.0 : 0.0, file, "contact.eyelids") != 0.0;
}

void parse_inertia(const toml::table& t, const std::string& file, InertiaSettings& s) {
  check_keys(t, {"scheme", "damping", "stiffness_damping", "substeps", "frame_interval"}, file, "inertia.");
  s.scheme = scene_parameter("inertia", "scheme")
                 .check_name(get_string_or(t, "scheme", s.scheme, file, "inertia.scheme"), file, "inertia.scheme");
  s.damping = param_at(t, scene_parameter("inertia", "damping"), s.damping, file, "inertia.damping");
  s.stiffness_damping = param_at(t, scene_parameter("inertia", "stiffness_damping"), s.stiffness_damping, file,
                                 "inertia.stiffness_damping");
  s.substeps = static_cast<int>(param_at(t, scene_parameter("inertia", "substeps"), s.substeps, file, "inertia.substeps"));
  s.frame_interval = param_at(t, scene_parameter("inertia", "frame_interval"), s.frame_interval, file, "inertia.frame_interval");
}

void parse_local_materials(const toml::table& t, const std::vector<std::string>& effects,
                           const std::filesystem::path& path, LocalMaterialSettings& s) {
  const std::string file = path.string();
  check_keys(t, {"youngs", "strength", "map_file", "map_scale"}, file, "local_materials.");
  s.youngs_factor = region_values(t, "youngs", scene_parameter("local_materials.youngs", "REGION"), file,
                                  "local_materials.youngs");
  s.strength_factor = region_values(t, "strength", scene_parameter("local_materials.strength", "REGION"), file,
                                    "local_materials.strength");
  if (t.get("map_file")) {
    std::filesystem::path map = get_string(t, "map_file", file, "local_materials.map_file");
    if (map.is_relative()) map = path.parent_path() / map;
    if (!std::filesystem::is_regular_file(map))
      throw InputError(file, "local_materials.map_file", "no such file: " + map.string());
    read_local_material_maps(map, s);
  }
  if (t.get("map_scale")) {
    if (!s.maps)
      throw InputError(file, "local_materials.map_scale", "scales the per-vertex maps: give map_file too");
    s.map_scale = param_at(t, scene_parameter("local_materials", "map_scale"), s.map_scale, file,
                           "local_materials.map_scale");
  }
  if ((!s.strength_factor.empty() || (s.maps && !s.maps->strength.empty())) && !listed(effects, "muscles"))
    throw InputError(file, "local_materials.strength",
                     "muscle-strength multipliers act on the tets of the effect 'muscles': list it too");
}

}  // namespace

void read_local_material_maps(const std::filesystem::path& path, LocalMaterialSettings& s) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(file, "", "cannot open the per-vertex map file");
  std::string line;
  if (!std::getline(in, line)) throw InputError(file, "line 1", "empty file (expected a header: youngs_factor,strength_factor)");
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) {
      c.erase(0, c.find_first_not_of(" \t\r"));
      c.erase(c.find_last_not_of(" \t\r") + 1);
      cells.push_back(c);
    }
    return cells;
  };
  const std::vector<std::string> header = split(line);
  auto maps = std::make_shared<LocalMaterialSettings::VertexMaps>();
  std::vector<std::vector<double>*> column;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string field = "line 1 column " + std::to_string(c + 1);
    std::vector<double>* target = header[c] == "youngs_factor"     ? &maps->youngs
                                  : header[c] == "strength_factor" ? &maps->strength
                                                                   : nullptr;
    if (!target) throw InputError(file, field, "unknown column '" + header[c] + "' (expected youngs_factor, strength_factor)");
    if (std::find(column.begin(), column.end(), target) != column.end())
      throw InputError(file, field, "column '" + header[c] + "' given twice");
    column.push_back(target);
  }
  for (int row = 2; std::getline(in, line); ++row) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines
    const std::vector<std::string> cells = split(line);
    if (cells.size() != column.size())
      throw InputError(file, "line " + std::to_string(row),
                       "expected " + std::to_string(column.size()) + " cells, got " + std::to_string(cells.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || *end != '\0' || !std::isfinite(v))
        throw InputError(file, "line " + std::to_string(row) + " column " + std::to_string(c + 1),
                         "expected a finite number, got '" + cells[c] + "'");
      column[c]->push_back(v);
    }
  }
  if (column.empty() || column[0]->empty()) throw InputError(file, "line 2", "no rows (expected one per skin vertex)");
  s.maps = maps;
  s.map_file = file;
}

void check_local_material_maps(const LocalMaterialSettings& s, int skin_vertices) {
  if (!s.maps) return;
  const Param& range = scene_parameter("local_materials.youngs", "REGION");
  for (const auto& [column, map] : {std::pair<const char*, const std::vector<double>*>{"youngs_factor", &s.maps->youngs},
                                    {"strength_factor", &s.maps->strength}}) {
    if (map->empty()) continue;
    if (static_cast<int>(map->size()) != skin_vertices)
      throw InputError(s.map_file, column, "expected " + std::to_string(skin_vertices) +
                                               " rows (one per skin vertex of the head), got " + std::to_string(map->size()));
    for (std::size_t v = 0; v < map->size(); ++v)
      range.check((*map)[v], s.map_file, std::string(column) + " of skin vertex " + std::to_string(v));
  }
}

Json effect_settings_json(const HeadMaterials& m, const std::vector<std::string>& effects) {
  const HeadMaterials d;
  Json j = Json::object();
  if (listed(effects, "gravity") && m.gravity.acceleration != d.gravity.acceleration)
    j["gravity"] = {{"acceleration_mm_s2", m.gravity.acceleration}};
  if (listed(effects, "paralysis") && (m.paralysis.side != d.paralysis.side || !m.paralysis.muscles.empty()))
    j["paralysis"] = {{"side", m.paralysis.side}, {"muscles", m.paralysis.muscles}, {"level", m.paralysis.level}};
  const WeightChangeSettings& w = m.weight_change;
  if (listed(effects, "weight-change") && (w.fat_volume_factor != 1.0 || !w.region_factor.empty()))
    j["weight_change"] = {{"fat_volume_factor", w.fat_volume_factor}, {"regions", w.region_factor}};
  const LocalMaterialSettings& l = m.local_materials;
  if (listed(effects, "local-materials") &&
      (!l.youngs_factor.empty() || !l.strength_factor.empty() || l.maps)) {
    Json lj = {{"youngs", l.youngs_factor}, {"strength", l.strength_factor}};
    auto map_hash = [](const std::vector<double>& v) {  // FNV-1a 64 over the values' bytes
      Fnv1a64 f;
      f.bytes(v.data(), v.size() * sizeof(double));
      return f.hex();
    };
    if (l.maps)
      lj["maps"] = {{"file", std::filesystem::path(l.map_file).filename().string()},
                    {"rows", std::max(l.maps->youngs.size(), l.maps->strength.size())},
                    {"youngs_hash", map_hash(l.maps->youngs)},
                    {"strength_hash", map_hash(l.maps->strength)}};
    if (l.map_scale != 1.0) lj["map_scale"] = l.map_scale;  // only where set, so earlier hashes stay
    j["local_materials"] = lj;
  }
  const InertiaSettings& in = m.inertia, din = d.inertia;
  if (listed(effects, "inertia") && (in.scheme != din.scheme || in.damping != din.damping ||
                                     in.substeps != din.substeps || in.frame_interval != din.frame_interval ||
                                     in.stiffness_damping != din.stiffness_damping)) {
    j["inertia"] = {{"scheme", in.scheme}, {"damping", in.damping}, {"substeps", in.substeps},
                    {"frame_interval", in.frame_interval}};
    // Only where set, so the hashes of earlier specs stay as they were.
    if (in.stiffness_damping != din.stiffness_damping) j["inertia"]["stiffness_damping"] = in.stiffness_damping;
  }
  if (listed(effects, "contact") && (m.contact.dhat_mm != d.contact.dhat_mm || m.contact.stiffness != d.contact.stiffness ||
                                     m.contact.teeth != d.contact.teeth || m.contact.eyelids != d.contact.eyelids)) {
    j["contact"] = {{"dhat_mm", m.contact.dhat_mm}, {"stiffness", m.contact.stiffness}};
    if (m.contact.teeth) j["contact"]["teeth"] = true;  // only where set, so earlier hashes stay
    if (m.contact.eyelids) j["contact"]["eyelids"] = true;
  }
  return j;
}

void copy_effect_settings(const HeadMaterials& from, HeadMaterials& to) {
  to.gravity = from.gravity;
  to.paralysis = from.paralysis;
  to.weight_change = from.weight_change;
  to.local_materials = from.local_materials;
  to.inertia = from.inertia;
  to.contact = from.contact;
}

void parse_effect_tables(const toml::table& t, const std::vector<std::string>& effects,
                         const std::filesystem::path& path, HeadMaterials& m) {
  const std::string file = path.string();
  if (const toml::table* g = effect_table(t, "gravity", "gravity", effects, file)) parse_gravity(*g, file, m.gravity);
  if (const toml::table* p = effect_table(t, "paralysis", "paralysis", effects, file))
    parse_paralysis(*p, file, m.paralysis);
  if (const toml::table* w = effect_table(t, "weight_change", "weight-change", effects, file))
    parse_weight_change(*w, file, m.weight_change);
  if (const toml::table* l = effect_table(t, "local_materials", "local-materials", effects, file))
    parse_local_materials(*l, effects, path, m.local_materials);
  if (const toml::table* i = effect_table(t, "inertia", "inertia", effects, file)) parse_inertia(*i, file, m.inertia);
  if (const toml::table* c = effect_table(t, "contact", "contact", effects, file)) parse_contact(*c, file, m.contact);
}

}  // namespace softdeca::fem
