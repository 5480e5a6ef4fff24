// Expression sequences: Live Link Face takes (rate from the timecodes, columns by name, errors
// naming line and column), keyed sequences, and the sequence outputs (XDMF time series, the glb
// animation). The real takes in ../shared/data/external are used when present.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "core/xdmf.hpp"
#include "fem/sequence.hpp"
#include "fem/time_step_study.hpp"
#include "lhm/gltf.hpp"
#include "lhm/live_link.hpp"
#include "lhm/pipeline.hpp"

// tinygltf as src/lhm/gltf.cpp uses it (no image code).
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

using namespace softdeca;
namespace fs = std::filesystem;

namespace {

const fs::path kExternal = fs::path(SOFTDECA_SOURCE_DIR) / "../shared/data/external";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(SOFTDECA_BINARY_DIR) / "tests/fem/sequence_out" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// A take of `seconds` whole seconds at `rate` rows per second; JawOpen ramps 0 -> 1.
std::string synthetic_take(int rate, int seconds, bool rotations) {
  std::ostringstream s;
  s << "Timecode,BlendShapeCount";
  for (const auto& n : lhm::arkit_names()) {
    std::string c = n;
    c[0] = static_cast<char>(std::toupper(c[0]));
    s << "," << c;
  }
  if (rotations) s << ",HeadYaw,HeadPitch,HeadRoll";
  s << "\n";
  const int rows = rate * seconds;
  for (int r = 0; r < rows; ++r) {
    char tc[64];
    std::snprintf(tc, sizeof tc, "10:00:%02d:%02d.000", 1 + r / rate, (r % rate) * (60 / rate));
    s << tc << ",52";
    for (int i = 0; i < 52; ++i) s << "," << (lhm::arkit_names()[i] == "jawOpen" ? double(r) / (rows - 1) : 0.0);
    if (rotations) s << ",0.1,0,0";
    s << "\n";
  }
  return s.str();
}

}  // namespace

TEST(LiveLinkTake, RateFromTimecodesColumnsByNameRotationsNoted) {
  const fs::path d = scratch("take");
  write_text(d / "take.csv", synthetic_take(30, 4, true));
  const lhm::LiveLinkTake t = lhm::read_live_link_take(d / "take.csv");
  EXPECT_EQ(t.rows_per_second, 30);
  ASSERT_EQ(t.weights.size(), 120u);
  const int jaw = lhm::arkit_index("jawOpen");
  EXPECT_DOUBLE_EQ(t.weights.front()[jaw], 0.0);
  EXPECT_DOUBLE_EQ(t.weights.back()[jaw], 1.0);
  ASSERT_FALSE(t.notes.empty());
  EXPECT_NE(t.notes[0].find("3 head/eye rotation columns ignored"), std::string::npos);

  lhm::LiveLinkOptions o;
  o.start = 10;
  o.stride = 5;
  o.frames = 4;
  const lhm::LiveLinkTake s = lhm::read_live_link_take(d / "take.csv", o);
  EXPECT_EQ(s.rows, (std::vector<int>{10, 15, 20, 25}));
  EXPECT_EQ(s.lines, (std::vector<int>{12, 17, 22, 27}));
  EXPECT_EQ(s.rows_per_second, 30);  // the rate is of the whole take
}

TEST(LiveLinkTake, BadCellsNameTheLineAndColumn) {
  const fs::path d = scratch("bad_take");
  std::string text = synthetic_take(30, 3, false);
  // Line 3 (the second data row): its JawOpen cell becomes "x".
  std::istringstream in(text);
  std::string line, header;
  std::getline(in, header);
  std::ostringstream out;
  out << header << "\n";
  int jaw_col = 0;
  {
    std::istringstream h(header);
    std::string c;
    for (int k = 1; std::getline(h, c, ','); ++k)
      if (c == "JawOpen") jaw_col = k;
  }
  for (int l = 2; std::getline(in, line); ++l) {
    if (l == 3) {
      std::istringstream cs(line);
      std::string c, joined;
      for (int k = 1; std::getline(cs, c, ','); ++k) joined += (k > 1 ? "," : "") + (k == jaw_col ? std::string("x") : c);
      line = joined;
    }
    out << line << "\n";
  }
  write_text(d / "bad.csv", out.str());
  try {
    lhm::read_live_link_take(d / "bad.csv");
    FAIL() << "accepted a non-numeric cell";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3, column " + std::to_string(jaw_col) + " (JawOpen)"), std::string::npos)
        << e.what();
  }
  write_text(d / "unknown.csv", "Timecode,BlendShapeCount,JawOpening\n10:00:00:00.000,1,0\n");
  EXPECT_THROW(lhm::read_live_link_take(d / "unknown.csv"), InputError);
  lhm::LiveLinkOptions all;
  all.require_all_shapes = true;
  write_text(d / "few.csv", "Timecode,BlendShapeCount,JawOpen\n10:00:00:00.000,1,0.5\n");
  EXPECT_THROW(lhm::read_live_link_take(d / "few.csv", all), InputError);
  EXPECT_NO_THROW(lhm::read_live_link_take(d / "few.csv"));
  lhm::LiveLinkOptions past;
  past.start = 5;
  EXPECT_THROW(lhm::read_live_link_take(d / "few.csv", past), InputError);
}

