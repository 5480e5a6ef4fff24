// Strict TOML parsing of sweep specs, their canonical form and hash, and sample expansion.
#include "sweep/spec.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"
#include "core/toml_error.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/effects/settings.hpp"
#include "fem/sequence.hpp"
#include "fem/units.hpp"
#include "lhm/live_link.hpp"
#include "lhm/pipeline.hpp"
#include "sweep/hash.hpp"
#include "sweep/sampling.hpp"

namespace fs = std::filesystem;

namespace softdeca::sweep {
namespace {

std::string read_bytes(const fs::path& path, const std::string& from, const std::string& key) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(from, key, "cannot open '" + path.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Parsing context: the file name for messages and the folder relative paths start from.
struct Ctx {
  std::string file;
  fs::path dir;
  [[noreturn]] void fail(const std::string& key, const std::string& expected) const {
    throw InputError(file, key, expected);
  }
};

std::string join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

/// Unknown keys are errors (a typo must not silently fall back to a default).
void check_keys(const Ctx& c, const toml::table& t, const std::string& prefix,
                const std::set<std::string>& allowed) {
  for (auto&& [k, v] : t) {
    (void)v;
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      c.fail(join(prefix, key), "unknown key (expected one of: " + list + ")");
    }
  }
}

const toml::table* get_table(const Ctx& c, const toml::table& t, const std::string& prefix,
                             const std::string& key, bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) c.fail(join(prefix, key), "missing (expected a table)");
    return nullptr;
  }
  if (!n->is_table()) c.fail(join(prefix, key), "expected a table");
  return n->as_table();
}

double number(const Ctx& c, const toml::node& n, const std::string& key) {
  if (auto v = n.value<double>(); v && (n.is_floating_point() || n.is_integer())) {
    if (!std::isfinite(*v)) c.fail(key, "expected a finite number");
    return *v;
  }
  c.fail(key, "expected a number");
}

double get_number(const Ctx& c, const toml::table& t, const std::string& prefix,
                  const std::string& key, double fallback) {
  const toml::node* n = t.get(key);
  return n ? number(c, *n, join(prefix, key)) : fallback;
}

long long get_int(const Ctx& c, const toml::table& t, const std::string& prefix,
                  const std::string& key, long long fallback, long long lo, long long hi) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  if (!n->is_integer()) c.fail(join(prefix, key), "expected an integer");
  long long v = *n->value<long long>();
  if (v < lo || v > hi)
    c.fail(join(prefix, key), "out of range (expected " + std::to_string(lo) + " .. " +
                                  std::to_string(hi) + ", got " + std::to_string(v) + ")");
  return v;
}

std::string get_string(const Ctx& c, const toml::table& t, const std::string& prefix,
                       const std::string& key, const std::string& fallback) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  if (!n->is_string()) c.fail(join(prefix, key), "expected a string");
  return *n->value<std::string>();
}

bool get_bool(const Ctx& c, const toml::table& t, const std::string& prefix,
              const std::string& key, bool fallback) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  if (!n->is_boolean()) c.fail(join(prefix, key), "expected true or false");
  return *n->value<bool>();
}

std::vector<std::string> get_strings(const Ctx& c, const toml::table& t, const std::string& prefix,
                                     const std::string& key) {
  std::vector<std::string> out;
  const toml::node* n = t.get(key);
  if (!n) return out;
  if (!n->is_array()) c.fail(join(prefix, key), "expected an array of strings");
  for (const auto& e : *n->as_array()) {
    if (!e.is_string()) c.fail(join(prefix, key), "expected an array of strings");
    out.push_back(*e.value<std::string>());
  }
  return out;
}

int shape_index(const Ctx& c, const std::string& key, const std::string& name) {
  const int i = lhm::arkit_index(name);
  if (i < 0) c.fail(key, "unknown ARKit blendshape '" + name + "' (expected e.g. jawOpen, eyeBlinkLeft)");
  return i;
}

// ---- identities ----

void parse_identities(const Ctx& c, const toml::table& root, SweepSpec& spec) {
  const std::string p = "identities";
  const toml::table* t = get_table(c, root, "", p, true);
  check_keys(c, *t, p, {"template", "procedural", "files", "models"});
  if (get_bool(c, *t, p, "template", false)) {
    IdentitySpec id;
    id.kind = IdentitySpec::Kind::kTemplate;
    id.name = "template";
    id.key = Hasher().str("template").value();
    spec.identities.push_back(id);
  }
  if (const toml::table* proc = get_table(c, *t, p, "procedural", false)) {
    const std::string pp = join(p, "procedural");
    check_keys(c, *proc, pp, {"count", "seed"});
    if (!proc->get("count")) c.fail(join(pp, "count"), "missing (expected an integer >= 1)");
    const int count = static_cast<int>(get_int(c, *proc, pp, "count", 1, 1, 100000));
    const auto seed = static_cast<std::uint64_t>(get_int(c, *proc, pp, "seed", 1, 0, INT64_MAX));
    for (int i = 0; i < count; ++i) {
      IdentitySpec id;
      id.kind = IdentitySpec::Kind::kProcedural;
      id.seed = seed;
      id.count = count;
      id.index = i;
      id.name = "proc-" + std::to_string(seed) + "-" + std::to_string(i);
      id.key = Hasher().str("procedural").u64(seed).u64(count).u64(i).value();
      spec.identities.push_back(id);
    }
  }
  for (const auto& f : get_strings(c, *t, p, "files")) {
    IdentitySpec id;
    id.kind = IdentitySpec::Kind::kFile;
    id.file = fs::path(f).is_absolute() ? fs::path(f) : c.dir / f;
    id.name = id.file.stem().string();
    id.key = Hasher().str("file").str(read_bytes(id.file, c.file, "identities.files")).value();
    spec.identities.push_back(id);
  }
  // Model folders (softdeca template/fit/import): their own tets and rig, possibly in the rig's
  // own topology, so they cannot share a results file (one skin topology) with the template's
  // identities; whether several folders share one topology is checked when the layout is made.
  const auto models = get_strings(c, *t, p, "models");
  if (!models.empty() && !spec.identities.empty())
    c.fail(join(p, "models"), "model folders cannot be mixed with template, procedural or files identities "
                              "(a results file holds one skin topology; run them as separate sweeps)");
  for (const auto& f : models) {
    IdentitySpec id;
    id.kind = IdentitySpec::Kind::kModel;
    id.file = fs::path(f).is_absolute() ? fs::path(f) : c.dir / f;
    if (!fs::is_regular_file(id.file / "model.h5"))
      c.fail(join(p, "models"), "'" + id.file.string() + "' is not a model folder (expected a folder with model.h5 "
                                "from softdeca template, fit or import)");
    id.name = fs::path(id.file).lexically_normal().filename().string();
    if (id.name.empty()) id.name = fs::path(id.file).lexically_normal().parent_path().filename().string();
    id.key = Hasher().str("model").str(read_bytes(id.file / "model.h5", c.file, "identities.models")).value();
    spec.identities.push_back(id);
  }
  if (spec.identities.empty())
    c.fail(p, "no identities (expected template = true, procedural = {count, seed}, files or models)");
}

