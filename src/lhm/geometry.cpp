// CGAL-backed surface queries (the one CGAL translation unit for queries; see geometry.hpp).
#include "lhm/geometry.hpp"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace softdeca::lhm {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Traits = CGAL::AABB_traits<K, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;
namespace PMP = CGAL::Polygon_mesh_processing;

Point to_point(const Eigen::Vector3d& p) { return Point(p.x(), p.y(), p.z()); }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

// TriMesh -> Surface_mesh. Non-manifold input (add_face fails) goes through CGAL's polygon-soup
// orientation, which duplicates non-manifold vertices, so every input still gives a valid mesh.
Mesh to_surface_mesh(const TriMesh& m) {
  Mesh out;
  std::vector<Mesh::Vertex_index> vi(static_cast<std::size_t>(m.num_vertices()));
  for (int v = 0; v < m.num_vertices(); ++v) vi[v] = out.add_vertex(to_point(m.V.row(v)));
  bool ok = true;
  for (int f = 0; f < m.num_faces() && ok; ++f)
    ok = out.add_face(vi[m.F(f, 0)], vi[m.F(f, 1)], vi[m.F(f, 2)]) != Mesh::null_face();
  if (ok) return out;
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> faces;
  for (int v = 0; v < m.num_vertices(); ++v) points.push_back(to_point(m.V.row(v)));
  for (int f = 0; f < m.num_faces(); ++f)
    faces.push_back({static_cast<std::size_t>(m.F(f, 0)), static_cast<std::size_t>(m.F(f, 1)),
                     static_cast<std::size_t>(m.F(f, 2))});
  PMP::orient_polygon_soup(points, faces);
  Mesh repaired;
  PMP::polygon_soup_to_polygon_mesh(points, faces, repaired);
  return repaired;
}

}  // namespace

int count_self_intersections(const TriMesh& mesh) {
  const Mesh m = to_surface_mesh(mesh);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(faces(m), m, std::back_inserter(pairs));
  return static_cast<int>(pairs.size());
}

std::vector<std::pair<int, int>> self_intersecting_faces(const TriMesh& mesh) {
  const Mesh m = to_surface_mesh(mesh);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(faces(m), m, std::back_inserter(pairs));
  std::vector<std::pair<int, int>> out;
  for (const auto& [f, g] : pairs) out.emplace_back(static_cast<int>(f.idx()), static_cast<int>(g.idx()));
  return out;
}

bool surfaces_intersect(const TriMesh& a, const TriMesh& b) {
  const Mesh ma = to_surface_mesh(a), mb = to_surface_mesh(b);
  // Surfaces only: a mesh strictly inside the other does not count.
  return PMP::do_intersect(ma, mb,
                           CGAL::parameters::do_overlap_test_of_bounded_sides(false),
                           CGAL::parameters::do_overlap_test_of_bounded_sides(false));
}

struct SurfaceQuery::Impl {
  Mesh mesh;
  Tree tree;
  std::unique_ptr<CGAL::Side_of_triangle_mesh<Mesh, K>> side;
  explicit Impl(const TriMesh& m) : mesh(to_surface_mesh(m)) {
    tree.insert(faces(mesh).first, faces(mesh).second, mesh);
    tree.build();
    tree.accelerate_distance_queries();
    side = std::make_unique<CGAL::Side_of_triangle_mesh<Mesh, K>>(tree);
  }
};

SurfaceQuery::SurfaceQuery(const TriMesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
SurfaceQuery::~SurfaceQuery() = default;
SurfaceQuery::SurfaceQuery(SurfaceQuery&&) noexcept = default;
SurfaceQuery& SurfaceQuery::operator=(SurfaceQuery&&) noexcept = default;

bool SurfaceQuery::inside(const Eigen::Vector3d& p) const {
  return (*impl_->side)(to_point(p)) == CGAL::ON_BOUNDED_SIDE;
}

double SurfaceQuery::distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest,
                              int* face) const {
  const Point q = to_point(p);
  const auto pp = impl_->tree.closest_point_and_primitive(q);
  if (closest) *closest = to_eigen(pp.first);
  if (face) *face = static_cast<int>(pp.second.idx());
  return std::sqrt(CGAL::squared_distance(q, pp.first));
}

