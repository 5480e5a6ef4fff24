#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lhm/gltf.hpp"
#include "lhm/icosphere.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;

TEST(Gltf, RoundTripKeepsTheFiftyTwoTargetsInMetres) {
  TriMesh skin = lhm::icosphere(3);
  skin.V *= 100.0;  // mm
  lhm::Blendshapes rig;
  for (int i = 0; i < 52; ++i) {
    rig.names.push_back(lhm::arkit_names()[i]);
    RowMatX3d D = RowMatX3d::Zero(skin.V.rows(), 3);
    for (Eigen::Index v = 0; v < D.rows(); ++v) D(v, i % 3) = 0.1 * i + 0.01 * skin.V(v, (i + 1) % 3);
    rig.deltas.push_back(D);
  }
  const auto path = std::filesystem::temp_directory_path() / "softdeca_test_rig.glb";
  lhm::write_rig_glb(path, skin, rig);
  const lhm::GltfRig back = lhm::read_rig_gltf(path);
  ASSERT_EQ(back.mesh.V.rows(), skin.V.rows());
  EXPECT_TRUE(back.mesh.F == skin.F);
  EXPECT_LT((back.mesh.V - skin.V).cwiseAbs().maxCoeff(), 1e-4);  // float32 metres
  ASSERT_EQ(back.targets.names.size(), 52u);
  for (int i = 0; i < 52; ++i) {
    EXPECT_EQ(back.targets.names[i], lhm::arkit_names()[i]);
    EXPECT_LT((back.targets.deltas[i] - rig.deltas[i]).cwiseAbs().maxCoeff(), 1e-4);
  }
  std::filesystem::remove(path);
}

TEST(Gltf, FileIsInMetres) {
  TriMesh skin = lhm::icosphere(1);
  skin.V *= 100.0;
  const auto path = std::filesystem::temp_directory_path() / "softdeca_test_m.glb";
  lhm::write_rig_glb(path, skin, {});
  // Read the raw file's JSON chunk: POSITION max must be 0.1 (metres), not 100.
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  EXPECT_NE(bytes.find("\"max\":[0.1"), std::string::npos);
  std::filesystem::remove(path);
}