// ---- expressions ----

std::string weight_label(double w) {
  std::ostringstream ss;
  ss << w;
  return ss.str();
}

void parse_expression_set(const Ctx& c, const toml::table& t, const std::string& p,
                          std::vector<ExpressionSpec>& out) {
  const std::string kind = get_string(c, t, p, "kind", "");
  if (kind == "neutral") {
    check_keys(c, t, p, {"kind"});
    out.push_back({"neutral", {}});
  } else if (kind == "single") {
    check_keys(c, t, p, {"kind", "shapes", "weights"});
    std::vector<int> shapes;
    const toml::node* sn = t.get("shapes");
    if (sn && sn->is_string() && *sn->value<std::string>() == "all") {
      for (int i = 0; i < 52; ++i) shapes.push_back(i);
    } else {
      for (const auto& s : get_strings(c, t, p, "shapes")) shapes.push_back(shape_index(c, join(p, "shapes"), s));
    }
    if (shapes.empty()) c.fail(join(p, "shapes"), "empty (expected ARKit names or \"all\")");
    std::vector<double> weights;
    if (const toml::node* wn = t.get("weights")) {
      if (!wn->is_array()) c.fail(join(p, "weights"), "expected an array of numbers in (0, 1]");
      for (const auto& e : *wn->as_array()) weights.push_back(number(c, e, join(p, "weights")));
    } else {
      weights = {1.0};
    }
    if (weights.empty()) c.fail(join(p, "weights"), "empty (expected numbers in (0, 1])");
    for (double w : weights)
      if (!(w > 0 && w <= 1)) c.fail(join(p, "weights"), "expected numbers in (0, 1], got " + weight_label(w));
    for (int s : shapes)
      for (double w : weights) {
        ExpressionSpec e;
        e.name = lhm::arkit_names()[s] + "@" + weight_label(w);
        e.weights[s] = w;
        out.push_back(e);
      }
  } else if (kind == "random") {
    check_keys(c, t, p, {"kind", "count", "seed", "active", "min_weight", "max_weight", "shapes"});
    if (!t.get("count")) c.fail(join(p, "count"), "missing (expected an integer >= 1)");
    const int count = static_cast<int>(get_int(c, t, p, "count", 1, 1, 1000000));
    const auto seed = static_cast<std::uint64_t>(get_int(c, t, p, "seed", 1, 0, INT64_MAX));
    std::vector<int> pool;
    for (const auto& s : get_strings(c, t, p, "shapes")) pool.push_back(shape_index(c, join(p, "shapes"), s));
    if (pool.empty())
      for (int i = 0; i < 52; ++i) pool.push_back(i);
    const int active = static_cast<int>(get_int(c, t, p, "active", 3, 1, 52));
    if (active > static_cast<int>(pool.size()))
      c.fail(join(p, "active"), "more active shapes than shapes to choose from (expected <= " +
                                    std::to_string(pool.size()) + ")");
    const double wmin = get_number(c, t, p, "min_weight", 0.2);
    const double wmax = get_number(c, t, p, "max_weight", 1.0);
    if (!(wmin >= 0 && wmax <= 1 && wmin <= wmax))
      c.fail(join(p, "min_weight"), "expected 0 <= min_weight <= max_weight <= 1");
    Stream rng(splitmix64(seed ^ 0x5eed0e5ull));
    for (int k = 0; k < count; ++k) {
      ExpressionSpec e;
      e.name = "random-" + std::to_string(seed) + "-" + std::to_string(k);
      std::vector<int> left = pool;
      for (int a = 0; a < active; ++a) {
        const auto j = rng.below(left.size());
        e.weights[left[j]] = wmin + (wmax - wmin) * rng.uniform();
        left.erase(left.begin() + static_cast<std::ptrdiff_t>(j));
      }
      out.push_back(e);
    }
  } else if (kind == "frame") {
    check_keys(c, t, p, {"kind", "name", "weights"});
    const std::string w = get_string(c, t, p, "weights", "");
    ExpressionSpec e;
    e.name = get_string(c, t, p, "name", w.empty() ? "neutral" : w);
    e.weights = lhm::parse_weights(w, c.file + ": " + join(p, "weights"));
    out.push_back(e);
  } else if (kind == "csv") {
    check_keys(c, t, p, {"kind", "file", "stride", "max_frames", "missing_shapes"});
    const std::string f = get_string(c, t, p, "file", "");
    if (f.empty()) c.fail(join(p, "file"), "missing (expected a Live Link Face CSV path)");
    const int stride = static_cast<int>(get_int(c, t, p, "stride", 1, 1, 1000000));
    const int max_frames = static_cast<int>(get_int(c, t, p, "max_frames", 0, 0, 100000000));
    // A take without a column for some shape is bad input unless the spec says to hold them at 0.
    const std::string missing = get_string(c, t, p, "missing_shapes", "error");
    if (missing != "error" && missing != "zero")
      c.fail(join(p, "missing_shapes"), "got '" + missing + "' (expected \"error\" or \"zero\")");
    const fs::path path = fs::path(f).is_absolute() ? fs::path(f) : c.dir / f;
    auto frames = read_live_link_csv(path, stride, max_frames, missing == "error");
    if (frames.empty()) c.fail(join(p, "file"), "no frames in '" + path.string() + "'");
    out.insert(out.end(), frames.begin(), frames.end());
  } else {
    c.fail(join(p, "kind"), "expected one of neutral, single, random, frame, csv (got '" + kind + "')");
  }
}

