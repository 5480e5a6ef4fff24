// The procedural ARKit rig on the template: names, magnitudes, sides, jaw and lid conventions,
// and no self-intersections at weight 1.
#include <gtest/gtest.h>

#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rig.hpp"

using namespace softdeca;
using V3 = Eigen::Vector3d;

namespace {
const lhm::HeadModel& rigged() {
  static const lhm::HeadModel m = [] {
    lhm::HeadModel h;
    lhm::TemplateOptions opt;
    opt.level = 2;
    lhm::build_template_geometry(h, opt);
    lhm::build_template_blendshapes(h);
    return h;
  }();
  return m;
}
int lm(const lhm::HeadModel& m, const std::string& n) {
  for (const auto& l : m.landmarks)
    if (l.name == n) return l.skin_vertex;
  ADD_FAILURE() << "no landmark " << n;
  return 0;
}
const RowMatX3d& delta(const char* name) { return rigged().blendshapes.deltas.at(lhm::arkit_index(name)); }
}  // namespace

TEST(Blendshapes, FiftyTwoNamedFiniteShapes) {
  const auto& b = rigged().blendshapes;
  ASSERT_EQ(b.names.size(), 52u);
  ASSERT_EQ(b.deltas.size(), 52u);
  for (int i = 0; i < 52; ++i) {
    EXPECT_EQ(b.names[i], lhm::arkit_names()[i]);
    ASSERT_EQ(b.deltas[i].rows(), rigged().skin.V.rows());
    EXPECT_TRUE(b.deltas[i].allFinite());
    const double mx = b.deltas[i].rowwise().norm().maxCoeff();
    EXPECT_GT(mx, 0.5) << b.names[i] << " barely moves";
    EXPECT_LT(mx, 45.0) << b.names[i] << " moves implausibly far";
  }
}

TEST(Blendshapes, NoSelfIntersectionsAtWeightOne) {
  const auto& m = rigged();
  ASSERT_EQ(lhm::count_self_intersections(m.skin), 0);
  for (int i = 0; i < 52; ++i) {
    TriMesh s = m.skin;
    s.V += m.blendshapes.deltas[i];
    // mouthClose is defined relative to jawOpen (ARKit): check it on top of an open jaw.
    if (m.blendshapes.names[i] == "mouthClose") s.V += delta("jawOpen");
    EXPECT_EQ(lhm::count_self_intersections(s), 0) << m.blendshapes.names[i];
  }
}

TEST(Blendshapes, LeftShapesStayOnTheLeft) {
  const auto& m = rigged();
  for (int i = 0; i < 52; ++i) {
    const std::string& n = m.blendshapes.names[i];
    const bool left = n.size() > 4 && n.compare(n.size() - 4, 4, "Left") == 0;
    const bool right = n.size() > 5 && n.compare(n.size() - 5, 5, "Right") == 0;
    if ((!left && !right) || n.rfind("jaw", 0) == 0 || n == "mouthLeft" || n == "mouthRight") continue;
    double far_side = 0;
    for (int v = 0; v < m.skin.num_vertices(); ++v)
      if ((left && m.skin.V(v, 0) < -12.0) || (right && m.skin.V(v, 0) > 12.0))
        far_side = std::max(far_side, m.blendshapes.deltas[i].row(v).norm());
    EXPECT_LT(far_side, 1e-9) << n << " moves the other side of the face";
  }
}

