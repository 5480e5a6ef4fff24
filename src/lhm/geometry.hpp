#pragma once
#include <vector>
// Geometric queries on triangle meshes, backed by CGAL (AABB trees, exact predicates,
// Polygon_mesh_processing). All CGAL code lives in geometry.cpp: include this header, not CGAL.
#include <cstdint>
#include <functional>
#include <memory>

#include "core/mesh.hpp"

namespace softdeca::lhm {

/// Number of pairs of faces of `mesh` that intersect (CGAL PMP self_intersections; faces sharing
/// a vertex or edge only through that element do not count).
int count_self_intersections(const TriMesh& mesh);
/// The intersecting face pairs (indices into mesh.F) behind count_self_intersections.
std::vector<std::pair<int, int>> self_intersecting_faces(const TriMesh& mesh);

/// Whether any face of `a` intersects any face of `b` (CGAL PMP do_intersect on the surfaces).
bool surfaces_intersect(const TriMesh& a, const TriMesh& b);

/// Fast repeated queries against one closed surface (built once).
class SurfaceQuery {
 public:
  explicit SurfaceQuery(const TriMesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(SurfaceQuery&&) noexcept;
  SurfaceQuery& operator=(SurfaceQuery&&) noexcept;

  /// Whether p lies strictly inside the closed surface (CGAL Side_of_triangle_mesh).
  bool inside(const Eigen::Vector3d& p) const;
  /// Unsigned distance from p to the surface, the closest point and the index of its face.
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest = nullptr,
                  int* face = nullptr) const;
  /// Whether triangle (a, b, c) intersects the surface (exact predicate, AABB tree).
  bool intersects_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c) const;
  /// Signed distance: negative inside.
  double signed_distance(const Eigen::Vector3d& p) const;
  /// First intersection of the ray origin + t * dir (t > 0) with the surface, farthest if
  /// `farthest`. Returns t, or a negative value if the ray misses.
  double ray_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, bool farthest) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Minimum over the vertices of `inner` of the distance to `outer` (a cheap, conservative
/// layer-thickness measure once `inner` is known to lie inside `outer`).
double min_vertex_distance(const TriMesh& inner, const TriMesh& outer);

/// Depth of the first skull hit along the inward normal from skin point p (unit outward normal
/// n), or -1 where there is none: no skull within `max_ray_mm`, or the ray leaves the skin first
/// (it crosses a cavity: nasal cavity, oral pocket, eye opening; that distance would be air).
double tissue_ray_depth(const SurfaceQuery& bone, const SurfaceQuery& skin, const Eigen::Vector3d& p,
                        const Eigen::Vector3d& n, double max_ray_mm);

/// Soft-tissue depth (skin to skull) per skin vertex, two measures:
///   along_normal  #S  distance along the inward vertex normal -n to the first skull hit; where
///                     that ray misses the skull within `max_ray_mm` (nose tip over the nasal
///                     aperture, eye openings) or leaves the skin before it reaches bone (see
///                     tissue_ray_depth), the nearest-bone distance instead
///   nearest       #S  distance to the nearest skull point
///   ray_hit       #S  1 where along_normal came from a ray hit, 0 where it fell back
/// Forensic tables (Stephan & Simpson 2008; De Greef et al. 2006) measure perpendicular to the
/// skin, i.e. along_normal; nearest is a lower bound on it.
struct TissueDepth {
  Eigen::VectorXd along_normal, nearest;
  Eigen::VectorXi ray_hit;
};
TissueDepth soft_tissue_depth(const TriMesh& skin, const TriMesh& skull,
                              double max_ray_mm = 40.0);

/// A scalar field over space (mm -> value).
using ScalarField = std::function<double(const Eigen::Vector3d&)>;

struct ImplicitMeshOptions {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< inside the surface
  double radius = 100.0;     ///< bounding sphere about `centre` (the field is > 0 on it)
  ScalarField facet_size;    ///< wanted facet size (mm) at a point; empty: `default_size`
  double default_size = 3.0;
  double facet_distance = 0.2;  ///< max distance of facet centres to the surface (mm)
  double facet_angle = 30.0;    ///< min facet angle (degrees)
  std::uint32_t seed = 0;       ///< CGAL random seed (initial points): fixed = deterministic
};

/// Closed, outward triangle surface of {f = 0} for a field negative inside (CGAL Mesh_3:
/// Labeled_mesh_domain_3::create_implicit_mesh_domain, make_mesh_3 with facet criteria only,
/// facets_in_complex_3_to_triangle_mesh). Only the component(s) reached by Mesh_3's initial
/// rays from `centre` are guaranteed; mesh one component per call.
TriMesh mesh_implicit_surface(const ScalarField& f, const ImplicitMeshOptions& options);

/// CGAL PMP isotropic_remeshing to `edge_mm` of the faces whose centroid passes `select` (all
/// faces when empty); the rest stays as is. Deterministic.
void isotropic_remesh(TriMesh& mesh, double edge_mm, int iterations = 3,
                      const std::function<bool(const Eigen::Vector3d&)>& select = {});

}  // namespace softdeca::lhm