void parse_expressions(const Ctx& c, const toml::table& root, SweepSpec& spec) {
  const toml::node* n = root.get("expressions");
  if (!n && !spec.sequences.empty()) return;  // a sweep of sequences only
  if (!n) c.fail("expressions", "missing (expected [[expressions]] or [[sequences]] tables)");
  if (!n->is_array_of_tables()) c.fail("expressions", "expected [[expressions]] tables");
  int i = 0;
  for (const auto& e : *n->as_array())
    parse_expression_set(c, *e.as_table(), "expressions[" + std::to_string(i++) + "]", spec.expressions);
  if (spec.expressions.empty()) c.fail("expressions", "empty (expected at least one set)");
}

// ---- sequences ----

/// Seconds between the frames of `q` for the effect "inertia": [inertia] frame_interval, or the
/// frames' spacing, which must then be uniform.
double sequence_frame_interval(const Ctx& c, const SequenceSpec& q, double frame_interval, const std::string& p) {
  if (frame_interval > 0) return frame_interval;
  const std::vector<double>& t = q.times;
  const double interval = t.size() > 1 ? t[1] - t[0] : 1.0 / q.fps;
  for (std::size_t i = 2; i < t.size(); ++i)
    if (std::abs(t[i] - t[i - 1] - interval) > 1e-9 * std::max(1.0, t[i]))
      c.fail(p, "effect 'inertia' needs uniformly spaced frames (frame " + std::to_string(i) + " is " +
                    fem::format_number(t[i] - t[i - 1]) + " s after the last, expected " + fem::format_number(interval) +
                    " s; or set [inertia] frame_interval)");
  if (!(interval > 0)) c.fail(p, "frame interval " + fem::format_number(interval) + " s (expected > 0)");
  return interval;
}

/// [[sequences]]: each table a head scene's [sequence] (fem/sequence.hpp: a Live Link Face take
/// with start/frames/stride, or keys at fps) plus an optional name.
void parse_sequences(const Ctx& c, const toml::table& root, SweepSpec& spec) {
  const toml::node* n = root.get("sequences");
  const bool inertia = std::find(spec.effects.begin(), spec.effects.end(), "inertia") != spec.effects.end();
  if (!n) {
    if (inertia)
      c.fail("effects", "'inertia' integrates the frames of a sequence in time: give [[sequences]] tables "
                        "(a Live Link Face take or keys; docs/sweeps.md)");
    return;
  }
  if (!n->is_array_of_tables() || n->as_array()->empty()) c.fail("sequences", "expected [[sequences]] tables");
  std::set<std::string> names;
  int i = 0;
  for (const auto& e : *n->as_array()) {
    const std::string p = "sequences[" + std::to_string(i) + "]";
    toml::table t = *e.as_table();
    SequenceSpec q;
    q.name = get_string(c, t, p, "name", "");
    t.erase("name");
    const fem::SequenceFrames f = fem::parse_sequence(t, fs::path(c.file), p);
    if (const toml::node* fn = t.get("frames"); fn && fn->is_integer() && *fn->value<long long>() > 0 &&
                                                static_cast<long long>(f.weights.size()) < *fn->value<long long>())
      c.fail(join(p, "frames"), "asks for " + std::to_string(*fn->value<long long>()) + " frames but " +
                                    fs::path(f.source).filename().string() + " has " + std::to_string(f.weights.size()) +
                                    " from its start and stride (expected frames <= " + std::to_string(f.weights.size()) + ")");
    q.source = f.source == "keys" ? "keys" : fs::path(f.source).filename().string();
    if (q.name.empty()) q.name = f.source == "keys" ? "keys-" + std::to_string(i) : fs::path(f.source).stem().string();
    if (!names.insert(q.name).second) c.fail(join(p, "name"), "'" + q.name + "' names another sequence too (expected unique names)");
    q.fps = f.fps;
    q.times = f.times;
    q.weights = f.weights;
    if (inertia) {
      const fem::InertiaSettings& in = spec.effect_settings.inertia;
      q.time_step = sequence_frame_interval(c, q, in.frame_interval, p) / in.substeps;
    }
    spec.sequences.push_back(std::move(q));
    ++i;
  }
}

// ---- materials ----

/// A number as written (NaN and inf included): the declared range, not this reader, rejects them,
/// so a spec and a scene answer the same value with the same message.
double raw_number(const Ctx& c, const toml::node& n, const std::string& key) {
  if (!(n.is_floating_point() || n.is_integer())) c.fail(key, "expected a number");
  return *n.value<double>();
}