bool SurfaceQuery::intersects_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) const {
  const K::Triangle_3 t(to_point(a), to_point(b), to_point(c));
  if (t.is_degenerate()) return impl_->tree.do_intersect(K::Segment_3(to_point(a), to_point(b)));
  return impl_->tree.do_intersect(t);
}

double SurfaceQuery::signed_distance(const Eigen::Vector3d& p) const {
  const double d = distance(p);
  return inside(p) ? -d : d;
}

// t of each hit = |hit - origin| / |dir| (the ray is origin + t dir, t > 0); segments (a ray
// grazing a face in its plane) count by their nearer or farther end.
double SurfaceQuery::ray_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                             bool farthest) const {
  const double len = dir.norm();
  if (!(len > 0)) return -1.0;
  const K::Ray_3 ray(to_point(origin), K::Vector_3(dir.x(), dir.y(), dir.z()));
  using Hit = Tree::Intersection_and_primitive_id<K::Ray_3>::Type;
  std::vector<Hit> hits;
  impl_->tree.all_intersections(ray, std::back_inserter(hits));
  double best = farthest ? -1.0 : std::numeric_limits<double>::infinity();
  auto consider = [&](const Point& p) {
    const double t = (to_eigen(p) - origin).norm() / len;
    if (t <= 0) return;
    best = farthest ? std::max(best, t) : std::min(best, t);
  };
  for (const Hit& h : hits) {
    if (const Point* p = boost::get<Point>(&h.first)) {
      consider(*p);
    } else if (const K::Segment_3* s = boost::get<K::Segment_3>(&h.first)) {
      consider(s->source());
      consider(s->target());
    }
  }
  return std::isfinite(best) ? best : -1.0;
}

double min_vertex_distance(const TriMesh& inner, const TriMesh& outer) {
  const SurfaceQuery q(outer);
  double d = std::numeric_limits<double>::infinity();
  for (int v = 0; v < inner.num_vertices(); ++v) d = std::min(d, q.distance(inner.V.row(v)));
  return d;
}

}  // namespace softdeca::lhm

namespace softdeca::lhm {

double tissue_ray_depth(const SurfaceQuery& bone, const SurfaceQuery& skin, const Eigen::Vector3d& p,
                        const Eigen::Vector3d& n, double max_ray_mm) {
  const double t = bone.ray_hit(p, -n, false);
  if (!(t > 0 && t <= max_ray_mm)) return -1.0;
  // The skin's own surface at the origin is skipped by starting 0.05 mm inside.
  constexpr double kStart = 0.05;
  const double exit = skin.ray_hit(p - kStart * n, -n, false);
  if (exit > 0 && exit + kStart < t) return -1.0;
  return t;
}

TissueDepth soft_tissue_depth(const TriMesh& skin, const TriMesh& skull, double max_ray_mm) {
  const SurfaceQuery bone(skull), skin_query(skin);
  const RowMatX3d N = vertex_normals(skin);
  TissueDepth d;
  d.along_normal.resize(skin.num_vertices());
  d.nearest.resize(skin.num_vertices());
  d.ray_hit.resize(skin.num_vertices());
  for (int v = 0; v < skin.num_vertices(); ++v) {
    const Eigen::Vector3d p = skin.V.row(v);
    d.nearest(v) = bone.distance(p);
    const double t = tissue_ray_depth(bone, skin_query, p, N.row(v).transpose(), max_ray_mm);
    const bool hit = t > 0;
    d.ray_hit(v) = hit ? 1 : 0;
    d.along_normal(v) = hit ? t : d.nearest(v);
  }
  return d;
}

}  // namespace softdeca::lhm
