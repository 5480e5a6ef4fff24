#include <gtest/gtest.h>

#include <cmath>

#include "lhm/geometry.hpp"
#include "lhm/icosphere.hpp"

using namespace softdeca;

namespace {
TriMesh sphere(double r, const Eigen::Vector3d& c = Eigen::Vector3d::Zero(), int level = 3) {
  TriMesh m = lhm::icosphere(level);
  for (int v = 0; v < m.num_vertices(); ++v) m.V.row(v) = r * m.V.row(v) + c.transpose();
  return m;
}
}  // namespace

TEST(Geometry, SphereQueries) {
  const TriMesh s = sphere(10.0, {1, 2, 3});
  const lhm::SurfaceQuery q(s);
  const Eigen::Vector3d c(1, 2, 3);
  EXPECT_TRUE(q.inside(c));
  EXPECT_TRUE(q.inside(c + Eigen::Vector3d(9.5, 0, 0)));
  EXPECT_FALSE(q.inside(c + Eigen::Vector3d(10.5, 0, 0)));
  EXPECT_FALSE(q.inside(c + Eigen::Vector3d(0, -30, 0)));
  // Inscribed polyhedron: distance from the centre lies between the inradius and 10.
  const double dc = q.distance(c);
  EXPECT_GT(dc, 9.8);
  EXPECT_LE(dc, 10.0 + 1e-9);
  Eigen::Vector3d closest;
  EXPECT_NEAR(q.distance(c + Eigen::Vector3d(0, 0, 25), &closest), 15.0, 1e-6);
  EXPECT_NEAR((closest - c - Eigen::Vector3d(0, 0, 10)).norm(), 0.0, 1e-6);
  EXPECT_LT(q.signed_distance(c), -9.8);
  EXPECT_NEAR(q.signed_distance(c + Eigen::Vector3d(0, 20, 0)), 10.0, 1e-6);
  // Rays from the centre leave after t in (inradius, 10]; from outside, first and last hits.
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, -0.5).normalized();
  const double t = q.ray_hit(c, 2.0 * d, false);
  EXPECT_GT(t, 9.8 / 2.0);
  EXPECT_LE(t, 10.0 / 2.0 + 1e-9);
  EXPECT_NEAR(q.ray_hit(c, d, true), 2.0 * t, 1e-9);  // one hit only: nearest = farthest
  const Eigen::Vector3d o = c + Eigen::Vector3d(-30, 0.1, 0.2);
  const double t0 = q.ray_hit(o, Eigen::Vector3d::UnitX(), false);
  const double t1 = q.ray_hit(o, Eigen::Vector3d::UnitX(), true);
  EXPECT_NEAR(t0, 20.0, 0.2);
  EXPECT_NEAR(t1, 40.0, 0.2);
  EXPECT_LT(q.ray_hit(o, -Eigen::Vector3d::UnitX(), false), 0.0);
  EXPECT_EQ(lhm::count_self_intersections(s), 0);
}

TEST(Geometry, NestedSpheresDistanceAndDepth) {
  const TriMesh outer = sphere(20.0), inner = sphere(15.0);
  EXPECT_FALSE(lhm::surfaces_intersect(inner, outer));
  const double d = lhm::min_vertex_distance(inner, outer);
  EXPECT_GT(d, 5.0 - 0.3);
  EXPECT_LT(d, 5.0 + 1e-9);
  const lhm::TissueDepth depth = lhm::soft_tissue_depth(outer, inner);
  ASSERT_EQ(depth.along_normal.size(), outer.num_vertices());
  EXPECT_EQ(depth.ray_hit.sum(), outer.num_vertices());
  EXPECT_NEAR(depth.along_normal.minCoeff(), 5.0, 0.3);
  EXPECT_NEAR(depth.along_normal.maxCoeff(), 5.0, 0.3);
  EXPECT_LE((depth.nearest - depth.along_normal).maxCoeff(), 1e-9);
}

TEST(Geometry, SelfIntersectingMeshIsDetected) {
  TriMesh s = sphere(10.0);
  // Pull one vertex through the sphere to the far side: its fan pierces the opposite faces.
  s.V.row(0) *= -1.5;
  EXPECT_GT(lhm::count_self_intersections(s), 0);
}

TEST(Geometry, IntersectingSpheres) {
  const TriMesh a = sphere(10.0), b = sphere(10.0, {12, 0, 0}), c = sphere(10.0, {25, 0, 0});
  EXPECT_TRUE(lhm::surfaces_intersect(a, b));
  EXPECT_FALSE(lhm::surfaces_intersect(a, c));
  EXPECT_TRUE(lhm::surfaces_intersect(b, c));
}