/// A material parameter: a number (fixed), [min, max] or {min, max, scale}. The fixed value and
/// both ends of a range must lie in the declared range `decl` (fem/parameters.hpp).
ParamRange parse_range(const Ctx& c, const toml::table& t, const std::string& p, const fem::Param& decl,
                       double fallback, const std::string& key_in_table = "") {
  const std::string& key = key_in_table.empty() ? decl.key : key_in_table;  // REGION: the region's name
  ParamRange r;
  r.name = join(p == "materials" ? "" : p.substr(std::string("materials.").size()), key);
  r.unit = decl.unit.empty() ? "1" : decl.unit;  // "1": dimensionless (results column unit)
  r.min = r.max = fallback;
  const std::string k = join(p, key);
  if (const toml::node* n = t.get(key)) {
    if (n->is_array()) {
      const auto& a = *n->as_array();
      if (a.size() != 2) c.fail(k, "expected [min, max] (two numbers) or a number");
      r.min = raw_number(c, a[0], k);
      r.max = raw_number(c, a[1], k);
    } else if (n->is_table()) {
      const auto& rt = *n->as_table();
      check_keys(c, rt, k, {"min", "max", "scale"});
      if (!rt.get("min") || !rt.get("max")) c.fail(k, "expected {min, max[, scale]}");
      r.min = raw_number(c, *rt.get("min"), join(k, "min"));
      r.max = raw_number(c, *rt.get("max"), join(k, "max"));
      const std::string scale = get_string(c, rt, k, "scale", "linear");
      if (scale != "linear" && scale != "log") c.fail(join(k, "scale"), "expected \"linear\" or \"log\"");
      r.log_scale = scale == "log";
    } else {
      if (!(n->is_floating_point() || n->is_integer())) c.fail(k, "expected a number or [min, max]");
      r.min = r.max = raw_number(c, *n, k);
    }
    decl.check(r.min, c.file, k);
    decl.check(r.max, c.file, k);
    if (r.min > r.max) c.fail(k, "min > max (expected [min, max] with min < max)");
    if ((n->is_array() || n->is_table()) && r.min == r.max)
      c.fail(k, "empty range (min == max; give a single number for a fixed value)");
  }
  decl.check(r.min, c.file, k);  // a default too (a bug in the declarations otherwise)
  if (r.log_scale && r.min <= 0) c.fail(k, "log scale needs min > 0");
  return r;
}

bool listed(const SweepSpec& spec, const char* effect) {
  return std::find(spec.effects.begin(), spec.effects.end(), effect) != spec.effects.end();
}

/// The node root[table][sub...][key] of the spec's fixed effect tables, or nullptr.
const toml::node* fixed_setting(const toml::table& root, const std::string& table, const std::string& sub,
                                const std::string& key) {
  const toml::table* t = root.get(table) ? root.get(table)->as_table() : nullptr;
  if (t && !sub.empty()) t = t->get(sub) ? t->get(sub)->as_table() : nullptr;
  return t ? t->get(key) : nullptr;
}

