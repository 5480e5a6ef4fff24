#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "core/error.hpp"
#include "core/h5.hpp"
#include "core/mesh_io.hpp"
#include "core/summary.hpp"
#include "core/vtk_xml.hpp"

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

namespace {
// Two tets sharing a face, at coordinates with all 52 mantissa bits in use.
TetMesh two_tets() {
  TetMesh t;
  t.V.resize(5, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  t.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  for (int i = 0; i < 5; ++i)
    for (int k = 0; k < 3; ++k) t.V(i, k) += jitter(rng);
  t.T.resize(2, 4);
  t.T << 0, 1, 2, 3, 1, 2, 3, 4;
  return t;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }
// The InputError read_vtu throws on `path`, or a failure when it reads.
std::string vtu_error(const fs::path& path) {
  try {
    read_vtu(path);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return "";
}
const std::string kExternal = std::string(SOFTDECA_SOURCE_DIR) + "/../shared/data/external/";
}  // namespace

TEST(MeshIo, VtuEveryEncodingRoundTripsBitwise) {
  const fs::path d = temp_dir("vtu_enc");
  const TetMesh t = two_tets();
  const std::vector<double> region = {3.0, 0.1 + 0.2};
  struct Case {
    VtuEncoding encoding;
    VtuCompressor compressor;
  };
  const std::vector<Case> cases = {
      {VtuEncoding::binary, VtuCompressor::none},          {VtuEncoding::binary, VtuCompressor::zlib},
      {VtuEncoding::binary, VtuCompressor::lzma},          {VtuEncoding::appended_raw, VtuCompressor::none},
      {VtuEncoding::appended_raw, VtuCompressor::zlib},    {VtuEncoding::appended_raw, VtuCompressor::lzma},
      {VtuEncoding::appended_base64, VtuCompressor::none}, {VtuEncoding::appended_base64, VtuCompressor::zlib},
      {VtuEncoding::appended_base64, VtuCompressor::lzma}};
  int n = 0;
  for (const Case& c : cases)
    for (bool uint64 : {false, true})
      for (std::size_t block : {std::size_t{32768}, std::size_t{40}}) {  // 40: several blocks per array
        const fs::path f = d / ("t" + std::to_string(n++) + ".vtu");
        SCOPED_TRACE(f.string());
        write_vtu(f, t, {{"region", 1, region}}, {}, {c.encoding, c.compressor, uint64, block});
        std::map<std::string, std::vector<double>> fields;
        VtuReadInfo info;
        const TetMesh r = read_vtu(f, &fields, &info);
        ASSERT_EQ(r.V.rows(), t.V.rows());
        EXPECT_EQ(std::memcmp(r.V.data(), t.V.data(), sizeof(double) * t.V.size()), 0);
        EXPECT_EQ(r.T, t.T);
        EXPECT_EQ(fields["region"], region);
        EXPECT_EQ(info.skipped_cells, 0);
      }
  // ASCII stays the default; its 9 significant digits hold dyadic coordinates exactly.
  TetMesh dyadic = t;
  dyadic.V = (t.V * 64).array().round() / 64;
  write_vtu(d / "a.vtu", dyadic);
  EXPECT_EQ(slurp(d / "a.vtu").find("format=\"binary\""), std::string::npos);
  EXPECT_EQ(read_vtu(d / "a.vtu").V, dyadic.V);
  fs::remove_all(d);
}

TEST(MeshIo, VtuWithoutXmlLineMixedCellsAndInt64Arrays) {
  const fs::path d = temp_dir("vtu_mixed");
  // One tet, one triangle, one line; Int64 connectivity, UInt16 offsets, Int8 types; no <?xml.
  spit(d / "m.vtu",
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
       "<UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"3\">\n"
       "<CellData><DataArray type=\"Int32\" Name=\"gmsh:physical\" format=\"ascii\">5 6 7</DataArray>"
       "<DataArray type=\"Float32\" Name=\"vec\" NumberOfComponents=\"3\" format=\"ascii\">"
       "0 0 0 0 0 0 0 0 0</DataArray></CellData>\n"
       "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n"
       "0 0 0  1 0 0  0 1 0  0 0 1</DataArray></Points>\n"
       "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2  3 0 1 2  3 1 2 0</DataArray>\n"
       "<DataArray type=\"UInt16\" Name=\"offsets\" format=\"ascii\">3 7 9</DataArray>\n"
       "<DataArray type=\"Int8\" Name=\"types\" format=\"ascii\">5 10 3</DataArray></Cells>\n"
       "</Piece></UnstructuredGrid></VTKFile>\n");
  std::map<std::string, std::vector<double>> fields;
  VtuReadInfo info;
  const TetMesh m = read_vtu(d / "m.vtu", &fields, &info);
  ASSERT_EQ(m.num_tets(), 1);
  EXPECT_EQ(m.T, (RowMatX4i(1, 4) << 3, 0, 1, 2).finished());
  EXPECT_EQ(info.skipped_cells, 2);
  EXPECT_EQ(info.skipped_by_type, (std::map<int, int>{{3, 1}, {5, 1}}));
  EXPECT_EQ(fields["gmsh:physical"], std::vector<double>{6.0});
  EXPECT_FALSE(fields.count("vec"));  // three components: not a cell field of read_vtu
  fs::remove_all(d);
}

TEST(MeshIo, MalformedVtuIsInputError) {
  const fs::path d = temp_dir("vtu_bad");
  const TetMesh t = two_tets();
  write_vtu(d / "raw.vtu", t, {}, {}, {VtuEncoding::appended_raw, VtuCompressor::zlib});
  write_vtu(d / "b64.vtu", t, {}, {}, {VtuEncoding::binary, VtuCompressor::none});
  write_vtu(d / "ascii.vtu", t);
  const std::string raw = slurp(d / "raw.vtu"), b64 = slurp(d / "b64.vtu"), ascii = slurp(d / "ascii.vtu");

  // Truncated: the appended data ends inside the points.
  const std::size_t data = raw.find('_', raw.find("<AppendedData")) + 1;
  spit(d / "truncated.vtu", raw.substr(0, data + 30));
  EXPECT_NE(vtu_error(d / "truncated.vtu").find("truncated"), std::string::npos);

  // Corrupt zlib: the first compressed block (points, after a 4-word header) loses its 0x78 magic.
  std::string corrupt = raw;
  ASSERT_EQ(static_cast<unsigned char>(corrupt[data + 16]), 0x78);
  corrupt[data + 16] = 0;
  spit(d / "corrupt.vtu", corrupt);
  EXPECT_NE(vtu_error(d / "corrupt.vtu").find("zlib failed"), std::string::npos);

  // Corrupt LZMA: the first block loses its .xz magic (FD 37 7A 58 5A 00), header 4 UInt64 words.
  write_vtu(d / "xz.vtu", t, {}, {}, {VtuEncoding::appended_raw, VtuCompressor::lzma, true});
  std::string xz = slurp(d / "xz.vtu");
  const std::size_t xz_data = xz.find('_', xz.find("<AppendedData")) + 1;
  ASSERT_EQ(static_cast<unsigned char>(xz[xz_data + 32]), 0xFD);
  xz[xz_data + 32] = 0;
  spit(d / "xz.vtu", xz);
  EXPECT_NE(vtu_error(d / "xz.vtu").find("Points: compressed block 0: LZMA failed"), std::string::npos);

  // Bad base64 inside the Points array.
  std::string bad64 = b64;
  const std::size_t pts = bad64.find('\n', bad64.find("Name=\"Points\"")) + 5;
  bad64[pts] = '*';
  spit(d / "bad64.vtu", bad64);
  EXPECT_NE(vtu_error(d / "bad64.vtu").find("expected A-Z a-z 0-9 + / ="), std::string::npos);

  // Bad magic: not XML, and XML that is not a VTKFile.
  spit(d / "magic.vtu", "PK\x03\x04 not a vtu");
  vtu_error(d / "magic.vtu");
  spit(d / "root.vtu", "<?xml version=\"1.0\"?><Mesh/>");
  EXPECT_NE(vtu_error(d / "root.vtu").find("expected <VTKFile>"), std::string::npos);

  // Unknown compressor.
  std::string lz4 = raw;
  lz4.replace(lz4.find("vtkZLibDataCompressor"), 21, "vtkLZ4DataCompressor");
  spit(d / "lz4.vtu", lz4);
  EXPECT_NE(vtu_error(d / "lz4.vtu").find("VTKFile.compressor"), std::string::npos);

  // Wrong sizes: one point more than the arrays hold.
  std::string more = ascii;
  more.replace(more.find("NumberOfPoints=\"5\""), 18, "NumberOfPoints=\"6\"");
  spit(d / "sizes.vtu", more);
  EXPECT_NE(vtu_error(d / "sizes.vtu").find("Points: wrong size: 15 values (expected 3 x NumberOfPoints = 18)"),
            std::string::npos);

  // Out-of-range connectivity.
  TetMesh far = t;
  far.T(1, 3) = 5;
  write_vtu(d / "far.vtu", far);
  EXPECT_NE(vtu_error(d / "far.vtu").find("cell 1: connectivity refers to point 5 (expected 0 <= index < 5"),
            std::string::npos);
  fs::remove_all(d);
}

TEST(MeshIo, BigEndianBinaryVtu) {
  // Built by hand: every header word and value most significant byte first.
  const fs::path d = temp_dir("vtu_be");
  const TetMesh t = two_tets();
  auto be = [](std::vector<std::uint8_t>& out, std::uint64_t bits, int n) {
    for (int i = n - 1; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  };
  auto array = [&](const std::string& attrs, const std::vector<std::uint8_t>& data) {
    std::vector<std::uint8_t> header;
    be(header, data.size(), 8);  // header_type UInt64
    return "<DataArray " + attrs + " format=\"binary\">" + vtk::encode_base64(header.data(), header.size()) +
           vtk::encode_base64(data.data(), data.size()) + "</DataArray>\n";
  };
  std::vector<std::uint8_t> xyz, conn, offsets, types;
  for (int i = 0; i < t.num_nodes(); ++i)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t bits;
      std::memcpy(&bits, &t.V(i, k), 8);
      be(xyz, bits, 8);
    }
  for (int e = 0; e < t.num_tets(); ++e) {
    for (int k = 0; k < 4; ++k) be(conn, t.T(e, k), 2);
    be(offsets, 4 * (e + 1), 4);
    be(types, 10, 2);
  }
  spit(d / "be.vtu", "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"BigEndian\" header_type=\"UInt64\">"
                     "<UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"2\"><Points>" +
                         array("type=\"Float64\" NumberOfComponents=\"3\"", xyz) + "</Points><Cells>" +
                         array("type=\"UInt16\" Name=\"connectivity\"", conn) +
                         array("type=\"Int32\" Name=\"offsets\"", offsets) +
                         array("type=\"Int16\" Name=\"types\"", types) +
                         "</Cells></Piece></UnstructuredGrid></VTKFile>");
  const TetMesh r = read_vtu(d / "be.vtu");
  EXPECT_EQ(r.V, t.V);
  EXPECT_EQ(r.T, t.T);
  fs::remove_all(d);
}

TEST(MeshIo, Base64DecoderTakesSeparatelyPaddedRuns) {
  // "ab" and "c" encoded on their own ("YWI=" "Yw==") decode to "abc", as VTK writes header and
  // data; one run "YWJj" gives the same.
  const auto two = vtk::decode_base64("YWI=Yw==", "f", "x");
  const auto one = vtk::decode_base64("YW Jj\n", "f", "x");
  EXPECT_EQ(std::string(two.begin(), two.end()), "abc");
  EXPECT_EQ(std::string(one.begin(), one.end()), "abc");
  EXPECT_THROW(vtk::decode_base64("YWJ", "f", "x"), InputError);
  EXPECT_THROW(vtk::decode_base64("Y=Jj", "f", "x"), InputError);
  const std::uint8_t bytes[] = {0, 1, 2, 250, 251};
  for (std::size_t n = 0; n <= 5; ++n) {
    const auto back = vtk::decode_base64(vtk::encode_base64(bytes, n), "f", "x");
    EXPECT_EQ(back, std::vector<std::uint8_t>(bytes, bytes + n));
  }
}

namespace {
// Signs of the tets' volumes: (positive, negative, zero).
std::array<int, 3> orientation_counts(const TetMesh& m) {
  std::array<int, 3> c{0, 0, 0};
  for (int t = 0; t < m.num_tets(); ++t) {
    const double v = tet_signed_volume(m.V.row(m.T(t, 0)), m.V.row(m.T(t, 1)), m.V.row(m.T(t, 2)), m.V.row(m.T(t, 3)));
    c[v > 0 ? 0 : v < 0 ? 1 : 2]++;
  }
  return c;
}
}  // namespace

TEST(MeshIo, ReadsOpenSnLzmaAppendedVtu) {
  const fs::path f = kExternal + "opensn_gmsh_all_tets_lzma_appended.vtu";
  if (!fs::exists(f)) GTEST_SKIP() << f << " is absent (shared/data/external not beside the repo)";
  std::map<std::string, std::vector<double>> fields;
  VtuReadInfo info;
  const TetMesh m = read_vtu(f, &fields, &info);
  EXPECT_EQ(m.num_nodes(), 2566);
  EXPECT_EQ(m.num_tets(), 11512);
  EXPECT_EQ(info.skipped_cells, 2674 + 168 + 8);
  EXPECT_EQ(info.skipped_by_type, (std::map<int, int>{{1, 8}, {3, 168}, {5, 2674}}));
  ASSERT_TRUE(fields.count("BlockID"));
  EXPECT_EQ(fields["BlockID"].size(), 11512u);
  EXPECT_EQ(orientation_counts(m), (std::array<int, 3>{11512, 0, 0}));
}

TEST(MeshIo, ReadsMeshioZlibBase64Vtu) {
  const fs::path f = kExternal + "simfempy_mesh_tets_zlib_base64.vtu";
  if (!fs::exists(f)) GTEST_SKIP() << f << " is absent (shared/data/external not beside the repo)";
  VtuReadInfo info;
  const TetMesh m = read_vtu(f, nullptr, &info);
  EXPECT_EQ(m.num_nodes(), 2604);
  EXPECT_EQ(m.num_tets(), 10154);
  EXPECT_EQ(info.skipped_cells, 0);
  const auto c = orientation_counts(m);
  EXPECT_EQ(c[2], 0);  // no flat tet; read_vtu keeps the file's orientation
  EXPECT_EQ(c[0] + c[1], 10154);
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
