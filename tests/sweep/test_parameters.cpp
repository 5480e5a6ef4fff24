// The declared parameters (fem/parameters.hpp, sweep::spec_parameters): defaults inside their
// ranges and equal to the structs' defaults; mesh scenes, head scenes and sweep specs reject the
// same out-of-range values with the same range text; effect names checked when a spec is parsed.
#include <gtest/gtest.h>

#include <string>

#include "core/error.hpp"
#include "fem/effects/effect.hpp"
#include "fem/head_scene.hpp"
#include "fem/parameters.hpp"
#include "fem/scene.hpp"
#include "lhm/pipeline.hpp"
#include "sweep/spec.hpp"

using namespace softdeca;

namespace {

/// Default of `p` checked against its range (min_step against the default initial_step).
void expect_default_inside(const fem::Param& p, const std::vector<fem::Param>& table) {
  if (p.type == fem::ParamType::kName) {
    EXPECT_NO_THROW(p.check_name(p.default_name, "", p.full_key())) << p.full_key();
    return;
  }
  if (!p.derived_default.empty()) return;  // absent = derived from the input, no number to check
  double hi_value = p.hi;
  if (!p.hi_key.empty()) {
    bool found = false;
    for (const auto& q : table)
      if (q.table == p.table && q.key == p.hi_key) hi_value = q.default_value, found = true;
    EXPECT_TRUE(found) << p.full_key() << ": bound " << p.hi_key << " not declared";
  }
  EXPECT_TRUE(p.contains(p.default_value, hi_value)) << p.full_key() << " = " << p.default_text()
                                                     << " outside " << p.range_text();
}

TEST(Parameters, EveryDefaultLiesInsideItsRange) {
  ASSERT_FALSE(fem::scene_parameters().empty());
  for (const auto& p : fem::scene_parameters()) expect_default_inside(p, fem::scene_parameters());
  for (const auto& p : sweep::spec_parameters()) expect_default_inside(p, sweep::spec_parameters());
}

TEST(Parameters, DefaultsAreTheStructsDefaults) {
  const fem::MaterialParams m;
  const fem::HeadMaterials h;
  const fem::SolveControls s;
  const lhm::TemplateOptions t;
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "model").default_name, m.model);
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "youngs_kpa").default_value, m.youngs_kpa);
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "poisson").default_value, m.poisson);
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "density").default_value, m.density);
  EXPECT_EQ(fem::scene_parameter("materials", "muscle_strength").default_value, h.muscle_strength);
  EXPECT_EQ(fem::scene_parameter("materials", "fat_targeting").default_value, h.fat_targeting);
  EXPECT_EQ(fem::scene_parameter("solver", "initial_step").default_value, s.initial_step);
  EXPECT_EQ(fem::scene_parameter("solver", "min_step").default_value, s.min_step);
  EXPECT_EQ(fem::scene_parameter("solver", "atol").default_value, s.atol);
  EXPECT_EQ(fem::scene_parameter("solver", "max_newton").default_value, s.max_newton);
  EXPECT_EQ(fem::scene_parameter("head", "level").default_value, t.level);
  // The sweep's solver defaults are SolveControls' (not a copy of its numbers).
  const sweep::SolverSpec v;
  EXPECT_EQ(v.initial_step, s.initial_step);
  EXPECT_EQ(v.min_step, s.min_step);
  EXPECT_EQ(v.rtol, fem::head_frame_controls().rtol);  // head frames: kHeadFrameRtol, not the mesh scenes' 1e-8
  EXPECT_EQ(fem::head_frame_controls().rtol, fem::kHeadFrameRtol);
  EXPECT_EQ(v.atol, s.atol);
  EXPECT_EQ(v.max_newton, s.max_newton);
  EXPECT_EQ(sweep::spec_parameter("resolution", "level").default_value, sweep::SweepSpec{}.level);
  EXPECT_EQ(sweep::spec_parameter("solver", "retries").default_value, v.retries);
}