/// [materials.gravity] g, [materials.paralysis] level, [materials.weight_change]
/// fat_volume_factor and regions.REGION, [materials.local_materials] youngs.REGION,
/// strength.REGION and map_scale (the exponent of the fixed [local_materials] map_file's values):
/// effect settings sampled with the materials (a number: fixed; [min, max] or
/// {min, max, scale}: a range in the setting's declared range), one column of /samples/params
/// each, named as the scene key ("weight_change.fat_volume_factor", "local_materials.youngs.lips").
/// The effect must be listed, and the same setting must not also be fixed in the effect's table.
void parse_effect_ranges(const Ctx& c, const toml::table& root, const toml::table& t, SweepSpec& spec) {
  MaterialSpec& m = spec.materials;
  // One sampled setting: key of `from` = [materials.TABLE(.SUB)], declared as decl.
  auto add = [&](const toml::table& from, const std::string& table, const std::string& sub, const std::string& key,
                 const fem::Param& decl, EffectParam e) {
    const std::string fixed = sub.empty() ? table : join(table, sub), p = join("materials", fixed);
    if (fixed_setting(root, table, sub, key))
      c.fail(join(p, key), "also set in [" + fixed + "] " + key +
                               " (expected it in one place: fixed there or sampled here)");
    m.params.push_back(parse_range(c, from, p, decl, 1.0, key));
    m.effect_params.push_back(std::move(e));
  };
  auto table_of = [&](const std::string& table, const char* effect, const std::set<std::string>& keys) {
    const toml::table* tab = get_table(c, t, "materials", table, false);
    if (!tab) return tab;
    const std::string p = join("materials", table);
    if (!listed(spec, effect))
      c.fail(p, std::string("samples settings of the effect '") + effect + "', which is not listed in effects");
    check_keys(c, *tab, p, keys);
    return tab;
  };
  // {REGION = value or range, ...} under tab[sub]: one column per region, names checked.
  auto regions = [&](const toml::table& tab, const std::string& table, const std::string& sub, const fem::Param& decl,
                     EffectParam::Field field) {
    const toml::table* r = get_table(c, tab, join("materials", table), sub, false);
    if (!r) return;
    for (auto&& [k, v] : *r) {
      (void)v;
      const std::string region(k.str());
      fem::face_region_index(region, c.file, join(join(join("materials", table), sub), region));
      EffectParam e;
      e.field = field;
      e.region = region;
      add(*r, table, sub, region, decl, e);  // column "TABLE.SUB.REGION"
    }
  };
  if (const toml::table* g = table_of("gravity", "gravity", {"g"}); g && g->get("g")) {
    EffectParam e;
    e.field = EffectParam::Field::kGravityG;
    // The fixed [gravity] direction (its g is not given: sampled here), default -Y.
    const auto& a = spec.effect_settings.gravity.acceleration;
    const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (n > 0) e.direction = {a[0] / n, a[1] / n, a[2] / n};
    add(*g, "gravity", "", "g", fem::scene_parameter("gravity", "g"), e);
  }
  if (const toml::table* q = table_of("paralysis", "paralysis", {"level"}); q && q->get("level")) {
    if (!root.get("paralysis"))
      c.fail("materials.paralysis.level", "nothing is paralysed: give [paralysis] side = \"left\"/\"right\"/\"both\" "
                                          "or muscles = [...] (the level is sampled here)");
    EffectParam e;
    e.field = EffectParam::Field::kParalysisLevel;
    add(*q, "paralysis", "", "level", fem::scene_parameter("paralysis", "level"), e);
  }
  if (const toml::table* w = table_of("weight_change", "weight-change", {"fat_volume_factor", "regions"})) {
    if (w->get("fat_volume_factor")) {
      EffectParam e;
      e.field = EffectParam::Field::kFatVolumeFactor;
      add(*w, "weight_change", "", "fat_volume_factor", fem::scene_parameter("weight_change", "fat_volume_factor"), e);
    }
    regions(*w, "weight_change", "regions", fem::scene_parameter("weight_change.regions", "REGION"),
            EffectParam::Field::kFatRegionFactor);
  }
  if (const toml::table* l = table_of("local_materials", "local-materials", {"youngs", "strength", "map_scale"})) {
    regions(*l, "local_materials", "youngs", fem::scene_parameter("local_materials.youngs", "REGION"),
            EffectParam::Field::kYoungsRegion);
    if (l->get("strength") && !listed(spec, "muscles"))
      c.fail("materials.local_materials.strength",
             "muscle-strength multipliers act on the tets of the effect 'muscles': list it too");
    regions(*l, "local_materials", "strength", fem::scene_parameter("local_materials.strength", "REGION"),
            EffectParam::Field::kStrengthRegion);
    if (l->get("map_scale")) {  // column "local_materials.map_scale"
      if (!spec.effect_settings.local_materials.maps)
        c.fail("materials.local_materials.map_scale",
               "scales the per-vertex maps: give [local_materials] map_file (the maps every row uses)");
      EffectParam e;
      e.field = EffectParam::Field::kMapScale;
      add(*l, "local_materials", "", "map_scale", fem::scene_parameter("local_materials", "map_scale"), e);
    }
  }
}

void parse_materials(const Ctx& c, const toml::table& root, SweepSpec& spec) {
  const std::string p = "materials";
  MaterialSpec& m = spec.materials;
  const fem::HeadMaterials defaults;
  static const toml::table empty;
  const toml::table* t = get_table(c, root, "", p, false);
  if (!t) t = &empty;
  check_keys(c, *t, p, {"sampling", "count", "points", "seed", "fat", "muscle", "muscle_strength", "fat_targeting",
                        "isochoric_muscle", "isochoric_fat", "gravity", "paralysis", "weight_change",
                        "local_materials"});
  m.isochoric_muscle = get_bool(c, *t, p, "isochoric_muscle", defaults.isochoric_muscle);
  m.isochoric_fat = get_bool(c, *t, p, "isochoric_fat", defaults.isochoric_fat);
  const std::string sampling = get_string(c, *t, p, "sampling", "sobol");
  if (sampling == "sobol") m.sampling = MaterialSampling::kSobol;
  else if (sampling == "lhs") m.sampling = MaterialSampling::kLatinHypercube;
  else if (sampling == "grid") m.sampling = MaterialSampling::kGrid;
  else c.fail(join(p, "sampling"), "expected \"sobol\", \"lhs\" or \"grid\"");
  m.count = static_cast<int>(get_int(c, *t, p, "count", 1, 1, 10000000));
  m.points = static_cast<int>(get_int(c, *t, p, "points", 2, 1, 1000));
  m.seed = static_cast<std::uint64_t>(get_int(c, *t, p, "seed", 1, 0, INT64_MAX));
  if (t->get("count") && m.sampling == MaterialSampling::kGrid)
    c.fail(join(p, "count"), "not used by grid sampling (expected points = nodes per range)");
  if (t->get("points") && m.sampling != MaterialSampling::kGrid)
    c.fail(join(p, "points"), "only used by grid sampling (expected count for sobol/lhs)");
  for (const char* region : {"fat", "muscle"}) {
    const std::string rp = join(p, region);
    const fem::MaterialParams& d = std::string(region) == "fat" ? defaults.fat : defaults.muscle;
    const toml::table* rt = get_table(c, *t, p, region, false);
    if (!rt) rt = &empty;
    check_keys(c, *rt, rp, {"model", "youngs_kpa", "poisson", "density"});
    const std::string model = get_string(c, *rt, rp, "model", d.model);
    fem::scene_parameter("MATERIAL", "model").check_name(model, c.file, join(rp, "model"));
    (std::string(region) == "fat" ? m.fat_model : m.muscle_model) = model;
    m.params.push_back(parse_range(c, *rt, rp, spec_parameter("MATERIAL", "youngs_kpa"), d.youngs_kpa));
    m.params.push_back(parse_range(c, *rt, rp, spec_parameter("MATERIAL", "poisson"), d.poisson));
    m.params.push_back(parse_range(c, *rt, rp, spec_parameter("MATERIAL", "density"), d.density));
  }
  m.params.push_back(parse_range(c, *t, p, spec_parameter("materials", "muscle_strength"), defaults.muscle_strength));
  m.params.push_back(parse_range(c, *t, p, spec_parameter("materials", "fat_targeting"), defaults.fat_targeting));
  parse_effect_ranges(c, root, *t, spec);
  int varied = 0;
  for (const auto& r : m.params) varied += r.varied();
  if (varied == 0 && m.count > 1)
    c.fail(join(p, "count"), "> 1 but no material parameter is a range (expected count = 1)");
}