TEST(Blendshapes, JawOpenRotatesTheChinDownAndLeavesTheForeheadAlone) {
  const auto& m = rigged();
  const V3 chin = m.skin.V.row(lm(m, "chin")).transpose();
  const V3 d = delta("jawOpen").row(lm(m, "chin")).transpose();
  const V3 expect = Eigen::AngleAxisd(lhm::kJawOpenRadians, m.jaw_axis) * (chin - m.jaw_pivot) + m.jaw_pivot - chin;
  const V3 expect_neg = Eigen::AngleAxisd(-lhm::kJawOpenRadians, m.jaw_axis) * (chin - m.jaw_pivot) + m.jaw_pivot - chin;
  EXPECT_LT(std::min((d - expect).norm(), (d - expect_neg).norm()), 1e-6) << "chin follows the rigid mandible rotation";
  EXPECT_LT(d.y(), -10.0);
  EXPECT_LT(delta("jawOpen").row(lm(m, "forehead")).norm(), 1e-9);
  EXPECT_LT(delta("jawOpen").row(lm(m, "nose_tip")).norm(), 1e-9);
  EXPECT_LT(delta("jawOpen").row(lm(m, "upper_lip")).norm(), 0.5);
  // The mandible transform says the same.
  std::array<double, 52> w{};
  w[lhm::arkit_index("jawOpen")] = 1;
  EXPECT_LT((lhm::mandible_transform(m, w) * chin - (chin + d)).norm(), 1e-6);
  EXPECT_TRUE(lhm::mandible_transform(m, {}).isApprox(Eigen::Isometry3d::Identity()));
  // jawOpen + mouthClose: the lips are back together.
  const int ll = lm(m, "lower_lip");
  EXPECT_LT((delta("jawOpen").row(ll) + delta("mouthClose").row(ll)).norm(), 1.0);
}

TEST(Blendshapes, SmileLiftsTheCornerBlinkClosesTheLid) {
  const auto& m = rigged();
  const RowMatX3d& s = delta("mouthSmileLeft");
  const Eigen::RowVector3d c = s.row(lm(m, "mouth_corner_L"));
  EXPECT_GT(c.norm(), 6.0);
  EXPECT_LT(c.norm(), 14.0);
  EXPECT_GT(c.y(), 3.0);
  EXPECT_GT(c.x(), 0.0);
  EXPECT_LT(delta("mouthSmileLeft").row(lm(m, "mouth_corner_R")).norm(), 1e-9);
  // Blink: the opening of each eye (the gap in angle about the eyeball centre between the lid
  // margins, over the pupil column of skin vertices) shrinks to under a quarter.
  const auto eyes = lhm::eyeball_centres(m);
  auto gap = [&](const RowMatX3d& V, const V3& e) {
    double up = 1e9, lo = -1e9;
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const V3 r = V.row(v).transpose() - e;
      if (std::abs(r.x()) > 3.0 || r.z() <= 0 || r.norm() > 30.0) continue;
      const double psi = std::atan2(r.y(), r.z());
      if (psi > 0) up = std::min(up, psi);
      else lo = std::max(lo, psi);
    }
    return up - lo;
  };
  for (int s = 0; s < 2; ++s) {
    const RowMatX3d closed = m.skin.V + delta(s == 0 ? "eyeBlinkLeft" : "eyeBlinkRight");
    const double before = gap(m.skin.V, eyes[s]), after = gap(closed, eyes[s]);
    EXPECT_GT(before, 0.2);
    EXPECT_LT(after, 0.25 * before) << "eye " << s;
    EXPECT_GT(after, 0.0) << "lids must not cross";
  }
}

TEST(Blendshapes, LinearRigSumsWeightedDeltas) {
  const auto& m = rigged();
  std::array<double, 52> w{};
  w[lhm::arkit_index("jawOpen")] = 0.6;
  w[lhm::arkit_index("mouthSmileLeft")] = 1.0;
  const RowMatX3d x = lhm::linear_rig(m, w);
  const RowMatX3d expect = m.skin.V + 0.6 * delta("jawOpen") + delta("mouthSmileLeft");
  EXPECT_LT((x - expect).cwiseAbs().maxCoeff(), 1e-12);
  // All weights zero: no delta is added, so the result is the rest skin bit for bit.
  EXPECT_TRUE(lhm::linear_rig(m, {}) == m.skin.V);
}

