// Sweep spec: strict parsing, canonical hash, sample expansion, Live Link Face CSV.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.hpp"
#include "lhm/pipeline.hpp"
#include "sweep/spec.hpp"

using namespace softdeca;
using namespace softdeca::sweep;
namespace fs = std::filesystem;

namespace {
const fs::path kSweeps = fs::path(SOFTDECA_SOURCE_DIR) / "inputs" / "sweeps";

const std::string kBase = R"(
name = "t"
[identities]
procedural = { count = 2, seed = 7 }
[[expressions]]
kind = "neutral"
[[expressions]]
kind = "single"
shapes = ["jawOpen"]
weights = [0.5, 1.0]
[materials]
sampling = "sobol"
count = 4
[materials.fat]
youngs_kpa = [2.0, 8.0]
)";

/// Field named by the InputError thrown while parsing `text`, or "" if none was thrown.
std::string error_field(const std::string& text) {
  try {
    parse_spec_text(text, "test.toml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "test.toml");
    return e.field();
  }
  return "";
}
}  // namespace

TEST(SweepSpec, TinySpecExpandsToTheCrossProduct) {
  const SweepSpec s = parse_spec(kSweeps / "tiny.toml");
  EXPECT_EQ(s.identities.size(), 2u);
  EXPECT_EQ(s.expressions.size(), 6u);  // neutral, 2 single, 2 random, 1 csv frame
  const auto samples = expand_samples(s);
  ASSERT_EQ(samples.size(), 2u * 6u * 4u);
  // Row order: identity-major, then expression, then material.
  for (std::size_t r = 0; r < samples.size(); ++r) {
    EXPECT_EQ(samples[r].row, static_cast<int>(r));
    EXPECT_EQ(samples[r].identity, static_cast<int>(r / 24));
    EXPECT_EQ(samples[r].expression, static_cast<int>(r / 4 % 6));
    EXPECT_EQ(samples[r].material, static_cast<int>(r % 4));
  }
  // The spec's ranges hold; the log-scale fat stiffness and the strength vary.
  for (const auto& smp : samples) {
    EXPECT_GE(smp.materials.fat.youngs_kpa, 2.0);
    EXPECT_LE(smp.materials.fat.youngs_kpa, 8.0);
    EXPECT_DOUBLE_EQ(smp.materials.fat.poisson, 0.45);
    EXPECT_GE(smp.materials.muscle_strength, 0.5);
    EXPECT_LE(smp.materials.muscle_strength, 1.5);
  }
  EXPECT_NE(samples[0].params[0], samples[1].params[0]);
  EXPECT_EQ(s.hash.size(), 16u);
}

TEST(SweepSpec, SampleIdsAreStableAndSeedsDiffer) {
  const auto a = expand_samples(parse_spec(kSweeps / "tiny.toml"));
  const auto b = expand_samples(parse_spec(kSweeps / "tiny.toml"));
  std::set<std::uint64_t> seeds;
  for (std::size_t r = 0; r < a.size(); ++r) {
    EXPECT_EQ(a[r].id, b[r].id);
    EXPECT_EQ(a[r].seed, b[r].seed);
    seeds.insert(a[r].seed);
  }
  EXPECT_EQ(seeds.size(), a.size());
}

TEST(SweepSpec, HashIgnoresFormattingButNotValues) {
  const std::string reordered = R"(
# a comment and another key order
[materials.fat]
youngs_kpa = [2.0, 8.0]
[materials]
count = 4
sampling = "sobol"
[[expressions]]
kind = "neutral"
[[expressions]]
weights = [0.5, 1.0]
shapes = ["jawOpen"]
kind = "single"
[identities]
procedural = { seed = 7, count = 2 }
)";
  const SweepSpec a = parse_spec_text(kBase, "test.toml");
  const SweepSpec b = parse_spec_text("name = \"t\"\n" + reordered, "test.toml");
  EXPECT_EQ(a.hash, b.hash);
  std::string changed = kBase;
  changed.replace(changed.find("8.0"), 3, "9.0");
  EXPECT_NE(parse_spec_text(changed, "test.toml").hash, a.hash);
}

