// Identity space (valid skins at +-3 sigma) and fitting the LHM to identities (check_model ok).
#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rbf.hpp"
#include "lhm/rig.hpp"
#include "template_fixture.hpp"

using namespace softdeca;

namespace {
const lhm::HeadModel& tmpl() { return fixtures::template_model(2, 1); }
Eigen::VectorXd single(const std::string& mode, double c) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(lhm::identity_modes().size());
  for (std::size_t k = 0; k < lhm::identity_modes().size(); ++k)
    if (lhm::identity_modes()[k].name == mode) x(k) = c;
  EXPECT_NE(x.cwiseAbs().sum(), 0.0) << "no mode " << mode;
  return x;
}
}  // namespace

TEST(Identity, AtLeastTenDocumentedModes) {
  EXPECT_GE(lhm::identity_mode_names().size(), 10u);
  for (const auto& m : lhm::identity_modes()) {
    EXPECT_GT(m.sigma_mm, 0.0);
    EXPECT_FALSE(m.description.empty());
  }
}

TEST(Identity, SamplingIsDeterministicAndStandardNormal) {
  const auto a = lhm::sample_identities(42, 400), b = lhm::sample_identities(42, 400), c = lhm::sample_identities(43, 1);
  ASSERT_EQ(a.size(), 400u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i] == b[i]);
  EXPECT_FALSE(a[0] == c[0]);
  double sum = 0, sq = 0;
  int n = 0;
  for (const auto& x : a)
    for (Eigen::Index k = 0; k < x.size(); ++k) sum += x(k), sq += x(k) * x(k), ++n;
  EXPECT_NEAR(sum / n, 0.0, 0.06);
  EXPECT_NEAR(sq / n, 1.0, 0.08);
}

TEST(Identity, ThreeSigmaSkinsStayValid) {
  const auto& t = tmpl();
  for (std::size_t k = 0; k < lhm::identity_modes().size(); ++k)
    for (double c : {-3.0, 3.0}) {
      const std::string what = lhm::identity_modes()[k].name + (c > 0 ? " +3" : " -3");
      const TriMesh s = lhm::identity_skin(t, single(lhm::identity_modes()[k].name, c));
      EXPECT_NO_THROW(validate_closed_manifold(s, what, "skin")) << what;
      EXPECT_EQ(lhm::count_self_intersections(s), 0) << what;
      const double moved = (s.V - t.skin.V).rowwise().norm().maxCoeff();
      // Localised modes peak below their nominal sigma between landmarks: at 3 sigma each mode
      // must still move some vertex by more than 1 sigma.
      EXPECT_GT(moved, lhm::identity_modes()[k].sigma_mm) << what << " barely moves";
    }
}

namespace {
// Largest vertex distance between two meshes of one topology (mm).
double max_move(const TriMesh& a, const TriMesh& b) {
  EXPECT_EQ(a.num_vertices(), b.num_vertices());
  return a.num_vertices() == b.num_vertices() ? (a.V - b.V).rowwise().norm().maxCoeff() : 1e300;
}
}  // namespace

// fit_model on the template's own skin: the warp is the identity, so the anatomy changes only by
// the skull placement, which pulls the template's landmark depths halfway to the published means:
// skull, muscles and wraps move by at most the largest of those corrections plus the RBF's
// overshoot between landmarks. Measured at level 2: template version 2 moved 4.18 mm for a
// 3.96 mm correction (subnasale 22.4 -> 18.5; overshoot 0.22). Version 3 (printed below,
// 2026-12-21): largest correction 1.78 mm (lower lids 4.43 -> 6.22), the skull moves up to
// 2.63 mm at (-4.9, -30.3, 79.1), the rim of the nasal aperture, between the rhinion (3.81 ->
// 3.41), nose tip (21.03 -> 22.26) and subnasale (14.65 -> 14.58) placement points, whose
// corrections pull in opposite directions 12-30 mm apart: an overshoot of 0.85 mm. The allowance
// is that overshoot rounded up to 1 mm; the bound still fails if the fit moves the anatomy by
// more than the placement's correction plus it.
TEST(Fit, IdenticalSkinGivesTheTemplateAnatomyBack) {
  const auto& t = tmpl();
  Json report;
  const lhm::HeadModel m = lhm::fit_model(t, t.skin, "self", {}, &report);
  EXPECT_TRUE(m.skin.V == t.skin.V);
  EXPECT_LT(report["fit"]["rbf_centre_residual_mm"].get<double>(), 1e-6);
  // The warp is the identity: the depth the placement starts from is the template's own.
  const lhm::SurfaceQuery bone(t.skull);
  double correction = 0;
  for (const Json& e : report["fit"]["skull_placement"]) {
    const std::string name = e["landmark"].get<std::string>();
    int v = -1;
    for (const auto& l : t.landmarks)
      if (l.name == name) v = l.skin_vertex;
    ASSERT_GE(v, 0) << "the template has no landmark " << name;
    EXPECT_NEAR(e["warped_depth_mm"].get<double>(), bone.distance(t.skin.V.row(v).transpose()), 1e-6) << name;
    correction = std::max(correction, std::abs(e["warped_depth_mm"].get<double>() - e["target_depth_mm"].get<double>()));
  }
  ASSERT_GT(report["fit"]["skull_placement"].size(), 5u);
  const double tolerance = correction + 1.0;
  {
    Eigen::Index v = 0;
    const double moved = (m.skull.V - t.skull.V).rowwise().norm().maxCoeff(&v);
    std::printf("fit on its own skin: largest placement correction %.2f mm, skull moved up to %.2f mm at (%.1f, %.1f, %.1f), part %d\n",
                correction, moved, t.skull.V(v, 0), t.skull.V(v, 1), t.skull.V(v, 2), t.skull_part[v]);
    for (const Json& e : report["fit"]["skull_placement"])
      std::printf("  %s: %.2f -> %.2f mm\n", e["landmark"].get<std::string>().c_str(), e["warped_depth_mm"].get<double>(),
                  e["target_depth_mm"].get<double>());
  }
  EXPECT_LT(max_move(m.skull, t.skull), tolerance);
  EXPECT_LT(max_move(m.muscles, t.muscles), tolerance);
  EXPECT_LT(max_move(m.skull_wrap, t.skull_wrap), tolerance);
  EXPECT_LT(max_move(m.muscle_wrap, t.muscle_wrap), tolerance);
  EXPECT_LT(max_move(m.skin_wrap, t.skin_wrap), tolerance);
  EXPECT_TRUE(m.skull.F == t.skull.F && m.muscles.F == t.muscles.F && m.skin_wrap.F == t.skin_wrap.F);
}

