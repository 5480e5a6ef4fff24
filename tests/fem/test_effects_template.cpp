// The physics of the optional head effects (gravity, paralysis, weight-change, local-materials)
// on the level-3 template with one layer per tissue (built once per program; activation cached
// in the test's binary folder). Unit checks (finite differences, parsing): test_effects.cpp.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>

#include "core/error.hpp"
#include "fem/activation.hpp"
#include "fem/effects/effect.hpp"
#include "fem/effects/face_regions.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/units.hpp"
#include "lhm/pipeline.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

std::array<double, 52> weights(const char* text) { return lhm::parse_weights(text, "test"); }

std::string fmt(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return b;
}

int landmark_vertex(const lhm::HeadModel& m, const std::string& name) {
  for (const auto& l : m.landmarks)
    if (l.name == name) return l.skin_vertex;
  return -1;
}

/// Mean displacement (#3) of the skin vertices within r mm of a landmark.
Eigen::Vector3d mean_near(const lhm::HeadModel& m, const RowMatX3d& skin, const std::string& landmark, double r = 12.0) {
  const Eigen::Vector3d c = m.skin.V.row(landmark_vertex(m, landmark)).transpose();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int v = 0; v < m.skin.num_vertices(); ++v)
    if ((m.skin.V.row(v).transpose() - c).norm() < r) sum += (skin.row(v) - m.skin.V.row(v)).transpose(), ++n;
  return n ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero();
}

// ---- the effects on the template (level 3, one layer per tissue) ----

class EffectsTemplate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    petsc_ = new PetscSession();
    model_ = &fixtures::template_model(3, 1);
    set_activation_cache_file(std::filesystem::path(SOFTDECA_BINARY_DIR) / "tests" / "fem" / "effects_activation_L3.h5");
  }
  static void TearDownTestSuite() {
    delete petsc_;
  }
  static SampleResult solve(const std::vector<std::string>& effects, const HeadMaterials& m, const char* w = "",
                            HeadSolver** keep = nullptr) {
    auto* s = new HeadSolver(*model_, effects, MPI_COMM_SELF);
    SampleResult r = fem_solve(*s, m, w);
    EXPECT_TRUE(r.stats.converged) << r.stats.snes_reason;
    EXPECT_TRUE(r.stats.valid);
    if (keep) *keep = s;
    else delete s;
    return r;
  }
  /// A solve whose skin is the FEM's alone (the embedding of the nodes), without any detail
  /// layer the solver may add from the rig: these tests measure what the effects do.
  static SampleResult fem_solve(HeadSolver& s, const HeadMaterials& m, const char* w) {
    SampleResult r = s.solve(m, weights(w));
    r.skin = s.skin_from_nodes(s.node_positions());
    return r;
  }
  static PetscSession* petsc_;
  static const lhm::HeadModel* model_;
};
PetscSession* EffectsTemplate::petsc_ = nullptr;
const lhm::HeadModel* EffectsTemplate::model_ = nullptr;

TEST_F(EffectsTemplate, FaceRegionsCoverTheHeadSymmetrically) {
  const FaceRegions r = face_regions(*model_);
  const Json j = r.to_json();
  for (const auto& name : face_region_names()) EXPECT_GT(j[name]["skin_vertices"].get<long long>(), 0) << name;
  const double L = j["cheek_left"]["skin_vertices"].get<double>(), R = j["cheek_right"]["skin_vertices"].get<double>();
  EXPECT_NEAR(L / R, 1.0, 0.1);
  EXPECT_EQ(r.skin[landmark_vertex(*model_, "nose_tip")], face_region_index("nose", "", ""));
  EXPECT_EQ(r.skin[landmark_vertex(*model_, "upper_lip")], face_region_index("lips", "", ""));
  EXPECT_EQ(r.skin[landmark_vertex(*model_, "cheek_L")], face_region_index("cheek_left", "", ""));
}

