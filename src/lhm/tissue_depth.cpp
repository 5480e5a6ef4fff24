// Soft-tissue depth at the landmarks (no CGAL here: SurfaceQuery does the queries).
#include "core/error.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

std::vector<LandmarkDepth> landmark_tissue_depths(const HeadModel& model) {
  // Only the landmark vertices: a one-vertex-per-landmark probe of soft_tissue_depth's rule.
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
    const double t = tissue_ray_depth(bone, skin, p, N.row(l.skin_vertex).transpose(), 40.0);
    d.ray_hit = t > 0;
    d.along_normal = d.ray_hit ? t : d.nearest;
    out.push_back(d);
  }
  return out;
}

}  // namespace softdeca::lhm
