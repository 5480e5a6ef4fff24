// The declared scene keys (one line each) and the range checks every parser shares.
#include "fem/parameters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"
#include "fem/material.hpp"
#include "fem/sample_api.hpp"
#include "fem/scene.hpp"
#include "fem/skull_constraints.hpp"
#include "fem/time_integration.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::fem {

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  if (v == std::round(v) && std::fabs(v) < 1e15) {  // integers without an exponent: 1000, not 1e+03
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int digits = 1; digits <= 17; ++digits) {  // shortest text that reads back exactly
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string Param::full_key() const { return table.empty() ? key : table + "." + key; }

bool Param::contains(double v, double hi_value) const {
  if (type == ParamType::kFlag) return v == 0.0 || v == 1.0;
  if (!std::isfinite(v)) return false;
  if (type == ParamType::kInteger && v != std::round(v)) return false;
  const double top = hi_key.empty() ? hi : hi_value;
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open && hi_key.empty() ? v < top : v <= top;
  return above_lo && below_hi;
}

std::string Param::range_text() const {
  if (type == ParamType::kFlag) return "true or false";
  if (type == ParamType::kName) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return "one of: " + list;
  }
  if (type == ParamType::kInteger && std::isfinite(lo) && std::isfinite(hi))  // closed integer range
    return key + " in " + format_number(lo) + ".." + format_number(hi);
  const std::string lo_op = lo_open ? " < " : " <= ";
  const std::string hi_op = hi_open && hi_key.empty() ? " < " : " <= ";
  const std::string suffix = unit.empty() ? "" : " " + unit;
  const std::string top = hi_key.empty() ? format_number(hi) : hi_key;
  const bool has_lo = std::isfinite(lo), has_hi = !hi_key.empty() || std::isfinite(hi);
  std::string text;
  if (has_lo && has_hi) text = format_number(lo) + lo_op + key + hi_op + top;
  else if (has_lo) text = key + (lo_open ? " > " : " >= ") + format_number(lo);
  else if (has_hi) text = key + hi_op + top;
  else text = "a finite " + key;
  return text + suffix;
}

std::string Param::default_text() const {
  if (!derived_default.empty()) return derived_default;
  if (type == ParamType::kName) return default_name;
  if (type == ParamType::kFlag) return default_value != 0.0 ? "true" : "false";
  return format_number(default_value);
}

double Param::check(double v, const std::string& file, const std::string& field) const {
  return check(v, hi, file, field);
}

double Param::check(double v, double hi_value, const std::string& file, const std::string& field) const {
  if (!contains(v, hi_value)) {
    std::string got = "got " + format_number(v);
    if (!hi_key.empty()) got += " (" + hi_key + " = " + format_number(hi_value) + ")";
    throw InputError(file, field, got + ", expected " + range_text());
  }
  return v;
}

const std::string& Param::check_name(const std::string& name, const std::string& file,
                                     const std::string& field) const {
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw InputError(file, field, "got '" + name + "', expected " + range_text());
  return name;
}

Param Param::renamed(const std::string& new_table, double new_default, const std::string& new_used_in) const {
  Param p = *this;
  p.table = new_table;
  p.default_value = new_default;
  p.used_in = new_used_in;
  return p;
}