TEST_F(EffectsTemplate, GravityChangeMovesTheSkinTheExpectedWay) {
  HeadMaterials m;
  // Zero change: the reference gravity leaves the rest state exact.
  const SampleResult rest = solve({"elasticity", "gravity"}, m);
  EXPECT_LT((rest.skin - model_->skin.V).cwiseAbs().maxCoeff(), 1e-9);
  // Lying on the back (g along -Z): the face sinks back and toward the crown.
  m.gravity.acceleration = {0.0, 0.0, -units::kStandardGravity};
  HeadSolver* s = nullptr;
  const SampleResult back = solve({"elasticity", "gravity"}, m, "", &s);
  const Eigen::Vector3d cheek = mean_near(*model_, back.skin, "cheek_L");
  EXPECT_LT(cheek.z(), -0.02) << cheek.transpose();
  EXPECT_GT(cheek.y(), 0.02) << cheek.transpose();
  // Upside down: twice the reference along +Y lifts the face toward the crown.
  m.gravity.acceleration = {0.0, units::kStandardGravity, 0.0};
  const SampleResult down = fem_solve(*s, m, "");
  const Eigen::Vector3d cheek2 = mean_near(*model_, down.skin, "cheek_L");
  std::printf("cheek_L mean displacement: lying on the back %s, upside down %s mm\n", fmt(cheek).c_str(), fmt(cheek2).c_str());
  EXPECT_GT(cheek2.y(), 0.05) << cheek2.transpose();
  EXPECT_GT(cheek2.y(), std::abs(cheek2.z()));
  const Json rep = s->report();
  EXPECT_EQ(rep["gravity"]["seconds"]["frames"].size(), 2u);  // one entry per solve
  delete s;
}

TEST_F(EffectsTemplate, ParalysedSideStaysUnderASmileAndSagsWithGravity) {
  HeadMaterials m;
  const char* smile = "mouthSmileLeft=1, mouthSmileRight=1";
  const SampleResult healthy = solve({"elasticity", "muscles"}, m, smile);
  m.paralysis.side = "left";
  const SampleResult palsy = solve({"elasticity", "muscles", "paralysis"}, m, smile);
  const double moved_L = mean_near(*model_, healthy.skin, "mouth_corner_L").norm();
  const double moved_R = mean_near(*model_, healthy.skin, "mouth_corner_R").norm();
  const double palsy_L = mean_near(*model_, palsy.skin, "mouth_corner_L").norm();
  const double palsy_R = mean_near(*model_, palsy.skin, "mouth_corner_R").norm();
  const Eigen::Vector3d hL = mean_near(*model_, healthy.skin, "mouth_corner_L"), pL = mean_near(*model_, palsy.skin, "mouth_corner_L");
  const Eigen::Vector3d hC = mean_near(*model_, healthy.skin, "cheek_L"), pC = mean_near(*model_, palsy.skin, "cheek_L");
  std::printf("corner L healthy %s palsy %s; cheek L healthy %s palsy %s; corner R %g -> %g\n",
              fmt(hL).c_str(), fmt(pL).c_str(), fmt(hC).c_str(), fmt(pC).c_str(), moved_R, palsy_R);
  ASSERT_GT(moved_L, 0.3);
  EXPECT_LT(palsy_L, 0.1 * moved_L) << palsy_L << " vs " << moved_L;  // (nearly) still
  EXPECT_GT(palsy_R, 0.9 * moved_R);                                    // the right side smiles
  // The paralysed side's own smile: the face stays (nearly) still.
  const SampleResult left_only = solve({"elasticity", "muscles", "paralysis"}, m, "mouthSmileLeft=1");
  const SampleResult left_healthy = solve({"elasticity", "muscles"}, HeadMaterials{}, "mouthSmileLeft=1");
  const double still = (left_only.skin - model_->skin.V).rowwise().norm().maxCoeff();
  const double smiled = (left_healthy.skin - model_->skin.V).rowwise().norm().maxCoeff();
  std::printf("mouthSmileLeft=1: max skin displacement %.3f mm healthy, %.3f mm left paralysed\n", smiled, still);
  EXPECT_LT(still, 0.1 * smiled);
  // With a gravity change (here 2 g upright) the paralysed corner hangs below where it was.
  m.gravity.acceleration = {0.0, -2 * units::kStandardGravity, 0.0};
  const SampleResult sag = solve({"elasticity", "muscles", "paralysis", "gravity"}, m, smile);
  std::printf("paralysed corner height change at 2 g: %.3f mm\n",
              mean_near(*model_, sag.skin, "mouth_corner_L").y() - mean_near(*model_, palsy.skin, "mouth_corner_L").y());
  EXPECT_LT(mean_near(*model_, sag.skin, "mouth_corner_L").y(), mean_near(*model_, palsy.skin, "mouth_corner_L").y() - 0.02);
  // By muscle name: an unknown name is an input error.
  m.paralysis.side = "none";
  m.paralysis.muscles = {"zygomaticus_maximus"};
  HeadSolver s(*model_, {"elasticity", "muscles", "paralysis"}, MPI_COMM_SELF);
  EXPECT_THROW(s.solve(m, weights(smile)), InputError);
  m.paralysis.muscles = {"zygomaticus_major_L"};
  EXPECT_TRUE(s.solve(m, weights(smile)).stats.valid);
  EXPECT_GT(s.report()["paralysis"]["paralysed_tets"].get<long long>(), 0);
}

