// softdeca import's pieces: closing a neck cut, ARKit name mapping (halves, sides, unknown,
// missing), part recognition, the similarity, registration onto a moved copy, and the round
// trip of the template's own skin.glb (skull placement within 1 mm).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "lhm/geometry.hpp"
#include "lhm/gltf.hpp"
#include "lhm/icosphere.hpp"
#include "lhm/import.hpp"
#include "lhm/registration.hpp"
#include "lhm/rig.hpp"
#include "template_fixture.hpp"

using namespace softdeca;

namespace {

/// Unit icosphere (level 3) scaled to radius r about c.
TriMesh sphere(double r, const Eigen::Vector3d& c = Eigen::Vector3d::Zero(), int level = 3) {
  TriMesh m = lhm::icosphere(level);
  m.V *= r;
  m.V.rowwise() += c.transpose();
  return m;
}

/// `m` without the faces whose centroid lies below y = cut (an open "neck").
TriMesh cut_below(const TriMesh& m, double cut) {
  TriMesh out = m;
  int k = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const double y = (m.V(m.F(f, 0), 1) + m.V(m.F(f, 1), 1) + m.V(m.F(f, 2), 1)) / 3.0;
    if (y >= cut) out.F.row(k++) = m.F.row(f);
  }
  out.F.conservativeResize(k, 3);
  // Drop the vertices no face uses any more.
  std::vector<int> index(m.num_vertices(), -1);
  int n = 0;
  for (int f = 0; f < k; ++f)
    for (int c = 0; c < 3; ++c)
      if (index[out.F(f, c)] < 0) index[out.F(f, c)] = n++;
  RowMatX3d V(n, 3);
  for (int v = 0; v < m.num_vertices(); ++v)
    if (index[v] >= 0) V.row(index[v]) = m.V.row(v);
  for (int f = 0; f < k; ++f)
    for (int c = 0; c < 3; ++c) out.F(f, c) = index[out.F(f, c)];
  out.V = V;
  return out;
}

lhm::RigPart part(const std::string& name, const TriMesh& m, const std::vector<std::string>& targets) {
  lhm::RigPart p;
  p.name = name;
  p.mesh = m;
  p.target_names = targets;
  for (std::size_t t = 0; t < targets.size(); ++t) p.deltas.push_back(RowMatX3d::Constant(m.num_vertices(), 3, 0.001 * (t + 1)));
  return p;
}

}  // namespace

TEST(Import, CloseBoundaryLoopsGivesAClosedOutwardSurface) {
  const TriMesh open = cut_below(sphere(100), -60);
  int loops = 0;
  const TriMesh closed = lhm::close_boundary_loops(open, &loops);
  EXPECT_EQ(loops, 1);
  EXPECT_EQ(closed.num_vertices(), open.num_vertices() + 1);
  EXPECT_NO_THROW(validate_closed_manifold(closed, "closed", "skin"));
  EXPECT_GT(enclosed_volume(closed), 0.0);
  EXPECT_EQ(lhm::count_self_intersections(closed), 0);
  int none = -1;
  const TriMesh same = lhm::close_boundary_loops(sphere(100), &none);
  EXPECT_EQ(none, 0);
}

