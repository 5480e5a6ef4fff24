// Gmsh 2.2 / 4.1 readers, box generator, mesh scenes.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "fem/fem_mesh.hpp"
#include "fem/scene.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
const std::string kData = std::string(SOFTDECA_SOURCE_DIR) + "/tests/fem/data/";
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