// ---- the rest ----

/// A declared integer or real key of the spec (spec_parameters()), range-checked; `fallback` if absent.
double declared(const Ctx& c, const toml::table& t, const std::string& table, const std::string& key,
                double fallback, double hi_value = 0.0) {
  const fem::Param& decl = spec_parameter(table, key);
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  const std::string k = join(table, key);
  if (decl.type == fem::ParamType::kInteger && !n->is_integer())
    c.fail(k, "expected an integer (" + decl.range_text() + ")");
  return decl.check(raw_number(c, *n, k), hi_value, c.file, k);
}

/// `muscles` without `jaw`: no expression and no sequence frame may move the jaw
/// (fem::check_jaw_weights), so such a spec fails before any row is solved.
void check_jaw_combination(const Ctx& c, const SweepSpec& spec) {
  for (const ExpressionSpec& e : spec.expressions)
    fem::check_jaw_weights(spec.effects, e.weights, c.file, "expressions", "expression " + e.name);
  for (std::size_t i = 0; i < spec.sequences.size(); ++i)
    for (std::size_t f = 0; f < spec.sequences[i].weights.size(); ++f)
      fem::check_jaw_weights(spec.effects, spec.sequences[i].weights[f], c.file, "sequences[" + std::to_string(i) + "]",
                             "frame " + std::to_string(f) + " of sequence " + spec.sequences[i].name);
}

void parse_rest(const Ctx& c, const toml::table& root, SweepSpec& spec) {
  spec.name = get_string(c, root, "", "name", c.file.empty() ? "sweep" : fs::path(c.file).stem().string());
  // Absent: fem::default_effect_names() (as head scenes); given: checked now, so a typo fails here
  // instead of marking every row of an identity failed.
  spec.effects = root.get("effects") ? get_strings(c, root, "", "effects") : fem::default_effect_names();
  fem::validate_effect_names(spec.effects, c.file);
  // [gravity], [paralysis], ...: fixed settings of the optional effects (fem/effects/settings.hpp).
  fem::parse_effect_tables(root, spec.effects, fs::path(c.file), spec.effect_settings);
  if (const toml::table* r = get_table(c, root, "", "resolution", false)) {
    check_keys(c, *r, "resolution", {"level", "layers", "mouth_cut"});
    spec.level = static_cast<int>(declared(c, *r, "resolution", "level", spec.level));
    spec.layers = static_cast<int>(declared(c, *r, "resolution", "layers", spec.layers));
    spec.mouth_cut = get_bool(c, *r, "resolution", "mouth_cut", spec.mouth_cut);
  }
  if (const toml::table* s = get_table(c, root, "", "solver", false)) {
    const std::string p = "solver";
    SolverSpec& v = spec.solver;
    check_keys(c, *s, p, {"initial_step", "min_step", "retries", "rtol", "atol", "max_newton"});
    v.initial_step = declared(c, *s, p, "initial_step", v.initial_step);
    v.min_step = declared(c, *s, p, "min_step", v.min_step, v.initial_step);
    spec_parameter(p, "min_step").check(v.min_step, v.initial_step, c.file, "solver.min_step");  // a default too
    v.retries = static_cast<int>(declared(c, *s, p, "retries", v.retries));
    v.rtol = declared(c, *s, p, "rtol", v.rtol);
    v.rtol_given = s->get("rtol") != nullptr;
    v.atol = declared(c, *s, p, "atol", v.atol);
    v.max_newton = static_cast<int>(declared(c, *s, p, "max_newton", v.max_newton));
  }
}

Json weights_json(const std::array<double, 52>& w) {
  Json a = Json::array();
  for (double x : w) a.push_back(x);
  return a;
}

/// The resolved spec: every value the samples depend on, with defaults filled in, in a fixed
/// key order. Comments, key order and formatting of the file do not change it.
Json canonicalise(const SweepSpec& s) {
  Json j;
  j["format"] = "softdeca-sweep-spec-1";
  j["name"] = s.name;
  Json ids = Json::array();
  for (const auto& id : s.identities)
    ids.push_back({{"name", id.name}, {"key", hex64(id.key)}});
  j["identities"] = ids;
  Json ex = Json::array();
  for (const auto& e : s.expressions) ex.push_back({{"name", e.name}, {"weights", weights_json(e.weights)}});
  j["expressions"] = ex;
  if (!s.sequences.empty()) {  // only with sequences, so the hashes of earlier specs stay as they were
    Json sq = Json::array();
    for (const auto& q : s.sequences) {
      Json frames = Json::array();
      for (const auto& w : q.weights) frames.push_back(weights_json(w));
      sq.push_back({{"name", q.name}, {"source", q.source}, {"fps", q.fps}, {"times", q.times},
                    {"time_step", q.time_step}, {"weights", frames}});
    }
    j["sequences"] = sq;
  }
  const char* sampling[] = {"sobol", "lhs", "grid"};
  Json m;
  m["sampling"] = sampling[static_cast<int>(s.materials.sampling)];
  m["count"] = s.materials.count;
  m["points"] = s.materials.points;
  m["seed"] = s.materials.seed;
  m["fat_model"] = s.materials.fat_model;
  m["muscle_model"] = s.materials.muscle_model;
  Json ps = Json::array();
  for (const auto& r : s.materials.params)
    ps.push_back({{"name", r.name}, {"unit", r.unit}, {"min", r.min}, {"max", r.max}, {"log", r.log_scale}});
  m["params"] = ps;
  // Only where they differ from the defaults, so the hashes of earlier specs stay as they were.
  if (s.materials.isochoric_muscle != fem::HeadMaterials{}.isochoric_muscle) m["isochoric_muscle"] = s.materials.isochoric_muscle;
  if (s.materials.isochoric_fat != fem::HeadMaterials{}.isochoric_fat) m["isochoric_fat"] = s.materials.isochoric_fat;
  j["materials"] = m;
  j["effects"] = s.effects;
  // Only where they differ from the defaults, so the hashes of earlier specs stay as they were.
  if (const Json fx = fem::effect_settings_json(s.effect_settings, s.effects); !fx.empty()) j["effect_settings"] = fx;
  j["resolution"] = {{"level", s.level}, {"layers", s.layers}};
  if (s.mouth_cut) j["resolution"]["mouth_cut"] = true;  // only when set: earlier specs keep their hashes
  j["solver"] = {{"initial_step", s.solver.initial_step}, {"min_step", s.solver.min_step},
                 {"retries", s.solver.retries}, {"rtol", s.solver.rtol}, {"atol", s.solver.atol},
                 {"max_newton", s.solver.max_newton}};
  return j;
}

}  // namespace

