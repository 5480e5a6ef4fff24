// Gmsh 2.2 / 4.1 (ASCII and binary) and VTU readers on generated and real third-party files,
// box generator, mesh scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "fem/fem_mesh.hpp"
#include "fem/scene.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
const std::string kData = std::string(SOFTDECA_SOURCE_DIR) + "/tests/fem/data/";
const std::string kExternal = std::string(SOFTDECA_SOURCE_DIR) + "/../shared/data/external/";
namespace fs = std::filesystem;

// The path of a real third-party file, or "" (the caller skips) when shared/ is not beside the repo.
std::string external(const std::string& name) {
  const std::string p = kExternal + name;
  return fs::exists(p) ? p : "";
}
#define REQUIRE_EXTERNAL(var, name)                                                          \
  const std::string var = external(name);                                                    \
  if (var.empty()) GTEST_SKIP() << kExternal << name << " is absent (shared/data/external not beside the repo)"

int count_region(const FemMesh& m, const std::string& name) {
  const auto it = std::find(m.region_names.begin(), m.region_names.end(), name);
  if (it == m.region_names.end()) return -1;
  return static_cast<int>(std::count(m.region.begin(), m.region.end(), static_cast<int>(it - m.region_names.begin())));
}

// read_fem_mesh promises positively oriented tets (orient_tets).
int non_positive_tets(const TetMesh& m) {
  int n = 0;
  for (int t = 0; t < m.num_tets(); ++t)
    n += !(tet_signed_volume(m.V.row(m.T(t, 0)), m.V.row(m.T(t, 1)), m.V.row(m.T(t, 2)), m.V.row(m.T(t, 3))) > 0);
  return n;
}

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Same tets, regions and sets, bit for bit; coordinates bit for bit except in `inexact_nodes`
// nodes, which differ by at most one unit in the last place.
void expect_identical(const FemMesh& a, const FemMesh& b, int inexact_nodes = 0) {
  ASSERT_EQ(a.mesh.V.rows(), b.mesh.V.rows());
  int differ = 0;
  for (int n = 0; n < a.mesh.num_nodes(); ++n) {
    if (std::memcmp(a.mesh.V.row(n).data(), b.mesh.V.row(n).data(), 3 * sizeof(double)) == 0) continue;
    ++differ;
    for (int k = 0; k < 3; ++k)
      EXPECT_LE(std::abs(a.mesh.V(n, k) - b.mesh.V(n, k)), std::numeric_limits<double>::epsilon() * std::abs(b.mesh.V(n, k)))
          << "node " << n;
  }
  EXPECT_EQ(differ, inexact_nodes);
  EXPECT_EQ(a.mesh.T, b.mesh.T);
  EXPECT_EQ(a.region, b.region);
  EXPECT_EQ(a.region_names, b.region_names);
  ASSERT_EQ(a.sets.size(), b.sets.size());
  for (const auto& [name, s] : a.sets) {
    ASSERT_TRUE(b.sets.count(name)) << name;
    EXPECT_EQ(s.nodes, b.sets.at(name).nodes) << name;
    EXPECT_EQ(s.faces, b.sets.at(name).faces) << name;
  }
}
}