TEST_F(EffectsTemplate, WeightChangeGrowsTheFatByTheFactor) {
  HeadMaterials m;
  m.weight_change.fat_volume_factor = 1.2;
  HeadSolver* s = nullptr;
  solve({"elasticity", "weight-change"}, m, "", &s);
  const double ratio = s->fat_volume(s->node_positions()) / s->fat_volume(model_->tets.mesh.V);
  std::printf("fat volume ratio at factor 1.2: %.4f\n", ratio);
  EXPECT_NEAR(ratio, 1.2, 0.02 * 1.2);
  m.weight_change.fat_volume_factor = 0.8;
  s->solve(m, weights(""));
  const double shrunk = s->fat_volume(s->node_positions()) / s->fat_volume(model_->tets.mesh.V);
  std::printf("fat volume ratio at factor 0.8: %.4f\n", shrunk);
  EXPECT_NEAR(shrunk, 0.8, 0.02 * 0.8);
  // One region: the left cheek swells outward, the right one much less.
  m.weight_change.fat_volume_factor = 1.0;
  m.weight_change.region_factor = {{"cheek_left", 1.4}};
  const SampleResult r = fem_solve(*s, m, "");
  EXPECT_GT(mean_near(*model_, r.skin, "cheek_L").norm(), 0.1);
  EXPECT_GT(mean_near(*model_, r.skin, "cheek_L").norm(), 3 * mean_near(*model_, r.skin, "cheek_R").norm());
  delete s;
}

TEST_F(EffectsTemplate, StifferRegionSagsLessAndMapsMustFitTheSkin) {
  HeadMaterials m;
  m.gravity.acceleration = {0.0, 0.0, -units::kStandardGravity};  // lying on the back
  const SampleResult plain = solve({"elasticity", "gravity", "local-materials"}, m);
  m.local_materials.youngs_factor = {{"cheek_left", 4.0}};
  HeadSolver* s = nullptr;
  const SampleResult stiff = solve({"elasticity", "gravity", "local-materials"}, m, "", &s);
  const double L = mean_near(*model_, stiff.skin, "cheek_L").norm(), R = mean_near(*model_, stiff.skin, "cheek_R").norm();
  std::printf("lying on the back, left cheek 4x stiffer: cheek sag L %.3f mm, R %.3f mm\n", L, R);
  EXPECT_LT(L, 0.6 * R) << L << " vs " << R;
  EXPECT_NEAR(mean_near(*model_, plain.skin, "cheek_L").norm(), mean_near(*model_, plain.skin, "cheek_R").norm(), 0.1 * R);
  EXPECT_GT(s->report()["local-materials"]["materials"].get<long long>(), 3);
  // A per-vertex map equal to the region factor gives the same result; a short map is an error.
  m.local_materials.youngs_factor.clear();
  const FaceRegions regions = face_regions(*model_);
  auto maps = std::make_shared<LocalMaterialSettings::VertexMaps>();
  maps->youngs.assign(model_->skin.num_vertices(), 1.0);
  for (int v = 0; v < model_->skin.num_vertices(); ++v)
    if (regions.skin[v] == face_region_index("cheek_left", "", "")) maps->youngs[v] = 4.0;
  m.local_materials.maps = maps;
  const SampleResult mapped = fem_solve(*s, m, "");
  EXPECT_LT((mapped.skin - stiff.skin).cwiseAbs().maxCoeff(), 1e-6);
  // The maps' exponent (local_materials.map_scale, sampled per sweep row): a map of 2 at s = 2 is
  // the factor 4 again, and s = 0 is no map.
  auto half_maps = std::make_shared<LocalMaterialSettings::VertexMaps>(*maps);
  for (double& f : half_maps->youngs) f = f == 4.0 ? 2.0 : 1.0;
  m.local_materials.maps = half_maps;
  m.local_materials.map_scale = 2.0;
  EXPECT_LT((fem_solve(*s, m, "").skin - stiff.skin).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(s->report()["local-materials"]["max_multiplier"].get<double>(), 4.0);
  m.local_materials.map_scale = 0.0;
  EXPECT_LT((fem_solve(*s, m, "").skin - plain.skin).cwiseAbs().maxCoeff(), 1e-6);
  m.local_materials.map_scale = 1.0;
  auto short_maps = std::make_shared<LocalMaterialSettings::VertexMaps>(*maps);
  short_maps->youngs.pop_back();
  m.local_materials.maps = short_maps;
  m.local_materials.map_file = "maps.csv";
  EXPECT_THROW(s->solve(m, weights("")), InputError);
  delete s;
}

}  // namespace