TEST(SweepSpec, StrictParsingNamesTheField) {
  EXPECT_EQ(error_field(kBase + "colour = 3\n"), "materials.fat.colour");
  EXPECT_EQ(error_field("colour = 3\n" + kBase), "colour");
  EXPECT_EQ(error_field(kBase + "[materials.muscle]\nyoungs_kpa = [4.0, 4.0]\n"), "materials.muscle.youngs_kpa");
  EXPECT_EQ(error_field(kBase + "[materials.muscle]\nyoungs_kpa = [9.0, 4.0]\n"), "materials.muscle.youngs_kpa");
  EXPECT_EQ(error_field(kBase + "[materials.muscle]\npoisson = 0.5\n"), "materials.muscle.poisson");
  EXPECT_EQ(error_field(kBase + "[materials.muscle]\nyoungs_kpa = -1.0\n"), "materials.muscle.youngs_kpa");
  EXPECT_EQ(error_field(kBase + "[resolution]\nlevel = 0\n"), "resolution.level");
  EXPECT_EQ(error_field(kBase + "[solver]\ninitial_step = 0\n"), "solver.initial_step");
  std::string zero = kBase;
  zero.replace(zero.find("count = 2"), 9, "count = 0");
  EXPECT_EQ(error_field(zero), "identities.procedural.count");
  std::string bad_shape = kBase;
  bad_shape.replace(bad_shape.find("\"jawOpen\""), 9, "\"jawOpn\"");
  EXPECT_EQ(error_field(bad_shape), "expressions[1].shapes");
  EXPECT_EQ(error_field("[identities]\ntemplate = true\n"), "expressions");
  EXPECT_EQ(error_field("[[expressions]]\nkind = \"neutral\"\n"), "identities");
  EXPECT_EQ(error_field(kBase + "[[expressions]]\nkind = \"random\"\ncount = 3\nactive = 0\n"), "expressions[2].active");
  EXPECT_EQ(error_field("name = = 3").rfind("line 1", 0), 0u);
  EXPECT_EQ(error_field(kBase), "");
}

TEST(SweepSpec, NoVariedParameterMeansOneMaterial) {
  std::string fixed = kBase;
  fixed.replace(fixed.find("youngs_kpa = [2.0, 8.0]"), 23, "youngs_kpa = 3.0");
  EXPECT_EQ(error_field(fixed), "materials.count");
  fixed.replace(fixed.find("count = 4"), 9, "count = 1");
  const SweepSpec s = parse_spec_text(fixed, "test.toml");
  EXPECT_EQ(material_values(s.materials).rows(), 1);
  EXPECT_DOUBLE_EQ(material_values(s.materials)(0, 0), 3.0);
}

TEST(SweepSpec, GridCoversEveryCombination) {
  std::string grid = kBase;
  const std::string sobol = "sampling = \"sobol\"\ncount = 4";
  grid.replace(grid.find(sobol), sobol.size(), "sampling = \"grid\"\npoints = 3");
  grid += "[materials.muscle]\npoisson = [0.40, 0.48]\n";
  const SweepSpec s = parse_spec_text(grid, "test.toml");
  const auto X = material_values(s.materials);
  ASSERT_EQ(X.rows(), 9);
  std::set<std::pair<double, double>> combos;
  for (int i = 0; i < 9; ++i) combos.insert({X(i, 0), X(i, 4)});
  EXPECT_EQ(combos.size(), 9u);
}

TEST(SweepSpec, RandomExpressionsAreSparseAndSeeded) {
  const std::string spec = kBase + "[[expressions]]\nkind = \"random\"\ncount = 5\nseed = 9\nactive = 4\nmax_weight = 0.7\n";
  const SweepSpec a = parse_spec_text(spec, "test.toml");
  const SweepSpec b = parse_spec_text(spec, "test.toml");
  ASSERT_EQ(a.expressions.size(), 3u + 5u);
  for (int k = 3; k < 8; ++k) {
    int active = 0;
    for (int i = 0; i < 52; ++i) {
      EXPECT_EQ(a.expressions[k].weights[i], b.expressions[k].weights[i]);
      EXPECT_LE(a.expressions[k].weights[i], 0.7);
      active += a.expressions[k].weights[i] > 0;
    }
    EXPECT_EQ(active, 4);
  }
  EXPECT_NE(a.expressions[3].weights, a.expressions[4].weights);
}

