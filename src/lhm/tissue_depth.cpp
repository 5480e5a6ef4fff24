// Soft-tissue depth at the landmarks (no CGAL here: SurfaceQuery does the queries).
#include "core/error.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

namespace {

/// Radius (mm) of the skin patch whose normal is the landmark's probe direction: about a probe's
/// footprint (an ultrasound transducer or a CT reader's perpendicular sees the surface over a
/// few mm), so a landmark at a crease is not steered by the few small faces of its one-ring.
constexpr double kFootprintRadiusMm = 3.0;

// Footprint normal at p: n = sum_f (b_f - a_f) x (c_f - a_f) / |...| over the faces f whose
// centroid lies within r of p (each face counted by its area vector, i.e. area-weighted, the
// same weighting as vertex_normals over a wider patch); the vertex normal where none is there.
Eigen::Vector3d footprint_normal(const TriMesh& skin, const Eigen::Vector3d& p, const Eigen::Vector3d& vertex_normal,
                                 double r) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int f = 0; f < skin.num_faces(); ++f) {
    const Eigen::Vector3d a = skin.V.row(skin.F(f, 0)), b = skin.V.row(skin.F(f, 1)), c = skin.V.row(skin.F(f, 2));
    if (((a + b + c) / 3.0 - p).squaredNorm() > r * r) continue;
    n += (b - a).cross(c - a);
  }
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : vertex_normal;
}

}  // namespace

std::vector<LandmarkDepth> landmark_tissue_depths(const HeadModel& model) {
  // soft_tissue_depth's rule at the landmark vertices, with the probe direction the skin's normal
  // over a kFootprintRadiusMm patch instead of the one-ring vertex normal. Why (measured on a
  // template-version-3 candidate with an extra mouth-corner depth site, not landed): on the
  // mirror-symmetric template the two mouth corners' one-ring normals differed by 5 degrees
  // (lateral component 0.44 left, 0.35 right, from the meshing of the slit's end), and the right
  // ray grazed past the front teeth onto a tooth 20.3 mm deep where the left one met the lower
  // teeth at 15.3 mm. The 3 mm patch normals are symmetric (0.43 / 0.44 there; 0.41 / 0.43 on
  // the landed version 3) and move no other landmark's depth by more than 0.6 mm.
  const SurfaceQuery bone(model.skull), skin(model.skin);
  const RowMatX3d N = vertex_normals(model.skin);
  std::vector<LandmarkDepth> out;
  for (const Landmark& l : model.landmarks) {
    if (l.skin_vertex < 0 || l.skin_vertex >= model.skin.num_vertices())
      throw InputError("model " + model.identity, "landmarks/skin_vertex",
                       "landmark '" + l.name + "' has skin vertex " + std::to_string(l.skin_vertex) + ", expected 0.." +
                           std::to_string(model.skin.num_vertices() - 1));
    LandmarkDepth d;
    d.name = l.name;
    const Eigen::Vector3d p = model.skin.V.row(l.skin_vertex);
    d.nearest = bone.distance(p);
    const Eigen::Vector3d n = footprint_normal(model.skin, p, N.row(l.skin_vertex).transpose(), kFootprintRadiusMm);
    const double t = tissue_ray_depth(bone, skin, p, n, 40.0);
    d.ray_hit = t > 0;
    d.along_normal = d.ray_hit ? t : d.nearest;
    out.push_back(d);
  }
  return out;
}

}  // namespace softdeca::lhm
