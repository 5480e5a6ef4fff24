// Wraps: shared triangulation, nesting with the minimum thickness, no self-intersections,
// containment of their surfaces; on the template and on an anisotropically scaled head.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/mesh_io.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using lhm::HeadModel;

namespace {

const HeadModel& geometry() {
  static const HeadModel m = [] {
    HeadModel h;
    lhm::TemplateOptions o;
    o.skin_edge_mm = 4.0;  // coarser skin keeps this test fast
    lhm::build_template_geometry(h, o);
    return h;
  }();
  return m;
}

void scale(TriMesh& m, const Eigen::Vector3d& s) {
  for (int v = 0; v < m.num_vertices(); ++v) m.V.row(v) = m.V.row(v).cwiseProduct(s.transpose());
}

// Radial gap along the wrap's directions from the wrap centre (the same for all wraps).
double min_radial_gap(const TriMesh& inner, const TriMesh& outer) {
  double g = 1e300;
  for (int v = 0; v < inner.num_vertices(); ++v)
    g = std::min(g, (outer.V.row(v) - inner.V.row(v)).norm());
  return g;
}

void check_wraps(const HeadModel& h, double t, bool level4) {
  const TriMesh* w[3] = {&h.skull_wrap, &h.muscle_wrap, &h.skin_wrap};
  for (const TriMesh* m : w) {
    EXPECT_EQ(m->F, h.skull_wrap.F);
    EXPECT_NO_THROW(validate_closed_manifold(*m, "wrap"));
    EXPECT_EQ(lhm::count_self_intersections(*m), 0);
    EXPECT_GT(enclosed_volume(*m), 0.0);
    for (int f = 0; f < m->num_faces(); ++f) {
      // Positive orientation of every face seen from the wrap centre's side: normals outward.
      const Eigen::Vector3d a = m->V.row(m->F(f, 0)), b = m->V.row(m->F(f, 1)),
                            c = m->V.row(m->F(f, 2));
      const Eigen::Vector3d n = (b - a).cross(c - a);
      ASSERT_GT(n.dot(a - h.skull_wrap.V.colwise().mean().transpose()), -1e-9 * n.norm() * a.norm());
    }
  }
  // Nesting: inner vertices inside the outer wrap, no crossings, thickness >= t.
  for (int k = 0; k < 2; ++k) {
    const lhm::SurfaceQuery outer(*w[k + 1]), inner(*w[k]);
    EXPECT_FALSE(lhm::surfaces_intersect(*w[k], *w[k + 1]));
    for (int v = 0; v < w[k]->num_vertices(); ++v) {
      ASSERT_TRUE(outer.inside(w[k]->V.row(v)));
      ASSERT_GE(outer.distance(w[k]->V.row(v)), t) << "wrap " << k << " vertex " << v;
      ASSERT_GE(inner.distance(w[k + 1]->V.row(v)), t) << "wrap " << k + 1 << " vertex " << v;
    }
    EXPECT_GE(min_radial_gap(*w[k], *w[k + 1]), t);
  }
  // Surfaces inside their wraps.
  EXPECT_FALSE(lhm::surfaces_intersect(h.skin, h.skin_wrap));
  EXPECT_FALSE(lhm::surfaces_intersect(h.muscles, h.muscle_wrap));
  const lhm::SurfaceQuery sw(h.skin_wrap), bw(h.skull_wrap), mw(h.muscle_wrap);
  for (int v = 0; v < h.skin.num_vertices(); v += 5) ASSERT_TRUE(sw.inside(h.skin.V.row(v)));
  // Skin inside the skull wrap only where it is hidden (eye sockets behind the eyeballs): a few
  // percent, none of it on the lips.
  int skin_in = 0;
  for (int v = 0; v < h.skin.num_vertices(); ++v) skin_in += bw.inside(h.skin.V.row(v));
  EXPECT_LT(skin_in, h.skin.num_vertices() / 20);
  if (level4) {
    // The skull wrap keeps below the visible skin, so a little bone next to thin skin (nose sides,
    // orbit rims, the chin) may poke out: a few percent of the skull vertices, by up to ~1 cm at
    // level 4 (template version 2: 6.3 mm with the default 3 mm skin). Version 3's nasal bones
    // reach y = -24 under the rhinion's ~4 mm of skin and their tip pokes out most: 12.35 mm here
    // (4 mm skin), 12.49 mm with the default skin (2026-12-21; 10.80 with the former bone-box wrap
    // centre, the figure follows the wrap's faces over the nose). Level-3 wraps (8 degree faces) are too coarse
    // for this (DESIGN: use level >= 4): there only the skin side is checked.
    int bone_out = 0, deepest = -1;
    double bone_depth = 0.0;
    for (int v = 0; v < h.skull.num_vertices(); ++v) {
      if (bw.inside(h.skull.V.row(v))) continue;
      ++bone_out;
      const double d = bw.distance(h.skull.V.row(v));
      if (d > bone_depth) bone_depth = d, deepest = v;
    }
    if (deepest >= 0)
      std::printf("bone outside the skull wrap: %d of %d vertices, deepest %.2f mm at (%.1f, %.1f, %.1f), part %d\n", bone_out,
                  h.skull.num_vertices(), bone_depth, h.skull.V(deepest, 0), h.skull.V(deepest, 1), h.skull.V(deepest, 2),
                  h.skull_part(deepest));
    EXPECT_LT(bone_out, h.skull.num_vertices() / 30);
    EXPECT_LT(bone_depth, 13.0);
  }
  for (int v = 0; v < h.muscles.num_vertices(); v += 5) ASSERT_TRUE(mw.inside(h.muscles.V.row(v)));
  // Parts: cranium and mandible only, both present.
  ASSERT_EQ(h.skull_wrap_part.size(), h.skull_wrap.num_vertices());
  int mand = 0;
  for (int i = 0; i < h.skull_wrap_part.size(); ++i) {
    EXPECT_TRUE(h.skull_wrap_part(i) == lhm::kCranium || h.skull_wrap_part(i) == lhm::kMandible);
    mand += h.skull_wrap_part(i) == lhm::kMandible;
  }
  EXPECT_GT(mand, 20);
  EXPECT_LT(mand, h.skull_wrap.num_vertices() / 2);
}

}  // namespace

TEST(Wraps, TemplateLevel4) {
  HeadModel h = geometry();
  lhm::build_wraps(h, 4, 1.0);
  EXPECT_EQ(h.skin_wrap.num_vertices(), 2562);
  EXPECT_EQ(h.level, 4);
  check_wraps(h, 1.0, true);
}

TEST(Wraps, AnisotropicallyScaledHeads) {
  for (const Eigen::Vector3d s : {Eigen::Vector3d(0.85, 1.15, 1.0), Eigen::Vector3d(1.15, 0.9, 0.85)}) {
    HeadModel h = geometry();
    for (TriMesh* m : {&h.skin, &h.skull, &h.muscles, &h.eyes}) scale(*m, s);
    lhm::build_wraps(h, 3, 1.5);
    check_wraps(h, 1.5, false);
  }
}

TEST(Wraps, Deterministic) {
  HeadModel a = geometry(), b = geometry();
  lhm::build_wraps(a, 3, 1.0);
  lhm::build_wraps(b, 3, 1.0);
  EXPECT_EQ(a.skin_wrap.V, b.skin_wrap.V);
  EXPECT_EQ(a.muscle_wrap.V, b.muscle_wrap.V);
  EXPECT_EQ(a.skull_wrap.V, b.skull_wrap.V);
}