Json Param::to_json() const {
  const char* types[] = {"real", "integer", "flag", "name"};
  return {{"key", full_key()}, {"type", types[static_cast<int>(type)]}, {"unit", unit},
          {"default", default_text()}, {"range", range_text()}, {"used_in", used_in}, {"help", help}};
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

Param real_param(const std::string& table, const std::string& key, const std::string& unit, double def, double lo,
                 bool lo_open, double hi, bool hi_open, const std::string& used_in, const std::string& help) {
  Param p;
  p.table = table, p.key = key, p.unit = unit, p.default_value = def;
  p.lo = lo, p.lo_open = lo_open, p.hi = hi, p.hi_open = hi_open;
  p.used_in = used_in, p.help = help;
  return p;
}

Param integer_param(const std::string& table, const std::string& key, int def, int lo, int hi,
                    const std::string& used_in, const std::string& help) {
  Param p = real_param(table, key, "", def, lo, false, hi, false, used_in, help);
  p.type = ParamType::kInteger;
  return p;
}

namespace {
Param flag(const char* table, const char* key, bool def, const char* used_in, const char* help) {
  Param p = real_param(table, key, "", def ? 1.0 : 0.0, 0, false, 1, false, used_in, help);
  p.type = ParamType::kFlag;
  return p;
}
Param name(const char* table, const char* key, const std::string& def, std::vector<std::string> names,
           const char* used_in, const char* help) {
  Param p = real_param(table, key, "", 0, -kInf, true, kInf, true, used_in, help);
  p.type = ParamType::kName;
  p.default_name = def;
  p.names = std::move(names);
  return p;
}
const auto& real = real_param;
const auto& integer = integer_param;
}  // namespace

const std::vector<Param>& scene_parameters() {
  static const std::vector<Param> table = [] {
    const MaterialParams m;
    const HeadMaterials h;
    const SolveControls s;
    const lhm::TemplateOptions t;
    const SkullConstraintOptions k;
    const char* all = "mesh, head, sweep";
    // MATERIAL = [material] and [materials.REGION] (mesh scenes), [materials.fat] and
    // [materials.muscle] (head scenes, sweep specs).
    std::vector<Param> p = {
        name("MATERIAL", "model", m.model, material_names(), all, "registered hyperelastic material"),
        real("MATERIAL", "youngs_kpa", "kPa", m.youngs_kpa, 0, true, kInf, true, all, "Young's modulus E"),
        real("MATERIAL", "poisson", "", m.poisson, -1, true, 0.5, true, all,
             "Poisson's ratio nu (0.5 would be incompressible: lambda infinite)"),
        real("MATERIAL", "density", "kg/m^3", m.density, 0, true, kInf, true, all, "mass density (gravity)"),
        real("materials", "muscle_strength", "", h.muscle_strength, 0, true, 100, false, "head, sweep",
             "k_m: scales the muscle activation stiffness"),
        real("materials", "fat_targeting", "", h.fat_targeting, 0, false, 1, false, "head, sweep",
             "share of the blendshape's volume change the fat targets (0 passive, 1 volumetric blendshape)"),
        flag("materials", "isochoric_muscle", h.isochoric_muscle, "head, sweep",
             "muscle-layer targets keep volume (det A = 1, as isochoric_projection drops tr(L))"),
        flag("materials", "isochoric_fat", h.isochoric_fat, "head, sweep",
             "fat targets keep volume (det A = 1, as isochoric_projection drops tr(L))"),
        name("materials", "isochoric_projection", h.isochoric_projection, {"deviatoric", "thickness"}, "head",
             "how isochoric targets drop the volume change tr(L): a third in every direction, or all "
             "through the layers' thickness"),
        real("solver", "initial_step", "", s.initial_step, 0, true, 1, false, all,
             "first pseudo-time step of the load continuation (default 1 in mesh scenes: mesh_scene_controls())"),
        real("solver", "min_step", "", s.min_step, 0, true, 1, false, all,
             "smallest step before the solve is recorded as failed"),
        real("solver", "rtol", "", s.rtol, 0, true, 1, true, all,
             "Newton relative tolerance (default " + format_number(s.rtol) + " in mesh scenes, " +
                 format_number(kHeadFrameRtol) + " in head scenes and sweeps: head_frame_controls())"),
        real("solver", "atol", "", s.atol, 0, false, kInf, true, all,
             "absolute residual tolerance (its scale: SolveControls in fem/sample_api.hpp)"),
        integer("solver", "max_newton", s.max_newton, 1, 1000, all, "Newton iterations per load step"),
        flag("solver", "project_psd", MeshScene{}.project_psd, "mesh, head",
             "project every element Hessian to positive semi-definite"),
        integer("head", "level", t.level, 1, 6, "head", "icosphere level of the wraps (4: 2562 vertices)"),
        integer("head", "layers", t.layers, 1, 8, "head", "radial tet layers per tissue layer"),
        real("head", "skin_edge_mm", "mm", t.skin_edge_mm, 0.5, false, 20, false, "head",
             "target edge length of the detailed skin"),
        flag("head", "skin_detail", true, "head",
             "output skin = FEM skin + the rig's motion the tets cannot carry (D(w) - B sum_i w_i u_i)"),
        flag("head", "linear_fat_volume", false, "head",
             "report the linear rig's fat volume per frame (linear_fat_volume_change_percent: a harmonic extension, one Cholesky per 16 frames)"),
        flag("head", "mouth_cut", false, "head",
             "cut the tet layers along the lip line: upper and lower lip in different tets (lhm/mouth_cut.hpp)"),
        name("head", "start", solve_start_name(s.start), {"shapes", "previous", "rest"}, "head",
             "start of each frame's solve: shapes (X + sum_i w_i u_i), previous (last frame), rest (continuation)"),
        name("skull", "seam_metric", seam_metric_name(k.seam_metric), {"wrap_edges", "euclidean"}, "head",
             "distance to the cranium/mandible seam: rings along the skull wrap, or straight distance / edge length"),
        real("skull", "seam_band", "", k.seam_band, 0, false, 20, false, "head",
             "half width of the cranium/mandible seam blend (skull-wrap edges, as seam_metric counts them; at least seam_width mm; both 0: hard seam)"),
        real("skull", "seam_width", "mm", k.seam_width, 0, false, 200, false, "head",
             "the seam blend's half width is at least this many mm: max(seam_band, seam_width / mean wrap edge) edges (0 off)"),
        real("skull", "max_bone_distance", "mm", k.max_bone_distance, 0, false, kInf, true, "head",
             "wrap nodes farther from every skull vertex are freed (0 off)"),
        real("skull", "lip_release", "mm", kDefaultLipRelease, 0, false, 100, false, "head",
             "wrap nodes closer to the lip line (mouth corners through the stomion) are freed (0 off; unset with effect contact: 0)"),
        // [sequence] of head scenes (fem/sequence.hpp).
        real("sequence", "fps", "1/s", 30, 0, true, 1000, false, "head",
             "frames per second (a take: default measured from its timecodes)"),
        integer("sequence", "start", 0, 0, 10000000, "head", "first data row of the take used"),
        integer("sequence", "frames", 0, 0, 1000000, "head", "at most this many frames of the take (0: all)"),
        integer("sequence", "stride", 1, 1, 10000, "head", "every stride-th row of the take"),
        // Optional head effects (src/fem/effects/; docs/fem-head.md, "Effects").
        real("gravity", "g", "g", 1.0, 0, false, 20, false, "head",
             "magnitude of gravity along gravity.direction, in units of 9.81 m/s^2 (reference: 1 g along -Y)"),
        name("paralysis", "side", h.paralysis.side, {"none", "left", "right", "both"}, "head",
             "paralysed side (left = subject's left, +X)"),
        real("paralysis", "level", "", h.paralysis.level, 0, false, 1, false, "head",
             "share of the activation removed from the paralysed tets (1 = none left)"),
        real("weight_change", "fat_volume_factor", "", h.weight_change.fat_volume_factor, 0.7, false, 1.5, false,
             "head", "rest volume factor of every fat tet"),
        real("weight_change.regions", "REGION", "", 1.0, 0.7, false, 1.5, false, "head",
             "rest volume factor of the fat tets of a face region (multiplies fat_volume_factor)"),
        real("local_materials.youngs", "REGION", "", 1.0, 0.01, false, 100, false, "head",
             "multiplier of E in a face region (also each per-vertex map value)"),
        real("local_materials.strength", "REGION", "", 1.0, 0.01, false, 100, false, "head",
             "multiplier of the muscle strength k_m in a face region (also each per-vertex map value)"),
        real("local_materials", "map_scale", "", 1.0, 0, false, 2, false, "head, sweep",
             "exponent s of the per-vertex maps: a map value m enters as m^s (0 no map, 1 the map)"),
        name("inertia", "scheme", h.inertia.scheme, time_scheme_names(), "head",
             "time integrator of a [sequence]: euler (implicit, order 1), bdf2, newmark (order 2)"),
        real("inertia", "damping", "1/s", h.inertia.damping, 0, false, 1e6, false, "head",
             "mass-proportional Rayleigh damping alpha (force -alpha m v per node)"),
        real("inertia", "stiffness_damping", "s", h.inertia.stiffness_damping, 0, false, 10, false, "head",
             "stiffness-proportional Rayleigh damping beta (force -beta K_0 v, K_0 the stiffness at rest)"),
        integer("inertia", "substeps", h.inertia.substeps, 1, 1000, "head",
                "time steps per frame (h = frame interval / substeps; weights linear in between)"),
        real("contact", "dhat_mm", "mm", h.contact.dhat_mm, 0, true, 5, false, "head",
             "barrier distance: skin pairs of the lips closer than it repel (effect contact)"),
        real("contact", "stiffness", "N mm", h.contact.stiffness, 0, true, 1e3, false, "head",
             "barrier stiffness kappa of b(s) = -kappa (s - dhat^2)^2 ln(s / dhat^2), s the squared distance (mm^2)"),
        flag("contact", "teeth", h.contact.teeth, "head",
             "the lips against the teeth too: upper teeth at rest, lower teeth with the jaw (effect contact)"),
        flag("contact", "eyelids", h.contact.eyelids, "head",
             "the eyelids too: upper against lower lid and each lid against itself, per eye (effect contact)"),
        real("inertia", "frame_interval", "s", h.inertia.frame_interval, 0, true, 10, false, "head",
             "seconds between frames (absent: the sequence's frame times)"),
    };
    for (Param& q : p)
      if (q.full_key() == "solver.min_step") q.hi_key = "initial_step";
      else if (q.full_key() == "solver.rtol")
        q.derived_default = format_number(s.rtol) + " (mesh), " + format_number(kHeadFrameRtol) + " (head, sweep)";
      else if (q.full_key() == "solver.initial_step")
        q.derived_default = format_number(mesh_scene_controls().initial_step) + " (mesh), " +
                            format_number(s.initial_step) + " (head, sweep)";
      else if (q.full_key() == "inertia.frame_interval") q.derived_default = "the sequence's frame times";
    return p;
  }();
  return table;
}

SolveControls head_frame_controls() {
  SolveControls c;
  c.rtol = kHeadFrameRtol;
  return c;
}

const Param& scene_parameter(const std::string& table, const std::string& key) {
  for (const Param& p : scene_parameters())
    if (p.table == table && p.key == key) return p;
  throw std::logic_error("scene_parameter: " + table + "." + key + " is not declared in fem/parameters.cpp");
}

std::string parameter_table_text(const std::vector<Param>& params) {
  const char* heads[] = {"key", "unit", "default", "range", "used in", "help"};
  std::vector<std::array<std::string, 6>> rows;
  rows.push_back({heads[0], heads[1], heads[2], heads[3], heads[4], heads[5]});
  for (const Param& p : params)
    rows.push_back({p.full_key(), p.unit.empty() ? "-" : p.unit, p.default_text(), p.range_text(), p.used_in, p.help});
  std::array<std::size_t, 6> width{};
  for (const auto& r : rows)
    for (int c = 0; c < 6; ++c) width[c] = std::max(width[c], r[c].size());
  std::ostringstream out;
  for (const auto& r : rows) {
    for (int c = 0; c < 6; ++c) {
      out << r[c];
      if (c < 5) out << std::string(width[c] - r[c].size() + 2, ' ');
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace softdeca::fem