const std::vector<fem::Param>& spec_parameters() {
  static const std::vector<fem::Param> table = [] {
    const SweepSpec spec;
    const SolverSpec solver;
    std::vector<fem::Param> p;
    for (const fem::Param& q : fem::scene_parameters())
      if (q.used_in.find("sweep") != std::string::npos) p.push_back(q.renamed(q.table, q.default_value, "sweep"));
    p.push_back(fem::integer_param("solver", "retries", solver.retries, 0, 20, "sweep",
                                   "further tries of a failed sample, each halving initial_step"));
    // The resolution of the sweep's heads: the ranges of a head scene's [head] keys.
    p.push_back(fem::scene_parameter("head", "level").renamed("resolution", spec.level, "sweep"));
    p.push_back(fem::scene_parameter("head", "layers").renamed("resolution", spec.layers, "sweep"));
    p.push_back(fem::scene_parameter("head", "mouth_cut").renamed("resolution", spec.mouth_cut ? 1.0 : 0.0, "sweep"));
    return p;
  }();
  return table;
}

const fem::Param& spec_parameter(const std::string& table, const std::string& key) {
  for (const fem::Param& p : spec_parameters())
    if (p.table == table && p.key == key) return p;
  throw std::logic_error("spec_parameter: " + table + "." + key + " is not declared in sweep/spec.cpp");
}

void EffectParam::apply(double value, fem::HeadMaterials& m) const {
  switch (field) {
    case Field::kGravityG:
      for (int i = 0; i < 3; ++i) m.gravity.acceleration[i] = value * fem::units::kStandardGravity * direction[i];
      return;
    case Field::kParalysisLevel: m.paralysis.level = value; return;
    case Field::kFatVolumeFactor: m.weight_change.fat_volume_factor = value; return;
    case Field::kFatRegionFactor: m.weight_change.region_factor[region] = value; return;
    case Field::kYoungsRegion: m.local_materials.youngs_factor[region] = value; return;
    case Field::kStrengthRegion: m.local_materials.strength_factor[region] = value; return;
    case Field::kMapScale: m.local_materials.map_scale = value; return;
  }
}

double ParamRange::at(double u) const {
  if (!varied()) return min;
  if (log_scale) return std::exp(std::log(min) + u * (std::log(max) - std::log(min)));
  return min + u * (max - min);
}

SweepSpec parse_spec_text(const std::string& text, const fs::path& file) {
  Ctx c{file.string(), file.has_parent_path() ? file.parent_path() : fs::path(".")};
  toml::table root;
  try {
    root = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    throw toml_syntax_error(c.file, e);
  }
  check_keys(c, root, "", {"name", "identities", "expressions", "materials", "effects", "resolution", "solver",
                           "gravity", "paralysis", "weight_change", "local_materials", "inertia", "sequences"});
  SweepSpec spec;
  spec.file = file;
  spec.text = text;
  parse_rest(c, root, spec);
  parse_identities(c, root, spec);
  parse_sequences(c, root, spec);
  parse_expressions(c, root, spec);
  parse_materials(c, root, spec);
  check_jaw_combination(c, spec);
  spec.canonical = canonicalise(spec);
  spec.hash = hex64(Hasher().str(spec.canonical.dump()).value());
  return spec;
}

std::string historical_rtol_hash(const SweepSpec& spec) {
  if (spec.solver.rtol_given || spec.solver.rtol == fem::kHistoricalHeadFrameRtol) return "";
  SweepSpec old = spec;
  old.solver.rtol = fem::kHistoricalHeadFrameRtol;
  return hex64(Hasher().str(canonicalise(old).dump()).value());
}

SweepSpec parse_spec(const fs::path& path) {
  if (fs::is_directory(path)) throw InputError(path.string(), "", "is a directory (expected a sweep spec .toml)");
  return parse_spec_text(read_bytes(path, path.string(), ""), path);
}

Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
material_values(const MaterialSpec& m) {
  std::vector<int> varied;
  for (int j = 0; j < static_cast<int>(m.params.size()); ++j)
    if (m.params[j].varied()) varied.push_back(j);
  const int d = static_cast<int>(varied.size());
  Design U;
  if (d == 0) U = Design(1, 0);
  else if (m.sampling == MaterialSampling::kSobol) U = sobol_points(m.count, d, m.seed);
  else if (m.sampling == MaterialSampling::kLatinHypercube) U = latin_hypercube(m.count, d, m.seed);
  else U = grid_points(m.points, d);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X(U.rows(), m.params.size());
  for (Eigen::Index i = 0; i < U.rows(); ++i) {
    for (int j = 0; j < static_cast<int>(m.params.size()); ++j) X(i, j) = m.params[j].min;
    for (int k = 0; k < d; ++k) X(i, varied[k]) = m.params[varied[k]].at(U(i, k));
  }
  return X;
}