TEST(Import, NamesMapOntoArkitWithHalvesSidesUnknownAndMissing) {
  lhm::SourceRig rig;
  rig.file = "synthetic.glb";
  rig.format = "gltf";
  rig.default_units = "m";
  // metres: a 0.2 m skin, two 12 mm eyeballs, teeth
  rig.parts.push_back(part("teeth", sphere(0.01, {0, -0.03, 0.07}, 2), {"jawOpen"}));
  rig.parts.push_back(part("head_skin", sphere(0.1), {"browInnerUp_L", "browInnerUp_R", "eyeBlink_L", "EyeBlinkRight",
                                                       "JawOpen", "mouthSmile_L", "fooBar", "jawOpen"}));
  rig.parts.push_back(part("eyeball_left", sphere(0.012, {0.032, 0.036, 0.084}, 2), {}));
  rig.parts.push_back(part("eyeball_right", sphere(0.012, {-0.032, 0.036, 0.084}, 2), {}));
  const lhm::PreparedRig p = lhm::prepare_rig(rig, {});
  EXPECT_EQ(p.report["skin"]["mesh"], "head_skin");
  EXPECT_NEAR(bbox_extent(p.skin.V).y(), 200.0, 1e-6);
  ASSERT_EQ(p.blendshapes.deltas.size(), 52u);
  const auto delta = [&](const char* n) { return p.blendshapes.deltas[lhm::arkit_index(n)](0, 0); };
  EXPECT_NEAR(delta("browInnerUp"), 1.0 + 2.0, 1e-9);  // halves summed (mm)
  EXPECT_NEAR(delta("eyeBlinkLeft"), 3.0, 1e-9);
  EXPECT_NEAR(delta("eyeBlinkRight"), 4.0, 1e-9);
  EXPECT_NEAR(delta("jawOpen"), 5.0, 1e-9);            // the first of two spellings
  EXPECT_NEAR(delta("mouthSmileRight"), 0.0, 1e-12);   // missing: zero
  EXPECT_EQ(p.report["shapes"]["unknown_ignored"], Json::array({"fooBar"}));
  EXPECT_EQ(p.report["shapes"]["duplicates_ignored"], Json::array({"jawOpen"}));
  EXPECT_EQ(p.report["shapes"]["mapped"], 5);
  EXPECT_EQ(p.report["shapes"]["missing_zero"].size(), 47u);
  EXPECT_EQ(p.eyes.num_vertices(), 2 * lhm::icosphere(2).num_vertices());
  EXPECT_GT(p.eyes.V.row(0).x(), 0.0);  // left (+X) first
  EXPECT_EQ(p.report["parts"][0]["role"], "teeth");
}

TEST(Import, BadRigsAreInputErrors) {
  lhm::SourceRig rig;
  rig.file = "bad.glb";
  rig.default_units = "m";
  rig.parts.push_back(part("skin", sphere(0.1), {}));
  EXPECT_THROW(lhm::prepare_rig(rig, {}), InputError);  // no morph targets
  rig.parts[0] = part("skin", sphere(0.1), {"jawOpen"});
  lhm::ImportOptions o;
  o.skin_mesh = "face";
  EXPECT_THROW(lhm::prepare_rig(rig, o), InputError);  // unknown --skin-mesh
  o = {};
  o.units = "mm";
  EXPECT_THROW(lhm::prepare_rig(rig, o), InputError);  // 0.2 mm tall
  rig.parts[0] = part("skin", sphere(0.1, Eigen::Vector3d::Zero(), 1), {"jawOpen"});
  EXPECT_THROW(lhm::prepare_rig(rig, {}), InputError);  // 42 vertices
}

TEST(Import, SimilarityFromPointsRecoversAKnownOne) {
  RowMatX3d A(4, 3);
  A << 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const RowMatX3d B = ((1.7 * A * R.transpose()).rowwise() + Eigen::RowVector3d(5, -2, 1));
  const Eigen::Matrix4d T = lhm::similarity_from_points(A, B);
  EXPECT_LT((T.topLeftCorner<3, 3>() - 1.7 * R).norm(), 1e-9);
  EXPECT_LT((T.block<3, 1>(0, 3) - Eigen::Vector3d(5, -2, 1)).norm(), 1e-9);
}

TEST(Import, RegistrationFollowsAScaledBumpyCopy) {
  // Source: a sphere of 90 mm; target: a finer, anisotropically scaled, bumpy sphere of ~100 mm.
  const TriMesh src = sphere(90, Eigen::Vector3d::Zero(), 3);
  TriMesh dst = sphere(1, Eigen::Vector3d::Zero(), 4);
  for (int v = 0; v < dst.num_vertices(); ++v) {
    const Eigen::Vector3d u = dst.V.row(v).transpose();
    dst.V.row(v) = ((100.0 + 4.0 * std::sin(3 * u.x()) * std::cos(2 * u.y())) * u).cwiseProduct(Eigen::Vector3d(0.9, 1.1, 1.0)).transpose();
  }
  Json rep;
  const RowMatX3d x = lhm::register_surface(src, dst, {}, {}, nullptr, &rep);
  EXPECT_GT(rep["initial_mean_distance_mm"].get<double>(), 5.0);
  EXPECT_LT(rep["final_mean_distance_mm"].get<double>(), 0.3);
  EXPECT_LT(rep["final_max_distance_mm"].get<double>(), 1.5);
  EXPECT_EQ(x.rows(), src.num_vertices());
}

namespace {
const lhm::HeadModel& small_template() { return fixtures::template_model(2, 1); }
const std::filesystem::path kOut = std::filesystem::path(SOFTDECA_BINARY_DIR) / "test_out/import";
}  // namespace