// The two real takes: 60 rows per second and 30 rows per second (on a 60 fps timecode).
TEST(LiveLinkTake, RealTakesGiveTheirRates) {
  const fs::path a = kExternal / "MySlate_3_Jason_Millers_iPhone.csv", b = kExternal / "alex_rom_3_first600.csv";
  if (!fs::exists(a) || !fs::exists(b)) GTEST_SKIP() << "real takes absent under " << kExternal;
  const lhm::LiveLinkTake ta = lhm::read_live_link_take(a), tb = lhm::read_live_link_take(b);
  EXPECT_EQ(ta.rows_per_second, 60);
  EXPECT_EQ(ta.weights.size(), 328u);
  EXPECT_EQ(tb.rows_per_second, 30);
  EXPECT_EQ(tb.weights.size(), 600u);
}

TEST(Sequence, KeysInterpolateLinearlyAtTheFrameRate) {
  const fs::path d = scratch("keys");
  const auto scene = toml::parse(R"(
fps = 10
keys = [ { time = 0.0, weights = "" }, { time = 0.5, weights = "jawOpen=1" }, { time = 0.7, weights = "jawOpen=0.2" } ]
)");
  const fem::SequenceFrames f = fem::parse_sequence(scene, d / "scene.toml");
  ASSERT_EQ(f.weights.size(), 8u);  // t = 0, 0.1, ..., 0.7
  const int jaw = lhm::arkit_index("jawOpen");
  EXPECT_NEAR(f.weights[2][jaw], 0.4, 1e-12);
  EXPECT_NEAR(f.weights[5][jaw], 1.0, 1e-12);
  EXPECT_NEAR(f.weights[6][jaw], 0.6, 1e-12);
  EXPECT_NEAR(f.weights[7][jaw], 0.2, 1e-12);
  EXPECT_NEAR(f.times[7], 0.7, 1e-12);

  for (const char* bad : {"fps = 10\nkeys = [ { time = 0.5, weights = \"\" }, { time = 0.5, weights = \"\" } ]\n",
                          "keys = [ { time = 0.0, weights = \"\" } ]\n",
                          "fps = 0\nkeys = [ { time = 0.0, weights = \"\" } ]\n",
                          "fps = 10\nfile = \"x.csv\"\nkeys = [ { time = 0.0, weights = \"\" } ]\n",
                          "fps = 10\nkeys = [ { time = 0.0, weights = \"jawOpen=2\" } ]\n",
                          "file = \"no_such_take.csv\"\n", "file = \"t.csv\"\nspeed = 2\n"})
    EXPECT_THROW(fem::parse_sequence(toml::parse(bad), d / "scene.toml"), InputError) << bad;
}

TEST(Sequence, TakeRelativeToTheSceneWithItsRate) {
  const fs::path d = scratch("scene_take");
  write_text(d / "take.csv", synthetic_take(60, 3, false));
  const fem::SequenceFrames f = fem::parse_sequence(toml::parse("file = \"take.csv\"\nstride = 6\nframes = 5\n"), d / "scene.toml");
  ASSERT_EQ(f.times.size(), 5u);
  EXPECT_DOUBLE_EQ(f.fps, 60);
  EXPECT_NEAR(f.times[4], 24.0 / 60, 1e-12);
  const fem::SequenceFrames g = fem::parse_sequence(toml::parse("file = \"take.csv\"\nfps = 30\n"), d / "scene.toml");
  EXPECT_NEAR(g.times[30], 1.0, 1e-12);
  // A take without a column for some shape: an error by default, held at 0 with missing_shapes = "zero".
  write_text(d / "few.csv", "Timecode,BlendShapeCount,JawOpen\n10:00:00:00.000,1,0.5\n");
  EXPECT_THROW(fem::parse_sequence(toml::parse("file = \"few.csv\"\nfps = 30\n"), d / "scene.toml"), InputError);
  const fem::SequenceFrames z =
      fem::parse_sequence(toml::parse("file = \"few.csv\"\nfps = 30\nmissing_shapes = \"zero\"\n"), d / "scene.toml");
  ASSERT_EQ(z.weights.size(), 1u);
  EXPECT_DOUBLE_EQ(z.weights[0][lhm::arkit_index("jawOpen")], 0.5);
  try {
    fem::parse_sequence(toml::parse("file = \"few.csv\"\nfps = 30\nmissing_shapes = \"hold\"\n"), d / "scene.toml");
    ADD_FAILURE() << "missing_shapes = \"hold\" accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sequence.missing_shapes") << e.what();
  }
}