TEST(FemMesh, ReadsGmshV2AndV4WithPhysicalGroups) {
  for (const char* f : {"tet_v2.msh", "tet_v4.msh"}) {
    SCOPED_TRACE(f);
    const FemMesh m = read_fem_mesh(kData + f);
    ASSERT_EQ(m.mesh.num_nodes(), 4);
    ASSERT_EQ(m.mesh.num_tets(), 1);
    ASSERT_EQ(m.region_names.size(), 1u);
    EXPECT_EQ(m.region_names[0], "body");
    ASSERT_TRUE(m.sets.count("bottom"));
    EXPECT_EQ(m.sets.at("bottom").nodes, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(m.sets.at("bottom").faces.rows(), 1);
    EXPECT_NEAR(tet_signed_volume(m.mesh.V.row(m.mesh.T(0, 0)), m.mesh.V.row(m.mesh.T(0, 1)),
                                  m.mesh.V.row(m.mesh.T(0, 2)), m.mesh.V.row(m.mesh.T(0, 3))), 1.0 / 6, 1e-15);
  }
}

TEST(FemMesh, MissingFileIsInputError) {
  EXPECT_THROW(read_fem_mesh(kData + "nope.msh"), InputError);
}

TEST(FemMesh, BoxMeshIsConformingAndOriented) {
  const FemMesh m = box_mesh({2, 1, 1}, {4, 2, 3}, 0.3, 2);
  EXPECT_EQ(m.mesh.num_tets(), 6 * 4 * 2 * 3);
  double vol = 0;
  for (int t = 0; t < m.mesh.num_tets(); ++t) {
    const double v = tet_signed_volume(m.mesh.V.row(m.mesh.T(t, 0)), m.mesh.V.row(m.mesh.T(t, 1)),
                                       m.mesh.V.row(m.mesh.T(t, 2)), m.mesh.V.row(m.mesh.T(t, 3)));
    EXPECT_GT(v, 0);
    vol += v;
  }
  EXPECT_NEAR(vol, 2.0, 1e-12);
  // Conforming: the boundary is exactly the box surface (area 10).
  const RowMatX3i B = boundary_faces(m.mesh);
  double area = 0;
  for (int i = 0; i < B.rows(); ++i)
    area += 0.5 * (m.mesh.V.row(B(i, 1)) - m.mesh.V.row(B(i, 0))).cross(m.mesh.V.row(B(i, 2)) - m.mesh.V.row(B(i, 0))).norm();
  EXPECT_NEAR(area, 10.0, 1e-12);
  EXPECT_EQ(m.sets.at("xmin").nodes.size(), 3u * 4u);
  EXPECT_EQ(m.sets.at("xmin").faces.rows(), 2 * 2 * 3);
}

TEST(Scene, ParsesMeshSceneWithRegionMaterial) {
  const auto file = kData + "tet_gravity.toml";
  const MeshScene sc = parse_mesh_scene(load_scene(file), file);
  ASSERT_EQ(sc.region_materials.size(), 1u);
  EXPECT_EQ(sc.region_materials[0].youngs_kpa, 20.0);
  EXPECT_EQ(sc.region_materials[0].poisson, 0.3);
  EXPECT_EQ(sc.gravity.y(), -9810.0);
  ASSERT_EQ(sc.dirichlet.size(), 1u);
}

TEST(Scene, BadInputNamesFileAndField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad_E.toml", "material.youngs_kpa"}, {"bad_nu.toml", "material.poisson"},
      {"bad_nan.toml", "material.youngs_kpa"}, {"bad_model.toml", "material.model"},
      {"bad_set.toml", "dirichlet[1].set"}, {"bad_key.toml", "material.stiffness"},
      {"bad_mesh.toml", "mesh.file"}, {"bad_region.toml", "materials.skin"}};
  for (const auto& [f, field] : cases) {
    try {
      parse_mesh_scene(load_scene(kData + f), kData + f);
      ADD_FAILURE() << f << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << f << ": " << e.what();
      EXPECT_EQ(e.file(), kData + f);
    }
  }
}

TEST(FemMesh, ReadsVtuWithRegionField) {
  const FemMesh box = box_mesh({1, 1, 1}, {2, 2, 2});
  std::vector<double> region(box.mesh.num_tets());
  for (int t = 0; t < box.mesh.num_tets(); ++t) region[t] = t % 2 ? 7 : 3;
  const auto path = std::filesystem::temp_directory_path() / "softdeca_fem_mesh_io.vtu";
  write_vtu(path, box.mesh, {{"region", 1, region}});
  const FemMesh m = read_fem_mesh(path);
  EXPECT_EQ(m.mesh.num_tets(), box.mesh.num_tets());
  EXPECT_EQ(m.region_names.size(), 2u);
  EXPECT_NE(m.region[0], m.region[1]);
  std::filesystem::remove(path);
}