TEST(Parameters, RangeTextStatesTheBounds) {
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "poisson").range_text(), "-1 < poisson < 0.5");
  EXPECT_EQ(fem::scene_parameter("MATERIAL", "youngs_kpa").range_text(), "youngs_kpa > 0 kPa");
  EXPECT_EQ(fem::scene_parameter("solver", "max_newton").range_text(), "max_newton in 1..1000");
  EXPECT_EQ(fem::scene_parameter("solver", "min_step").range_text(), "0 < min_step <= initial_step");
  EXPECT_EQ(fem::scene_parameter("solver", "atol").range_text(), "atol >= 0");
  EXPECT_EQ(fem::scene_parameter("materials", "fat_targeting").range_text(), "0 <= fat_targeting <= 1");
  EXPECT_EQ(sweep::spec_parameter("solver", "retries").range_text(), "retries in 0..20");
  EXPECT_FALSE(fem::scene_parameter("MATERIAL", "youngs_kpa").contains(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(fem::scene_parameter("MATERIAL", "poisson").contains(std::nan("")));
  EXPECT_TRUE(fem::scene_parameter("MATERIAL", "poisson").contains(-0.5));
}

TEST(Parameters, ThePrintedTableListsEveryKey) {
  // What `softdeca info --parameters` prints: every declared key with its range and default.
  const std::string scene = fem::parameter_table_text(fem::scene_parameters());
  for (const auto& p : fem::scene_parameters()) {
    EXPECT_NE(scene.find(p.full_key()), std::string::npos) << p.full_key();
    EXPECT_NE(scene.find(p.range_text()), std::string::npos) << p.full_key();
  }
  const std::string spec = fem::parameter_table_text(sweep::spec_parameters());
  for (const auto& p : sweep::spec_parameters()) EXPECT_NE(spec.find(p.full_key()), std::string::npos) << p.full_key();
}

// ---- the same value through a mesh scene, a head scene and a sweep spec ----

const std::string kMesh = R"(
[mesh.box]
size = [2.0, 1.0, 1.0]
cells = [1, 1, 1]
[[dirichlet]]
set = "xmin"
displacement = [0.0, 0.0, 0.0]
)";
const std::string kHead = R"(
kind = "head"
weights = "jawOpen=0.2"
[head]
model = "template"
)";
const std::string kSpec = R"(
name = "t"
[identities]
template = true
[[expressions]]
kind = "neutral"
)";

/// The message after "FILE: FIELD: " of the InputError parsing `text` throws ("" if none), and
/// the field it names.
struct Rejection {
  std::string field, problem;
};
Rejection reject(const std::string& text, const std::string& kind) {
  try {
    if (kind == "sweep") {
      sweep::parse_spec_text(text, "t.toml");
    } else {
      const toml::table t = toml::parse(text);
      if (kind == "mesh") fem::parse_mesh_scene(t, "t.toml");
      else fem::parse_head_scene(t, "t.toml");
    }
  } catch (const InputError& e) {
    const std::string what = e.what(), prefix = "t.toml: " + e.field() + ": ";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    return {e.field(), what.substr(prefix.size())};
  }
  return {};
}

/// `table_key = value` in a mesh scene ([material]/[solver]), a head scene and a sweep spec
/// ([materials.fat] or [materials] / [solver]): all rejected, with one problem text.
void expect_same_rejection(const std::string& mesh_table, const std::string& head_table, const std::string& spec_table,
                           const std::string& key_value, const std::string& expected_problem) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!mesh_table.empty()) files.push_back({"mesh", kMesh + "[" + mesh_table + "]\n" + key_value + "\n"});
  if (!head_table.empty())  // kHead ends inside [head]
    files.push_back({"head", kHead + (head_table == "head" ? "" : "[" + head_table + "]\n") + key_value + "\n"});
  if (!spec_table.empty()) files.push_back({"sweep", kSpec + "[" + spec_table + "]\n" + key_value + "\n"});
  const std::string key = key_value.substr(0, key_value.find(' '));
  for (const auto& [kind, text] : files) {
    const Rejection r = reject(text, kind);
    const std::string table = kind == "mesh" ? mesh_table : kind == "head" ? head_table : spec_table;
    EXPECT_EQ(r.field, table + "." + key) << kind << ": " << key_value;
    EXPECT_EQ(r.problem, expected_problem) << kind << ": " << key_value;
  }
}