namespace {

/// A sample's materials: the design's row `params` (MaterialSpec::params order) and the spec's
/// fixed settings.
fem::HeadMaterials sample_materials(const SweepSpec& spec, const std::vector<double>& params) {
  fem::HeadMaterials m;
  m.fat.model = spec.materials.fat_model;
  m.muscle.model = spec.materials.muscle_model;
  m.fat.youngs_kpa = params[0];
  m.fat.poisson = params[1];
  m.fat.density = params[2];
  m.muscle.youngs_kpa = params[3];
  m.muscle.poisson = params[4];
  m.muscle.density = params[5];
  m.muscle_strength = params[6];
  m.fat_targeting = params[7];
  fem::copy_effect_settings(spec.effect_settings, m);
  for (std::size_t k = 0; k < spec.materials.effect_params.size(); ++k)
    spec.materials.effect_params[k].apply(params[8 + k], m);
  m.isochoric_muscle = spec.materials.isochoric_muscle;
  m.isochoric_fat = spec.materials.isochoric_fat;
  return m;
}

/// Hash of everything a sequence's frames depend on: every frame's weights and time, the step.
std::uint64_t sequence_key(const SequenceSpec& q) {
  Hasher h;
  h.str("sequence").f64(q.time_step).u64(q.weights.size());
  for (std::size_t f = 0; f < q.weights.size(); ++f) {
    h.f64(q.times[f]);
    for (double w : q.weights[f]) h.f64(w);
  }
  return h.value();
}

}  // namespace

std::vector<Sample> expand_samples(const SweepSpec& spec) {
  const auto X = material_values(spec.materials);
  const int I = static_cast<int>(spec.identities.size());
  const int E = static_cast<int>(spec.expressions.size());
  const int M = static_cast<int>(X.rows());
  Hasher scene;
  for (const auto& e : spec.effects) scene.str(e);
  scene.u64(spec.level).u64(spec.layers).str(spec.materials.fat_model).str(spec.materials.muscle_model);
  if (spec.mouth_cut) scene.str("mouth_cut");  // only when set: earlier specs keep their sample ids
  if (const Json fx = fem::effect_settings_json(spec.effect_settings, spec.effects); !fx.empty()) scene.str(fx.dump());
  std::vector<std::uint64_t> sequence_keys;
  std::size_t sequence_rows = 0;
  for (const auto& q : spec.sequences) {
    sequence_keys.push_back(sequence_key(q));
    sequence_rows += q.weights.size();
  }
  std::vector<Sample> out;
  out.reserve(static_cast<std::size_t>(I) * (E + sequence_rows) * M);
  auto add = [&](int i, int m, const std::array<double, 52>& weights, Hasher h) {
    Sample s;
    s.row = static_cast<int>(out.size());
    s.identity = i;
    s.material = m;
    s.weights = weights;
    s.params.assign(X.row(m).data(), X.row(m).data() + X.cols());
    s.materials = sample_materials(spec, s.params);
    h.u64(spec.identities[i].key);
    for (double w : s.weights) h.f64(w);
    for (double v : s.params) h.f64(v);
    s.id = h.value();
    s.seed = splitmix64(s.id);
    out.push_back(std::move(s));
    return &out.back();
  };
  for (int i = 0; i < I; ++i) {
    for (int e = 0; e < E; ++e)
      for (int m = 0; m < M; ++m) add(i, m, spec.expressions[e].weights, scene)->expression = e;
    // A frame's result depends on its sequence up to it: the sequence's key and the frame index
    // enter its id.
    for (int q = 0; q < static_cast<int>(spec.sequences.size()); ++q) {
      const SequenceSpec& seq = spec.sequences[q];
      const int F = static_cast<int>(seq.weights.size());
      for (int m = 0; m < M; ++m)
        for (int f = 0; f < F; ++f) {
          Hasher h = scene;
          h.u64(sequence_keys[q]).u64(f);
          Sample* s = add(i, m, seq.weights[f], h);
          s->expression = -1;
          s->sequence = q;
          s->frame = f;
          s->frames = F;
          s->time = seq.times[f];
          s->materials.inertia.time_step = seq.time_step;
        }
    }
  }
  return out;
}

std::vector<WorkUnit> work_units(const std::vector<Sample>& samples) {
  std::vector<WorkUnit> units;
  for (const Sample& s : samples)
    if (s.frame == 0) units.push_back({s.row, s.frames});
  return units;
}

// ---- Live Link Face CSV ----

std::vector<ExpressionSpec> read_live_link_csv(const fs::path& path, int stride, int max_frames,
                                               bool require_all_shapes) {
  lhm::LiveLinkOptions o;
  o.require_all_shapes = require_all_shapes;
  o.stride = stride;
  o.frames = max_frames;
  const lhm::LiveLinkTake take = lhm::read_live_link_take(path, o);
  std::vector<ExpressionSpec> frames;
  const std::string stem = path.stem().string();
  for (std::size_t i = 0; i < take.weights.size(); ++i) {
    ExpressionSpec e;
    e.name = stem + "#" + std::to_string(take.rows[i]);
    e.weights = take.weights[i];
    frames.push_back(e);
  }
  return frames;
}

}  // namespace softdeca::sweep