TEST(LiveLinkCsv, ReadsFramesByArkitName) {
  const auto frames = read_live_link_csv(fs::path(SOFTDECA_SOURCE_DIR) / "inputs/expressions/smile-blink.csv", 1, 0);
  ASSERT_EQ(frames.size(), 12u);
  const int smile = lhm::arkit_index("mouthSmileLeft"), blink = lhm::arkit_index("eyeBlinkRight");
  ASSERT_GE(smile, 0);
  EXPECT_NEAR(frames[0].weights[smile], 0.0, 1e-12);
  EXPECT_GT(frames[5].weights[smile], 0.7);
  EXPECT_DOUBLE_EQ(frames[5].weights[blink], 1.0);
  const auto strided = read_live_link_csv(fs::path(SOFTDECA_SOURCE_DIR) / "inputs/expressions/smile-blink.csv", 4, 2);
  ASSERT_EQ(strided.size(), 2u);
  EXPECT_EQ(strided[1].weights, frames[4].weights);
}

TEST(LiveLinkCsv, RejectsBadWeightsAndColumns) {
  const fs::path dir = fs::temp_directory_path() / ("softdeca_csv_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "big.csv") << "Timecode,BlendShapeCount,JawOpen,HeadYaw\n00:00:00:00.000,1,1.5,0.1\n";
  std::ofstream(dir / "nan.csv") << "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,abc\n";
  std::ofstream(dir / "short.csv") << "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1\n";
  for (const char* f : {"big.csv", "nan.csv", "short.csv"})  // partial takes: the weights are the bad part
    EXPECT_THROW(read_live_link_csv(dir / f, 1, 0, /*require_all_shapes=*/false), InputError) << f;
  // A take with only JawOpen: an error naming the missing shapes by default, held at 0 on request.
  std::ofstream(dir / "jaw.csv") << "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.5\n";
  try {
    read_live_link_csv(dir / "jaw.csv", 1, 0);
    ADD_FAILURE() << "a take without 51 shape columns loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jaw.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("51 of the 52"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("eyeBlinkLeft"), std::string::npos) << e.what();
  }
  const auto held = read_live_link_csv(dir / "jaw.csv", 1, 0, false);
  ASSERT_EQ(held.size(), 1u);
  EXPECT_DOUBLE_EQ(held[0].weights[lhm::arkit_index("jawOpen")], 0.5);
  fs::remove_all(dir);
}

// ---- sequences ([[sequences]], issue 12) ----

namespace {
const std::string kSequences = R"(
name = "s"
effects = ["elasticity", "muscles", "jaw", "inertia"]
[identities]
procedural = { count = 2, seed = 7 }
[[expressions]]
kind = "neutral"
[[sequences]]
name = "smile"
fps = 100
keys = [ { time = 0.0, weights = "" }, { time = 0.02, weights = "mouthSmileLeft=1" } ]
[[sequences]]
file = "../../inputs/expressions/smile-blink.csv"
fps = 30
start = 2
stride = 3
frames = 2
[inertia]
substeps = 2
[materials]
count = 2
[materials.fat]
youngs_kpa = [2.0, 8.0]
)";
}  // namespace

TEST(SweepSequences, FramesAreRowsAndASequencePerMaterialIsOneUnit) {
  const fs::path at = fs::path(SOFTDECA_SOURCE_DIR) / "tests" / "sweep" / "seq.toml";  // anchors the CSV path
  const SweepSpec s = parse_spec_text(kSequences, at);
  ASSERT_EQ(s.sequences.size(), 2u);
  EXPECT_EQ(s.sequences[0].name, "smile");
  EXPECT_EQ(s.sequences[1].name, "smile-blink");
  ASSERT_EQ(s.sequences[0].weights.size(), 3u);  // t = 0, 0.01, 0.02
  EXPECT_NEAR(s.sequences[0].weights[1][lhm::arkit_index("mouthSmileLeft")], 0.5, 1e-12);
  ASSERT_EQ(s.sequences[1].times.size(), 2u);
  EXPECT_NEAR(s.sequences[1].times[1], 0.1, 1e-12);  // rows 2 and 5 at 30 fps
  EXPECT_NEAR(s.sequences[0].time_step, 0.005, 1e-15);  // 10 ms / 2 substeps
  EXPECT_NEAR(s.sequences[1].time_step, 0.05, 1e-15);   // 100 ms / 2
  const auto samples = expand_samples(s);
  // Per identity: 1 expression x 2 materials, then (3 + 2 frames) x 2 materials.
  ASSERT_EQ(samples.size(), 2u * (2u + 10u));
  const auto units = work_units(samples);
  ASSERT_EQ(units.size(), 2u * (2u + 4u));
  const Sample& first = samples[2];  // identity 0, sequence 0, material 0, frame 0
  EXPECT_EQ(first.sequence, 0);
  EXPECT_EQ(first.expression, -1);
  EXPECT_EQ(first.frames, 3);
  EXPECT_EQ(units[2].first_row, 2);
  EXPECT_EQ(units[2].frames, 3);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(samples[2 + f].frame, f);
    EXPECT_EQ(samples[2 + f].material, 0);
    EXPECT_NEAR(samples[2 + f].time, 0.01 * f, 1e-12);
    EXPECT_NEAR(samples[2 + f].materials.inertia.time_step, 0.005, 1e-15);
  }
  EXPECT_EQ(samples[5].material, 1);  // the same sequence for the second material
  EXPECT_EQ(samples[5].frame, 0);
  EXPECT_EQ(samples[12].identity, 1);
  std::set<std::uint64_t> ids;
  for (const auto& smp : samples) ids.insert(smp.id);
  EXPECT_EQ(ids.size(), samples.size());  // also frames with equal weights (the held smile)
  // The frames enter the hash; an expression-only spec's hash is not touched by the feature.
  std::string changed = kSequences;
  changed.replace(changed.find("time = 0.02"), 11, "time = 0.03");
  EXPECT_NE(parse_spec_text(changed, at).hash, s.hash);
}