TEST(Fit, MissingLandmarkVertexIsAnInputErrorNamingIt) {
  lhm::HeadModel t = tmpl();
  ASSERT_FALSE(t.landmarks.empty());
  t.landmarks.back().skin_vertex = -1;
  const std::string name = t.landmarks.back().name;
  try {
    lhm::fit_model(t, t.skin, "broken");
    FAIL() << "fit_model accepted landmark " << name << " without a skin vertex";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + name + "'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("landmarks/skin_vertex"), std::string::npos) << e.what();
  }
  EXPECT_THROW(lhm::landmark_tissue_depths(t), InputError);
}

TEST(Fit, FiveIdentitiesIncludingThreeSigmaPassTheChecks) {
  const auto& t = tmpl();
  std::vector<std::pair<std::string, Eigen::VectorXd>> ids = {
      {"head_width+3", single("head_width", 3)},
      {"jaw_width-3", single("jaw_width", -3)},
      {"soft_tissue+3", single("soft_tissue_thickness", 3)},
      {"nose_length+3", single("nose_length", 3)},
      {"chin-3", single("chin_protrusion", -3)},
  };
  const auto random = lhm::sample_identities(11, 2);
  ids.emplace_back("random0", random[0]);
  ids.emplace_back("random1", random[1]);
  for (const auto& [name, c] : ids) {
    const TriMesh skin = lhm::identity_skin(t, c);
    const lhm::HeadModel m = lhm::fit_model(t, skin, name);
    EXPECT_EQ(m.identity, name);
    EXPECT_TRUE(m.skin.V == skin.V);
    const Json report = lhm::check_model(m);
    EXPECT_TRUE(report["ok"].get<bool>()) << name << ": " << report["problems"].dump();
    EXPECT_FALSE(lhm::surfaces_intersect(m.skin, m.skull)) << name;
    EXPECT_FALSE(lhm::surfaces_intersect(m.skin, m.muscles)) << name;
    ASSERT_EQ(m.blendshapes.deltas.size(), 52u);
    // The transferred jaw still opens downward at the chin.
    int chin = -1;
    for (const auto& l : m.landmarks)
      if (l.name == "chin") chin = l.skin_vertex;
    ASSERT_GE(chin, 0) << name << ": no chin landmark";
    ASSERT_LT(chin, m.skin.num_vertices()) << name;
    EXPECT_LT(m.blendshapes.deltas[lhm::arkit_index("jawOpen")](chin, 1), -10.0) << name;
  }
}


// The fitted muscles stay inside the skin without touching it (CGAL's exact surface test, and
// every vertex at the required clearance): was a known gap, long nasalis faces chording under the
// subnasale crease after the skull placement carried the muscles 1-4 mm toward the skin.
TEST(Fit, FittedMusclesClearTheSkin) {
  const lhm::HeadModel& t = tmpl();
  for (const auto& c : lhm::sample_identities(11, 2)) {
    Json report;
    const lhm::HeadModel m = lhm::fit_model(t, lhm::identity_skin(t, c), "random", {}, &report);
    EXPECT_FALSE(lhm::surfaces_intersect(m.skin, m.muscles));
    EXPECT_FALSE(report["fit"]["clearance"]["touches_skin"].get<bool>());
    const lhm::SurfaceQuery skin(m.skin);
    int outside = 0;
    for (int v = 0; v < m.muscles.num_vertices(); ++v) outside += !skin.inside(m.muscles.V.row(v).transpose());
    EXPECT_EQ(outside, 0);
    EXPECT_GE(report["fit"]["clearance"]["muscles_min_mm"].get<double>(),
              report["fit"]["clearance"]["muscle_required_mm"].get<double>() - 1e-9);
  }
}
