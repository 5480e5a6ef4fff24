#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"

namespace fs = std::filesystem;
using namespace softdeca;

namespace {
TriMesh tetrahedron_surface() {
  TriMesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}
fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("softdeca_test_" + name + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(MeshIo, ObjRoundTripAndVolume) {
  const fs::path d = temp_dir("obj");
  TriMesh m = tetrahedron_surface();
  EXPECT_NEAR(enclosed_volume(m), 1.0 / 6.0, 1e-15);
  write_obj(d / "t.obj", m);
  TriMesh r = read_surface(d / "t.obj");
  EXPECT_EQ(r.V.rows(), 4);
  EXPECT_EQ(r.F.rows(), 4);
  EXPECT_TRUE(r.V.isApprox(m.V));
  EXPECT_NO_THROW(validate_closed_manifold(r, "t.obj"));
  fs::remove_all(d);
}

TEST(MeshIo, RejectsOpenAndNonManifoldAndNaN) {
  TriMesh open = tetrahedron_surface();
  open.F.conservativeResize(3, 3);
  EXPECT_THROW(validate_closed_manifold(open, "open.obj"), InputError);

  TriMesh flipped = tetrahedron_surface();
  std::swap(flipped.F(0, 1), flipped.F(0, 2));
  EXPECT_THROW(validate_closed_manifold(flipped, "flipped.obj"), InputError);

  TriMesh nan = tetrahedron_surface();
  nan.V(2, 1) = std::nan("");
  try {
    validate_closed_manifold(nan, "nan.obj");
    FAIL() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.obj"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos);
  }
}

TEST(MeshIo, ReadSurfaceNamesTheFile) {
  const fs::path d = temp_dir("bad");
  std::ofstream(d / "quad.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  try {
    read_surface(d / "quad.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("quad.obj"), std::string::npos);
  }
  EXPECT_THROW(read_surface(d / "missing.obj"), InputError);
  fs::remove_all(d);
}

TEST(MeshIo, VtuRoundTrip) {
  const fs::path d = temp_dir("vtu");
  TetMesh t;
  t.V.resize(4, 3);
  t.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  t.T.resize(1, 4);
  t.T << 0, 1, 2, 3;
  write_vtu(d / "t.vtu", t, {{"region", 1, {7.0}}});
  std::map<std::string, std::vector<double>> fields;
  TetMesh r = read_vtu(d / "t.vtu", &fields);
  EXPECT_TRUE(r.V.isApprox(t.V));
  EXPECT_EQ(r.T(0, 3), 3);
  ASSERT_TRUE(fields.count("region"));
  EXPECT_EQ(fields["region"][0], 7.0);
  fs::remove_all(d);
}

TEST(StagedOutput, NothingWrittenUnlessCommitted) {
  const fs::path d = temp_dir("staged");
  const fs::path out = d / "result";
  {
    StagedOutput s(out);
    write_json_atomic(s.path("summary.json"), Json{{"x", 1}});
  }
  EXPECT_FALSE(fs::exists(out));
  {
    StagedOutput s(out);
    write_json_atomic(s.path("summary.json"), Json{{"x", 2}});
    s.commit();
  }
  EXPECT_EQ(read_json(out / "summary.json")["x"], 2);
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
  fs::remove_all(d);
}

TEST(H5, MatrixAndAttributeRoundTrip) {
  const fs::path d = temp_dir("h5");
  const std::string file = (d / "x.h5").string();
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> a;
  a << 1, 2, 3, 4, 5, 6;
  {
    h5::Handle f = h5::create_file(file);
    h5::write_eigen(f, "g/a", a);
    h5::write_attr(f, "name", std::string("hello"));
    h5::write_strings(f, "names", {"x", "yy"});
  }
  h5::Handle f = h5::open_file(file, false);
  EXPECT_TRUE(h5::read_matrix_d(f, "g/a", file).isApprox(a));
  EXPECT_EQ(h5::read_attr_string(f, "name", file), "hello");
  EXPECT_EQ(h5::read_strings(f, "names", file)[1], "yy");
  EXPECT_THROW(h5::read_matrix_d(f, "missing", file), InputError);
  fs::remove_all(d);
}