TEST(SequenceOutput, XdmfSeriesAndAnimationGlb) {
  const fs::path d = scratch("outputs");
  TriMesh rest;
  rest.V = RowMatX3d(4, 3);
  rest.V << 0, 0, 0, 10, 0, 0, 0, 10, 0, 0, 0, 10;
  rest.F = RowMatX3i(4, 3);
  rest.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  std::vector<RowMatX3d> frames;
  std::vector<double> times;
  XdmfSeries series(rest);
  for (int i = 0; i < 3; ++i) {
    RowMatX3d V = rest.V;
    V(3, 2) += i;
    frames.push_back(V);
    times.push_back(0.1 * i);
    series.add_frame(0.1 * i, V);
  }
  EXPECT_THROW(series.add_frame(0.1, rest.V), std::logic_error);  // times must increase
  series.write(d / "skin.h5", d / "skin.xdmf");
  {
    h5::Handle f = h5::open_file((d / "skin.h5").string(), false);
    const auto u = h5::read_matrix_d(f, "frames/000002/displacement", "skin.h5");
    EXPECT_DOUBLE_EQ(u(3, 2), 2.0);
    EXPECT_EQ(h5::read_matrix_d(f, "time", "skin.h5").rows(), 3);
  }
  std::ifstream x(d / "skin.xdmf");
  const std::string xml((std::istreambuf_iterator<char>(x)), {});
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xml.find("skin.h5:/frames/000002/positions"), std::string::npos);

  lhm::write_animation_glb(d / "skin.glb", rest, frames, times);
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, (d / "skin.glb").string())) << err;
  ASSERT_EQ(m.animations.size(), 1u);
  EXPECT_EQ(m.animations[0].channels[0].target_path, "weights");
  EXPECT_EQ(m.animations[0].samplers[0].interpolation, "STEP");
  EXPECT_EQ(m.meshes[0].primitives[0].targets.size(), 3u);
  EXPECT_EQ(m.accessors[m.animations[0].samplers[0].output].count, 9u);
  // The morph targets read back as the frames' displacements (mm).
  const lhm::GltfRig rig = lhm::read_rig_gltf(d / "skin.glb");
  ASSERT_EQ(rig.targets.deltas.size(), 3u);
  EXPECT_NEAR(rig.targets.deltas[2](3, 2), 2.0, 1e-4);
  EXPECT_EQ(rig.targets.names[1], "frame_000001");
}

// The weights of the time-step study (fem/time_step_study.hpp): the keyed change ramps from 0 at
// t = 0 to the target at t = ramp and holds it (ramp 0: a step from t = 0+); a take's frames are
// linear in time at its rate, the last frame held after the take's end.
TEST(TimeStepWeights, KeyedRampAndStep) {
  fem::TimeStepDesign d;
  d.target_weights[3] = 0.8;
  d.ramp = 0.04;
  EXPECT_EQ(fem::time_step_weights(d, 0.0)[3], 0.0);
  EXPECT_NEAR(fem::time_step_weights(d, 0.01)[3], 0.2, 1e-15);
  EXPECT_NEAR(fem::time_step_weights(d, 0.04)[3], 0.8, 1e-15);
  EXPECT_NEAR(fem::time_step_weights(d, 1.0)[3], 0.8, 1e-15);
  EXPECT_EQ(fem::time_step_weights(d, 1.0)[4], 0.0);
  d.ramp = 0.0;
  EXPECT_EQ(fem::time_step_weights(d, 0.0)[3], 0.0);
  EXPECT_EQ(fem::time_step_weights(d, 1e-6)[3], 0.8);
}

TEST(TimeStepWeights, TakeLinearBetweenFramesLastHeld) {
  fem::TimeStepDesign d;
  d.take.resize(3);
  d.take[0][17] = 0.0;
  d.take[1][17] = 0.6;
  d.take[2][17] = 0.2;
  d.take_fps = 50.0;                       // frames at t = 0, 20, 40 ms
  d.target_weights[17] = 1.0;              // ignored with a take
  EXPECT_EQ(fem::time_step_weights(d, 0.0)[17], 0.0);
  EXPECT_NEAR(fem::time_step_weights(d, 0.01)[17], 0.3, 1e-12);
  EXPECT_NEAR(fem::time_step_weights(d, 0.02)[17], 0.6, 1e-12);
  EXPECT_NEAR(fem::time_step_weights(d, 0.03)[17], 0.4, 1e-12);
  EXPECT_NEAR(fem::time_step_weights(d, 0.04)[17], 0.2, 1e-12);
  EXPECT_NEAR(fem::time_step_weights(d, 0.5)[17], 0.2, 1e-12);
}