TEST(SweepSequences, BadSequencesNameTheField) {
  const fs::path at = fs::path(SOFTDECA_SOURCE_DIR) / "tests" / "sweep" / "seq.toml";
  auto field = [&](std::string text) {
    try {
      parse_spec_text(text, at);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string();
  };
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = kSequences;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(field(with("smile-blink.csv", "no-such.csv")), "sequences[1].file");
  EXPECT_EQ(field(with("start = 2", "start = 400")), "sequences[1].start");
  EXPECT_EQ(field(with("frames = 2", "frames = 9")), "sequences[1].frames");
  EXPECT_EQ(field(with("stride = 3", "stride = 0")), "sequences[1].stride");
  EXPECT_EQ(field(with("name = \"smile\"", "name = \"smile-blink\"")), "sequences[1].name");  // duplicate
  EXPECT_EQ(field(with("fps = 100\nkeys", "keys")), "sequences[0].fps");
  EXPECT_EQ(field(with("[inertia]\nsubsteps = 2", "[inertia]\nsubsteps = 2\nwobble = 1")), "inertia.wobble");
  EXPECT_EQ(field(with("substeps = 2", "stiffness_damping = -1")), "inertia.stiffness_damping");
  // Uneven frame times (keys at 100 fps sample 0, 0.01, 0.02; a take with a gap) need a step.
  std::string no_seq = kSequences.substr(0, kSequences.find("[[sequences]]"));
  EXPECT_EQ(field(no_seq), "effects");  // inertia without sequences
}

// Effect settings sampled like material parameters: one named column each after the 8 material
// parameters, applied to each sample's HeadMaterials (gravity's direction from [gravity]).
TEST(SweepEffectParams, SampledSettingsAreColumnsAndReachTheMaterials) {
  const std::string text = R"(
name = "fx"
effects = ["elasticity", "muscles", "jaw", "gravity", "paralysis", "local-materials"]
[identities]
template = true
[[expressions]]
kind = "neutral"
[gravity]
direction = [0, 0, -2]
[paralysis]
side = "left"
[materials]
sampling = "sobol"
count = 4
[materials.gravity]
g = [0.5, 3.0]
[materials.paralysis]
level = [0.0, 1.0]
[materials.local_materials.strength]
lips = [0.5, 2.0]
)";
  const SweepSpec spec = parse_spec_text(text, "fx.toml");
  ASSERT_EQ(spec.materials.params.size(), 11u);
  EXPECT_EQ(spec.materials.params[8].name, "gravity.g");
  EXPECT_EQ(spec.materials.params[9].name, "paralysis.level");
  EXPECT_EQ(spec.materials.params[10].name, "local_materials.strength.lips");
  const auto samples = expand_samples(spec);
  ASSERT_EQ(samples.size(), 4u);
  std::set<double> levels;
  for (const Sample& s : samples) {
    const double g = s.params[8];
    EXPECT_GE(g, 0.5);
    EXPECT_LE(g, 3.0);
    EXPECT_DOUBLE_EQ(s.materials.gravity.acceleration[2], -g * 9810.0);
    EXPECT_DOUBLE_EQ(s.materials.gravity.acceleration[0], 0.0);
    EXPECT_EQ(s.materials.paralysis.side, "left");
    EXPECT_EQ(s.materials.paralysis.level, s.params[9]);
    EXPECT_EQ(s.materials.local_materials.strength_factor.at("lips"), s.params[10]);
    levels.insert(s.params[9]);
  }
  EXPECT_EQ(levels.size(), 4u);  // sampled, not fixed
  // Without [materials.EFFECT] tables a spec keeps its 8 columns (and its hash).
  EXPECT_EQ(parse_spec_text(kBase, "t.toml").materials.params.size(), 8u);
}

