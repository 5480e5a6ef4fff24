#include "core/mesh.hpp"

namespace softdeca {

double tet_signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

double enclosed_volume(const TriMesh& mesh) {
  // V = 1/6 sum_f  v0 . (v1 x v2)   (each face with the origin spans a signed tet)
  double vol = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    vol += a.dot(b.cross(c));
  }
  return vol / 6.0;
}

RowMatX3d vertex_normals(const TriMesh& mesh) {
  RowMatX3d N = RowMatX3d::Zero(mesh.V.rows(), 3);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);  // |n| = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) N.row(mesh.F(f, k)) += n.transpose();
  }
  for (int v = 0; v < N.rows(); ++v) {
    const double len = N.row(v).norm();
    if (len > 0) N.row(v) /= len;
  }
  return N;
}

Eigen::Vector3d bbox_extent(const RowMatX3d& V) {
  if (V.rows() == 0) return Eigen::Vector3d::Zero();
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).transpose();
}

}  // namespace softdeca