TEST(FemMesh, OpenSnInclusionsInEveryGmshFormat) {
  REQUIRE_EXTERNAL(v41, "opensn_inclusions_v41_ascii.msh");
  REQUIRE_EXTERNAL(v22, "opensn_inclusions_v22_ascii.msh");
  REQUIRE_EXTERNAL(bin, "opensn_inclusions_v41_binary.msh");
  const FemMesh ascii = read_fem_mesh(v41);
  EXPECT_EQ(ascii.mesh.num_nodes(), 2506);
  EXPECT_EQ(ascii.mesh.num_tets(), 10921);
  EXPECT_EQ(count_region(ascii, "domain"), 7521);
  EXPECT_EQ(count_region(ascii, "inclusions"), 3400);
  ASSERT_TRUE(ascii.sets.count("boundary"));
  EXPECT_EQ(ascii.sets.at("boundary").faces.rows(), 2688);
  EXPECT_EQ(non_positive_tets(ascii.mesh), 0);
  // Binary 4.1 is the same mesh through the same physical-group mapping, bit for bit but for
  // one node: Gmsh printed its x = 1.0000000000000002 as "1" in the ASCII file (16 digits).
  expect_identical(read_fem_mesh(bin), ascii, 1);
  const FemMesh old = read_fem_mesh(v22);
  EXPECT_EQ(old.mesh.num_nodes(), 2506);
  EXPECT_EQ(old.mesh.num_tets(), 10921);
  EXPECT_EQ(count_region(old, "domain"), 7521);
  EXPECT_EQ(count_region(old, "inclusions"), 3400);
  EXPECT_EQ(old.sets.at("boundary").faces.rows(), 2688);
  EXPECT_EQ(non_positive_tets(old.mesh), 0);
}

TEST(FemMesh, ScikitFemTwoCubesWithInterface) {
  REQUIRE_EXTERNAL(f, "skfem_cuubat_v41_ascii.msh");
  const FemMesh m = read_fem_mesh(f);
  EXPECT_EQ(m.mesh.num_tets(), 1391);
  EXPECT_EQ(m.region_names, std::vector<std::string>{"both"});
  EXPECT_EQ(non_positive_tets(m.mesh), 0);
  ASSERT_TRUE(m.sets.count("interface"));
  ASSERT_TRUE(m.sets.count("boundary"));
  EXPECT_GT(m.sets.at("interface").faces.rows(), 0);
  for (int n : m.sets.at("interface").nodes) EXPECT_NEAR(m.mesh.V(n, 0), 1.0, 1e-12);
  for (int n : m.sets.at("boundary").nodes) EXPECT_NEAR(m.mesh.V(n, 0), 0.0, 1e-12);
}

TEST(FemMesh, RealVtuFilesGiveOrientedTets) {
  REQUIRE_EXTERNAL(lzma, "opensn_gmsh_all_tets_lzma_appended.vtu");
  REQUIRE_EXTERNAL(zlib, "simfempy_mesh_tets_zlib_base64.vtu");
  const FemMesh a = read_fem_mesh(lzma);
  EXPECT_EQ(a.mesh.num_nodes(), 2566);
  EXPECT_EQ(a.mesh.num_tets(), 11512);
  EXPECT_EQ(a.region_names, std::vector<std::string>{"default"});
  EXPECT_EQ(non_positive_tets(a.mesh), 0);
  const FemMesh b = read_fem_mesh(zlib);
  EXPECT_EQ(b.mesh.num_nodes(), 2604);
  EXPECT_EQ(b.mesh.num_tets(), 10154);
  EXPECT_EQ(non_positive_tets(b.mesh), 0);
}

TEST(FemMesh, MalformedBinaryGmshIsInputError) {
  REQUIRE_EXTERNAL(bin, "opensn_inclusions_v41_binary.msh");
  const std::string bytes = slurp(bin);
  const auto dir = fs::temp_directory_path() / ("softdeca_fem_msh_bad" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto expect_error = [&](const std::string& name, const std::string& content, const std::string& text) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << content;
    try {
      read_fem_mesh(p);
      ADD_FAILURE() << name << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), p);
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  // Cut inside $Nodes.
  expect_error("truncated.msh", bytes.substr(0, bytes.find("$Nodes") + 2000), "file ends inside binary data");
  // The endianness marker is not 1.
  std::string marker = bytes;
  marker[marker.find("4.1 1 8\n") + 8] = 7;
  expect_error("marker.msh", marker, "endianness marker");
  // A corrupt count: $Nodes announces more entity blocks than the file has bytes.
  std::string count = bytes;
  const std::size_t nodes = count.find("$Nodes\n") + 7;
  for (int i = 0; i < 7; ++i) count[nodes + i] = static_cast<char>(0x7f);
  expect_error("count.msh", count, "expected 0 <= count <= file size");
  fs::remove_all(dir);
}