TEST(Import, ObjFolderRigInCentimetres) {
  const std::filesystem::path dir = kOut / "obj_rig";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const TriMesh neutral = sphere(10.0);  // cm: 200 mm tall
  write_obj(dir / "neutral.obj", neutral);
  TriMesh shape = neutral;
  shape.V.col(1).array() -= 0.5;
  write_obj(dir / "jawOpen.obj", shape);
  write_obj(dir / "eyeBlink_L.obj", shape);
  write_obj(dir / "notAShape.obj", shape);
  const lhm::SourceRig rig = lhm::read_source_rig(dir);
  EXPECT_EQ(rig.format, "obj-folder");
  lhm::ImportOptions o;
  o.units = "cm";
  const lhm::PreparedRig p = lhm::prepare_rig(rig, o);
  EXPECT_NEAR(bbox_extent(p.skin.V).y(), 200.0, 1e-4);
  EXPECT_EQ(p.report["shapes"]["mapped"], 2);
  EXPECT_EQ(p.report["shapes"]["unknown_ignored"], Json::array({"notAShape"}));
  EXPECT_NEAR(p.blendshapes.deltas[lhm::arkit_index("jawOpen")](0, 1), -5.0, 1e-4);  // 0.5 cm
  EXPECT_THROW(lhm::prepare_rig(rig, {}), InputError);  // mm by default: 20 mm tall
  write_obj(dir / "mouthClose.obj", sphere(10.0, Eigen::Vector3d::Zero(), 2));
  EXPECT_THROW(lhm::read_source_rig(dir), InputError);  // vertex count differs
}

TEST(Import, LandmarkFileNamesAndRanges) {
  std::filesystem::create_directories(kOut);
  const auto write = [&](const char* name, const char* text) {
    std::ofstream(kOut / name) << text;
    return kOut / name;
  };
  const auto good = lhm::read_landmark_file(write("lm_good.json", R"({"nose_tip": 4841, "chin": 8})"), small_template(), 14062);
  ASSERT_EQ(good.size(), 2u);
  EXPECT_EQ(good[0].first, "nose_tip");
  EXPECT_EQ(good[0].second, 4841);
  EXPECT_THROW(lhm::read_landmark_file(write("lm_name.json", R"({"nosetip": 1})"), small_template(), 100), InputError);
  EXPECT_THROW(lhm::read_landmark_file(write("lm_range.json", R"({"chin": 100})"), small_template(), 100), InputError);
  EXPECT_THROW(lhm::read_landmark_file(write("lm_array.json", R"([1, 2])"), small_template(), 100), InputError);
}

TEST(Import, RoundTripOfTheTemplatesOwnSkinGlb) {
  const lhm::HeadModel& tmpl = small_template();
  const std::filesystem::path dir = kOut / "round_trip";
  std::filesystem::create_directories(dir);
  lhm::write_rig_glb(dir / "skin.glb", tmpl.skin, tmpl.blendshapes);
  const lhm::PreparedRig rig = lhm::prepare_rig(lhm::read_source_rig(dir / "skin.glb"), {});
  EXPECT_EQ(rig.report["shapes"]["mapped"], 52);
  Json rep;
  const lhm::HeadModel m = lhm::import_model(tmpl, rig, {}, {}, "round_trip", &rep);
  ASSERT_EQ(m.skull.num_vertices(), tmpl.skull.num_vertices());
  const Eigen::VectorXd d = (m.skull.V - tmpl.skull.V).rowwise().norm();
  const Eigen::RowVector3d shift = m.skull.V.colwise().mean() - tmpl.skull.V.colwise().mean();
  std::printf("round trip: skull vertices moved mean %.3f mm, max %.3f mm; centroid shift %.3f mm; registration mean %.4f mm\n",
              d.mean(), d.maxCoeff(), shift.norm(), rep["registration"]["final_mean_distance_mm"].get<double>());
  EXPECT_LT(shift.norm(), 1.0);
  EXPECT_LT(d.mean(), 1.0);
  EXPECT_EQ(m.skin.num_vertices(), tmpl.skin.num_vertices());
  EXPECT_LT((m.jaw_pivot - tmpl.jaw_pivot).norm(), 1.0);
  const Json c = lhm::check_model(m);
  EXPECT_TRUE(c["ok"].get<bool>()) << c["problems"].dump();
}