TEST(Parameters, ScenesAndSpecsRejectTheSameValuesAlike) {
  expect_same_rejection("material", "materials.fat", "materials.fat", "poisson = 0.5",
                        "got 0.5, expected -1 < poisson < 0.5");
  expect_same_rejection("material", "materials.muscle", "materials.muscle", "poisson = -1",
                        "got -1, expected -1 < poisson < 0.5");
  expect_same_rejection("material", "materials.fat", "materials.fat", "youngs_kpa = 0",
                        "got 0, expected youngs_kpa > 0 kPa");
  expect_same_rejection("material", "materials.fat", "materials.fat", "youngs_kpa = nan",
                        "got nan, expected youngs_kpa > 0 kPa");
  expect_same_rejection("material", "materials.fat", "materials.fat", "density = -3",
                        "got -3, expected density > 0 kg/m^3");
  expect_same_rejection("material", "materials.fat", "materials.fat", "model = \"rubber\"",
                        "got 'rubber', expected one of: stable-neo-hookean, neo-hookean");
  expect_same_rejection("", "materials", "materials", "muscle_strength = 0",
                        "got 0, expected 0 < muscle_strength <= 100");
  expect_same_rejection("", "materials", "materials", "fat_targeting = 1.5",
                        "got 1.5, expected 0 <= fat_targeting <= 1");
  expect_same_rejection("solver", "solver", "solver", "max_newton = 1001", "got 1001, expected max_newton in 1..1000");
  expect_same_rejection("solver", "solver", "solver", "max_newton = 0", "got 0, expected max_newton in 1..1000");
  expect_same_rejection("solver", "solver", "solver", "rtol = 1", "got 1, expected 0 < rtol < 1");
  expect_same_rejection("solver", "solver", "solver", "atol = -1e-12", "got -1e-12, expected atol >= 0");
  expect_same_rejection("solver", "solver", "solver", "initial_step = 1.5", "got 1.5, expected 0 < initial_step <= 1");
  // (initial_step given: its default is 1 in mesh scenes, 0.25 in head scenes and specs)
  expect_same_rejection("solver", "solver", "solver", "min_step = 0.5\ninitial_step = 0.25",
                        "got 0.5 (initial_step = 0.25), expected 0 < min_step <= initial_step");
  expect_same_rejection("", "head", "resolution", "level = 7", "got 7, expected level in 1..6");
}

TEST(Parameters, ScenesAndSpecsAcceptTheSameValues) {
  // Values at the edges the old per-file ranges disagreed on: nu < 0 (sweeps refused it),
  // atol = 0 (everyone refused it), max_newton 1000.
  for (const std::string kv : {"poisson = -0.5", "poisson = 0.49"}) {
    EXPECT_EQ(reject(kMesh + "[material]\n" + kv + "\n", "mesh").problem, "") << kv;
    EXPECT_EQ(reject(kHead + "[materials.fat]\n" + kv + "\n", "head").problem, "") << kv;
    EXPECT_EQ(reject(kSpec + "[materials.fat]\n" + kv + "\n", "sweep").problem, "") << kv;
  }
  for (const std::string kv : {"atol = 0", "max_newton = 1000"}) {
    EXPECT_EQ(reject(kMesh + "[solver]\n" + kv + "\n", "mesh").problem, "") << kv;
    EXPECT_EQ(reject(kHead + "[solver]\n" + kv + "\n", "head").problem, "") << kv;
    EXPECT_EQ(reject(kSpec + "[solver]\n" + kv + "\n", "sweep").problem, "") << kv;
  }
}

TEST(Parameters, BothEndsOfASampledRangeAreChecked) {
  const Rejection hi = reject(kSpec + "[materials]\ncount = 2\n[materials.fat]\npoisson = [0.3, 0.5]\n", "sweep");
  EXPECT_EQ(hi.field, "materials.fat.poisson");
  EXPECT_EQ(hi.problem, "got 0.5, expected -1 < poisson < 0.5");
  const Rejection lo = reject(kSpec + "[materials]\ncount = 2\nfat_targeting = { min = -0.1, max = 1 }\n", "sweep");
  EXPECT_EQ(lo.field, "materials.fat_targeting");
  EXPECT_EQ(lo.problem, "got -0.1, expected 0 <= fat_targeting <= 1");
}

TEST(SweepSpecEffects, NamesAreCheckedWhenTheSpecIsParsed) {
  const Rejection typo = reject("effects = [\"elasticity\", \"muscels\"]\n" + kSpec, "sweep");
  EXPECT_EQ(typo.field, "effects");
  EXPECT_NE(typo.problem.find("unknown effect 'muscels'"), std::string::npos) << typo.problem;
  EXPECT_EQ(reject("effects = []\n" + kSpec, "sweep").field, "effects");  // elasticity is required
  // Absent: the head scenes' default, every registered effect.
  const sweep::SweepSpec s = sweep::parse_spec_text(kSpec, "t.toml");
  EXPECT_EQ(s.effects, fem::default_effect_names());
  EXPECT_EQ(s.effects, fem::HeadScene{}.effects);
  EXPECT_NO_THROW(fem::validate_effect_names(s.effects, "t.toml"));
}

}  // namespace