TEST(SweepEffectParams, BadSampledSettingsNameTheField) {
  const std::string head = R"(
name = "fx"
effects = ["elasticity", "muscles", "jaw", "gravity", "local-materials"]
[identities]
template = true
[[expressions]]
kind = "neutral"
)";
  EXPECT_EQ(error_field(head + "[materials.gravity]\ng = [0.5, 30]\n"), "materials.gravity.g");  // > 20 g
  EXPECT_EQ(error_field(head + "[gravity]\ng = 2\n[materials.gravity]\ng = [0.5, 3]\n"), "materials.gravity.g");
  EXPECT_EQ(error_field(head + "[materials.paralysis]\nlevel = [0, 1]\n"), "materials.paralysis");  // not listed
  EXPECT_EQ(error_field(head + "[materials.local_materials.youngs]\nlips = [0, 2]\n"),
            "materials.local_materials.youngs.lips");  // below 0.01
  EXPECT_EQ(error_field(head + "[local_materials.youngs]\nlips = 2\n[materials.local_materials.youngs]\nlips = [1, 2]\n"),
            "materials.local_materials.youngs.lips");
  EXPECT_EQ(error_field(head + "[materials.local_materials]\nmap_file = \"x.csv\"\n"),
            "materials.local_materials.map_file");
}

// Issue 9: head frames default to Newton rtol 1e-5. The canonical spec holds the resolved value,
// so a spec that relied on the old default (1e-8) hashes differently now, and
// historical_rtol_hash() gives the hash it had (the driver names the fix when a restart meets it).
TEST(SweepSpec, NewtonToleranceDefaultsToTheHeadFramesAndIsHashedResolved) {
  const SweepSpec a = parse_spec_text(kBase, "test.toml");
  EXPECT_EQ(a.solver.rtol, fem::kHeadFrameRtol);
  EXPECT_FALSE(a.solver.rtol_given);
  EXPECT_EQ(a.canonical["solver"]["rtol"].get<double>(), fem::kHeadFrameRtol);
  const SweepSpec old = parse_spec_text(kBase + "[solver]\nrtol = 1e-8\n", "test.toml");
  EXPECT_TRUE(old.solver.rtol_given);
  EXPECT_NE(old.hash, a.hash);
  EXPECT_EQ(historical_rtol_hash(a), old.hash);   // what kBase hashed to before the change
  EXPECT_EQ(historical_rtol_hash(old), "");       // given explicitly: nothing changed for it
  const SweepSpec same = parse_spec_text(kBase + "[solver]\nrtol = 1e-5\n", "test.toml");
  EXPECT_EQ(same.hash, a.hash);                    // the resolved value, not whether it was written
  EXPECT_EQ(historical_rtol_hash(same), "");
}

// [resolution] mouth_cut: in the canonical spec and the sample ids only when set, so earlier
// specs keep their hashes and ids.
TEST(SweepSpec, MouthCutIsHashedOnlyWhenSet) {
  const SweepSpec a = parse_spec_text(kBase, "test.toml");
  EXPECT_FALSE(a.mouth_cut);
  EXPECT_FALSE(a.canonical["resolution"].contains("mouth_cut"));
  const SweepSpec off = parse_spec_text(kBase + "[resolution]\nmouth_cut = false\n", "test.toml");
  EXPECT_EQ(off.hash, a.hash);
  const SweepSpec cut = parse_spec_text(kBase + "[resolution]\nmouth_cut = true\n", "test.toml");
  EXPECT_TRUE(cut.mouth_cut);
  EXPECT_TRUE(cut.canonical["resolution"]["mouth_cut"].get<bool>());
  EXPECT_NE(cut.hash, a.hash);
  const auto sa = expand_samples(a), sc = expand_samples(cut);
  ASSERT_EQ(sa.size(), sc.size());
  EXPECT_EQ(sa[0].id, expand_samples(off)[0].id);
  EXPECT_NE(sa[0].id, sc[0].id);
  EXPECT_EQ(error_field(kBase + "[resolution]\nmouth_cut = 1\n"), "resolution.mouth_cut");
}
