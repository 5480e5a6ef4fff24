// CGAL Mesh_3 implicit-surface meshing and PMP isotropic remeshing (one CGAL translation unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/facets_in_complex_3_to_triangle_mesh.h>
#include <CGAL/make_mesh_3.h>

#include <vector>

#include "lhm/geometry.hpp"

namespace softdeca::lhm {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Mesh_3 sizing-field concept: size at a point, given its dimension and index (unused).
struct SizeField {
  const ImplicitMeshOptions* o;
  double operator()(const Point& p, int, const Domain::Index&) const {
    return o->facet_size ? o->facet_size(Eigen::Vector3d(p.x(), p.y(), p.z())) : o->default_size;
  }
};

TriMesh to_trimesh(const Mesh& m) {
  TriMesh out;
  out.V.resize(static_cast<Eigen::Index>(m.number_of_vertices()), 3);
  std::vector<int> id(m.num_vertices(), -1);
  int n = 0;
  for (auto v : m.vertices()) {
    const Point& p = m.point(v);
    out.V.row(n) << p.x(), p.y(), p.z();
    id[v.idx()] = n++;
  }
  out.F.resize(static_cast<Eigen::Index>(m.number_of_faces()), 3);
  int f = 0;
  for (auto fa : m.faces()) {
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(fa), m)) out.F(f, k++) = id[v.idx()];
    ++f;
  }
  return out;
}

Mesh to_mesh(const TriMesh& t) {
  Mesh m;
  std::vector<Mesh::Vertex_index> vi;
  for (int v = 0; v < t.num_vertices(); ++v) vi.push_back(m.add_vertex(Point(t.V(v, 0), t.V(v, 1), t.V(v, 2))));
  for (int f = 0; f < t.num_faces(); ++f) m.add_face(vi[t.F(f, 0)], vi[t.F(f, 1)], vi[t.F(f, 2)]);
  return m;
}

}  // namespace

TriMesh mesh_implicit_surface(const ScalarField& f, const ImplicitMeshOptions& o) {
  CGAL::Random rng(o.seed);
  CGAL::get_default_random() = CGAL::Random(o.seed);
  auto fn = [&f](const Point& p) { return f(Eigen::Vector3d(p.x(), p.y(), p.z())); };
  namespace params = CGAL::parameters;
  const Domain domain = Domain::create_implicit_mesh_domain(
      fn, K::Sphere_3(Point(o.centre.x(), o.centre.y(), o.centre.z()), o.radius * o.radius),
      params::relative_error_bound = 1e-5, params::p_rng = &rng);
  const SizeField size{&o};
  const Criteria criteria(params::facet_angle = o.facet_angle, params::facet_size = size,
                          params::facet_distance = o.facet_distance);
  // Safety cap on the refinement (a field with a sharp crease would refine without end).
  CGAL::parameters::internal::Mesh_3_options limits;
  limits.maximal_number_of_vertices = 2000000;
  const C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(),
                                            params::no_exude(), params::manifold(), limits);
  Mesh m;
  CGAL::facets_in_complex_3_to_triangle_mesh(c3t3, m);
  TriMesh out = to_trimesh(m);
  if (enclosed_volume(out) < 0)
    for (int i = 0; i < out.num_faces(); ++i) std::swap(out.F(i, 1), out.F(i, 2));
  return out;
}

void isotropic_remesh(TriMesh& mesh, double edge_mm, int iterations,
                      const std::function<bool(const Eigen::Vector3d&)>& select) {
  Mesh m = to_mesh(mesh);
  std::vector<Mesh::Face_index> chosen;
  for (auto fa : m.faces()) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (auto v : CGAL::vertices_around_face(m.halfedge(fa), m)) {
      const Point& p = m.point(v);
      c += Eigen::Vector3d(p.x(), p.y(), p.z()) / 3.0;
    }
    if (!select || select(c)) chosen.push_back(fa);
  }
  PMP::isotropic_remeshing(chosen, edge_mm, m,
                           CGAL::parameters::number_of_iterations(iterations));
  m.collect_garbage();
  mesh = to_trimesh(m);
}

}  // namespace softdeca::lhm
