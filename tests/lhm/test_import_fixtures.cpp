// Writes the small bad rigs of the `softdeca import` bad-input tests (tests/lhm/import.cmake)
// at test time, through the project's own glTF writer: nothing binary is committed.
//   no_targets.glb  a 642-vertex sphere without morph targets
//   nan.glb         the sphere with one NaN coordinate and 52 targets
//   tiny.glb        an octahedron (6 vertices) with 52 targets
//   sphere.glb      a valid sphere with 52 targets (for an unknown --skin-mesh)
//   lm_unknown.json a landmark file naming a landmark the template does not have
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lhm/gltf.hpp"
#include "lhm/icosphere.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;

namespace {
const std::filesystem::path kDir = std::filesystem::path(SOFTDECA_BINARY_DIR) / "test_out/import/bad_rigs";

lhm::Blendshapes shapes(const TriMesh& m) {
  lhm::Blendshapes b;
  for (const auto& n : lhm::arkit_names()) {
    b.names.push_back(n);
    b.deltas.push_back(RowMatX3d::Constant(m.num_vertices(), 3, 1.0));
  }
  return b;
}
TriMesh head_sphere() {
  TriMesh m = lhm::icosphere(3);
  m.V *= 100.0;  // mm: 200 mm tall
  return m;
}
}  // namespace

TEST(ImportFixtures, WriteBadRigs) {
  std::filesystem::create_directories(kDir);
  const TriMesh s = head_sphere();
  lhm::write_rig_glb(kDir / "no_targets.glb", s, lhm::Blendshapes{});
  TriMesh nan = s;
  nan.V(5, 1) = std::nan("");
  lhm::write_rig_glb(kDir / "nan.glb", nan, shapes(nan));
  TriMesh oct;
  oct.V.resize(6, 3);
  oct.V << 100, 0, 0, -100, 0, 0, 0, 100, 0, 0, -100, 0, 0, 0, 100, 0, 0, -100;
  oct.F.resize(8, 3);
  oct.F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  lhm::write_rig_glb(kDir / "tiny.glb", oct, shapes(oct));
  lhm::write_rig_glb(kDir / "sphere.glb", s, shapes(s));
  std::ofstream(kDir / "lm_unknown.json") << R"({"nose_tip": 10, "tip_of_the_nose": 11})";
  for (const char* f : {"no_targets.glb", "nan.glb", "tiny.glb", "sphere.glb", "lm_unknown.json"}) EXPECT_TRUE(std::filesystem::exists(kDir / f)) << f;
}
