// load_model trusts nothing in model.h5: a small real template (level 2, one layer per tissue) is
// saved, then one dataset at a time is overwritten with a bad value or shape, and load_model must
// throw InputError naming that dataset (instead of reading out of bounds later). Also writes the
// corrupted folder + head scene that the CLI test lhm_model_io_cli_simulate runs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "lhm/model_folder.hpp"
#include "lhm/pipeline.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
namespace fs = std::filesystem;

namespace {

using MatD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatI = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const lhm::HeadModel& small_model() { return fixtures::template_model(2, 1); }

fs::path work_dir() {
  static const fs::path d = fs::temp_directory_path() / ("softdeca_model_io_" + std::to_string(::getpid()));
  return d;
}

/// The valid model, saved once.
const fs::path& valid_folder() {
  static const fs::path d = [] {
    const fs::path p = work_dir() / "valid";
    fs::remove_all(p);
    lhm::save_model(small_model(), p);
    return p;
  }();
  return d;
}

/// A copy of the valid folder in which `edit` changed model.h5 (opened read-write).
fs::path corrupted(const std::string& name, const std::function<void(hid_t)>& edit) {
  const fs::path dir = work_dir() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(valid_folder() / "model.h5", dir / "model.h5");
  h5::Handle f = h5::open_file((dir / "model.h5").string(), true);
  edit(f);
  return dir;
}

/// Replace dataset `name` by `value` (any shape).
template <class Mat>
void rewrite(hid_t f, const std::string& name, const Mat& value) {
  ASSERT_GE(H5Ldelete(f, name.c_str(), H5P_DEFAULT), 0) << name;
  h5::write_eigen(f, name, value);
}
MatD doubles(hid_t f, const std::string& name) { return h5::read_matrix_d(f, name, "test"); }
MatI ints(hid_t f, const std::string& name) { return h5::read_matrix_i(f, name, "test"); }

/// load_model(dir) throws InputError whose field is `field`.
void expect_rejected(const fs::path& dir, const std::string& field) {
  try {
    lhm::load_model(dir);
    ADD_FAILURE() << "load_model accepted a model with a bad " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.h5"), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(ModelIo, ValidModelRoundTrips) {
  const lhm::HeadModel& m = small_model();
  const lhm::HeadModel r = lhm::load_model(valid_folder());
  EXPECT_EQ(r.tets.mesh.T, m.tets.mesh.T);
  EXPECT_EQ(r.embedding.tet, m.embedding.tet);
  EXPECT_EQ(r.embedding.bary, m.embedding.bary);
  EXPECT_EQ(r.tets.muscle, m.tets.muscle);
  ASSERT_EQ(r.blendshapes.deltas.size(), 52u);
  EXPECT_EQ(r.blendshapes.deltas[17], m.blendshapes.deltas[17]);
  EXPECT_EQ(r.landmarks.size(), m.landmarks.size());
  EXPECT_EQ(r.jaw_axis, m.jaw_axis);
}

TEST(ModelIo, IndicesOutOfRange) {
  const lhm::HeadModel& m = small_model();
  expect_rejected(corrupted("tet_node", [&](hid_t f) {
                    MatI T = ints(f, "/tets/T");
                    T(3, 2) = m.tets.mesh.num_nodes();
                    rewrite(f, "/tets/T", T);
                  }),
                  "/tets/T");
  expect_rejected(corrupted("embedding_tet", [&](hid_t f) {
                    MatI t = ints(f, "/embedding/tet");
                    t(5, 0) = m.tets.mesh.num_tets();  // one past the last tet
                    rewrite(f, "/embedding/tet", t);
                  }),
                  "/embedding/tet");
  expect_rejected(corrupted("landmark", [&](hid_t f) {
                    MatI v = ints(f, "/landmarks/skin_vertex");
                    v(0, 0) = -5;
                    rewrite(f, "/landmarks/skin_vertex", v);
                  }),
                  "/landmarks/skin_vertex");
  expect_rejected(corrupted("skin_face", [&](hid_t f) {
                    MatI F = ints(f, "/skin/F");
                    F(F.rows() - 1, 1) = m.skin.num_vertices();
                    rewrite(f, "/skin/F", F);
                  }),
                  "/skin/F");
  expect_rejected(corrupted("muscle_faces", [&](hid_t f) {
                    MatI info = ints(f, "/muscles/side_first_count");
                    info(0, 2) = m.muscles.num_faces() - info(0, 1) + 1;  // range runs one past the last face
                    rewrite(f, "/muscles/side_first_count", info);
                  }),
                  "/muscles/side_first_count");
}

TEST(ModelIo, LabelsOutOfRange) {
  auto set_first = [](const std::string& name, int value) {
    return [=](hid_t f) {
      MatI v = ints(f, name);
      v(0, 0) = value;
      rewrite(f, name, v);
    };
  };
  expect_rejected(corrupted("muscle_id", set_first("/tets/muscle", 999)), "/tets/muscle");
  expect_rejected(corrupted("muscle_id_low", set_first("/tets/muscle", -2)), "/tets/muscle");
  expect_rejected(corrupted("node_class", set_first("/tets/node_class", 3)), "/tets/node_class");
  expect_rejected(corrupted("region", set_first("/tets/region", 2)), "/tets/region");
  expect_rejected(corrupted("layer", set_first("/tets/layer", 2)), "/tets/layer");  // 1 layer per tissue: 0..1
  expect_rejected(corrupted("skull_part", set_first("/skull/part", lhm::kNumSkullParts)), "/skull/part");
  expect_rejected(corrupted("wrap_part", set_first("/wraps/skull_part", 2)), "/wraps/skull_part");
  expect_rejected(corrupted("side", set_first("/muscles/side_first_count", 2)), "/muscles/side_first_count");
}

// A model of an earlier template version (2: no spine part, the neck in the cranium) is refused
// by name, not read with the old part meanings.
TEST(ModelIo, OlderTemplateVersionRefused) {
  const fs::path dir = corrupted("old_version", [](hid_t f) {
    ASSERT_GE(H5Adelete(f, "template_version"), 0);
    h5::write_attr(f, "template_version", static_cast<long long>(lhm::kTemplateVersion - 1));
  });
  expect_rejected(dir, "template_version");
}

TEST(ModelIo, BarycentricRows) {
  expect_rejected(corrupted("bary_nan", [](hid_t f) {
                    MatD b = doubles(f, "/embedding/bary");
                    b(7, 1) = kNaN;
                    rewrite(f, "/embedding/bary", b);
                  }),
                  "/embedding/bary");
  expect_rejected(corrupted("bary_sum", [](hid_t f) {
                    MatD b = doubles(f, "/embedding/bary");
                    b(7, 0) += 1e-3;  // sums to 1.001
                    rewrite(f, "/embedding/bary", b);
                  }),
                  "/embedding/bary");
  expect_rejected(corrupted("bary_cols", [](hid_t f) {
                    const MatD b = doubles(f, "/embedding/bary");
                    rewrite(f, "/embedding/bary", MatD(b.leftCols(3)));
                  }),
                  "/embedding/bary");
  expect_rejected(corrupted("dist", [](hid_t f) {
                    MatD d = doubles(f, "/embedding/dist");
                    d(0, 0) = -1;
                    rewrite(f, "/embedding/dist", d);
                  }),
                  "/embedding/dist");
}

TEST(ModelIo, ShapesAndFiniteValues) {
  expect_rejected(corrupted("tets_cols", [](hid_t f) {
                    const MatI T = ints(f, "/tets/T");
                    rewrite(f, "/tets/T", MatI(T.leftCols(3)));
                  }),
                  "/tets/T");
  expect_rejected(corrupted("nodes_nan", [](hid_t f) {
                    MatD V = doubles(f, "/tets/V");
                    V(2, 2) = INFINITY;
                    rewrite(f, "/tets/V", V);
                  }),
                  "/tets/V");
  expect_rejected(corrupted("fibre_rows", [](hid_t f) {
                    const MatD d = doubles(f, "/tets/fibre");
                    rewrite(f, "/tets/fibre", MatD(d.topRows(d.rows() - 1)));
                  }),
                  "/tets/fibre");
  expect_rejected(corrupted("deltas_rows", [](hid_t f) {
                    const MatD d = doubles(f, "/blendshapes/deltas");
                    rewrite(f, "/blendshapes/deltas", MatD(d.topRows(51)));
                  }),
                  "/blendshapes/deltas");
  expect_rejected(corrupted("deltas_cols", [](hid_t f) {
                    const MatD d = doubles(f, "/blendshapes/deltas");
                    rewrite(f, "/blendshapes/deltas", MatD(d.leftCols(d.cols() - 3)));
                  }),
                  "/blendshapes/deltas");
  expect_rejected(corrupted("deltas_nan", [](hid_t f) {
                    MatD d = doubles(f, "/blendshapes/deltas");
                    d(24, 10) = kNaN;
                    rewrite(f, "/blendshapes/deltas", d);
                  }),
                  "/blendshapes/deltas");
  expect_rejected(corrupted("blendshape_names", [](hid_t f) {
                    std::vector<std::string> names = h5::read_strings(f, "/blendshapes/names", "test");
                    names.pop_back();
                    ASSERT_GE(H5Ldelete(f, "/blendshapes/names", H5P_DEFAULT), 0);
                    h5::write_strings(f, "/blendshapes/names", names);
                  }),
                  "/blendshapes/names");
  expect_rejected(corrupted("jaw_nan", [](hid_t f) {
                    MatD j = doubles(f, "/jaw/pivot_axis");
                    j(0, 1) = kNaN;
                    rewrite(f, "/jaw/pivot_axis", j);
                  }),
                  "/jaw/pivot_axis");
  expect_rejected(corrupted("jaw_axis", [](hid_t f) {
                    MatD j = doubles(f, "/jaw/pivot_axis");
                    j.row(1) *= 2.0;  // not a unit axis
                    rewrite(f, "/jaw/pivot_axis", j);
                  }),
                  "/jaw/pivot_axis");
  expect_rejected(corrupted("skull_point", [](hid_t f) {
                    MatD p = doubles(f, "/landmarks/skull_point");
                    p(1, 0) = kNaN;
                    rewrite(f, "/landmarks/skull_point", p);
                  }),
                  "/landmarks/skull_point");
  expect_rejected(corrupted("tets_missing", [](hid_t f) {
                    ASSERT_GE(H5Ldelete(f, "/tets/node_class", H5P_DEFAULT), 0);
                  }),
                  "/tets/node_class");
}

// replace_model (the template cache): write-then-rename keeps the folder's other files and
// leaves no staging folder behind.
TEST(ModelIo, ReplaceModelKeepsOtherFiles) {
  const fs::path dir = work_dir() / "cache";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "activation.h5") << "other file";
  std::ofstream(dir / "model.h5") << "an old, broken model";
  lhm::replace_model(small_model(), dir);
  EXPECT_EQ(lhm::load_model(dir).tets.mesh.T, small_model().tets.mesh.T);
  EXPECT_TRUE(fs::exists(dir / "activation.h5"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++entries;
    EXPECT_EQ(e.path().filename().string().rfind(".staging", 0), std::string::npos) << e.path();
  }
  EXPECT_EQ(entries, 2);
}

// The folder and scene the CLI test lhm_model_io_cli_simulate runs `softdeca simulate` on
// (fixture lhm_model_io_cli): a model whose embedding points past the last tet.
TEST(ModelIo, WritesCorruptedFolderForCli) {
  const fs::path dir = fs::path(SOFTDECA_BINARY_DIR) / "tests" / "lhm" / "model_io_cli";
  fs::create_directories(dir);
  const fs::path model = dir / "bad_model";
  fs::remove_all(model);
  fs::rename(corrupted("cli", [](hid_t f) {
               MatI t = ints(f, "/embedding/tet");
               t(0, 0) = static_cast<int>(t.maxCoeff()) + 100000;
               rewrite(f, "/embedding/tet", t);
             }),
             model);
  expect_rejected(model, "/embedding/tet");
  std::ofstream(dir / "bad_model_scene.toml") << "kind = \"head\"\nweights = \"jawOpen=0.3\"\n[head]\nmodel = \""
                                              << model.string() << "\"\n";
}

namespace {
/// Removes the scratch folders after the last test.
struct RemoveWorkDir : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(work_dir(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveWorkDir = ::testing::AddGlobalTestEnvironment(new RemoveWorkDir);
}  // namespace