namespace {
// Gmsh 4.1 ASCII -> binary ("4.1 1 8"), in either byte order: each number of $Entities, $Nodes
// and $Elements written with the C type the format gives it (int 4 bytes, size_t 8, double 8).
std::string gmsh41_to_binary(const std::string& ascii, bool big_endian) {
  std::istringstream in(ascii);
  std::string out, tok;
  auto put = [&](std::uint64_t bits, int n) {
    for (int i = 0; i < n; ++i) out += static_cast<char>(bits >> (8 * (big_endian ? n - 1 - i : i)));
  };
  auto i32 = [&] { long x; in >> x; put(static_cast<std::uint32_t>(x), 4); return x; };
  auto u64 = [&] { long x; in >> x; put(static_cast<std::uint64_t>(x), 8); return x; };
  auto f64 = [&] { double x; in >> x; std::uint64_t b; std::memcpy(&b, &x, 8); put(b, 8); };
  while (in >> tok) {
    out += tok + "\n";
    if (tok == "$MeshFormat") {
      std::string v, b, d;
      in >> v >> b >> d;
      out += "4.1 1 8\n";
      put(1, 4);
      out += "\n";
    } else if (tok == "$PhysicalNames") {
      std::string line;
      std::getline(in, line);
      while (std::getline(in, line) && line != "$EndPhysicalNames") out += line + "\n";
      out += "$EndPhysicalNames\n";
    } else if (tok == "$Entities") {
      long count[4];
      for (long& c : count) c = u64();
      for (int dim = 0; dim < 4; ++dim)
        for (long e = 0; e < count[dim]; ++e) {
          i32();
          for (int k = 0; k < (dim ? 6 : 3); ++k) f64();
          for (long n = u64(), k = 0; k < n; ++k) i32();
          if (dim)
            for (long n = u64(), k = 0; k < n; ++k) i32();
        }
      out += "\n";
    } else if (tok == "$Nodes") {
      const long blocks = u64();
      for (int k = 0; k < 3; ++k) u64();
      for (long b = 0; b < blocks; ++b) {
        for (int k = 0; k < 3; ++k) i32();
        const long n = u64();
        for (long k = 0; k < n; ++k) u64();
        for (long k = 0; k < 3 * n; ++k) f64();
      }
      out += "\n";
    } else if (tok == "$Elements") {
      const long blocks = u64();
      for (int k = 0; k < 3; ++k) u64();
      for (long b = 0; b < blocks; ++b) {
        i32();
        i32();
        const long type = i32();
        const long n = u64();
        const int nodes = type == 4 ? 4 : type == 2 ? 3 : type == 1 ? 2 : 1;
        for (long k = 0; k < n * (1 + nodes); ++k) u64();
      }
      out += "\n";
    }
  }
  return out;
}
}  // namespace

TEST(FemMesh, BinaryGmshInBothByteOrdersMatchesAscii) {
  const FemMesh ascii = read_fem_mesh(kData + "tet_v4.msh");
  const auto dir = fs::temp_directory_path() / ("softdeca_fem_msh_bin" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (bool big : {false, true}) {
    SCOPED_TRACE(big ? "big-endian" : "little-endian");
    const std::string p = (dir / "tet.msh").string();
    std::ofstream(p, std::ios::binary) << gmsh41_to_binary(slurp(kData + "tet_v4.msh"), big);
    expect_identical(read_fem_mesh(p), ascii);
  }
  // The real 4.1 ASCII inclusions mesh, converted to big-endian binary, reads back the same.
  if (const std::string f = external("opensn_inclusions_v41_ascii.msh"); !f.empty()) {
    const std::string p = (dir / "inclusions.msh").string();
    std::ofstream(p, std::ios::binary) << gmsh41_to_binary(slurp(f), true);
    expect_identical(read_fem_mesh(p), read_fem_mesh(f));
  }
  fs::remove_all(dir);
}
