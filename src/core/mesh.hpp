#pragma once
// Core mesh types, libigl style: plain Eigen arrays with shapes in the docs.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace softdeca {

using RowMatX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatX4i = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;

/// Triangle surface.
///   V  #V by 3  vertex positions (mm, glTF axes: +Y up, +Z out of the face, +X subject's left)
///   F  #F by 3  vertex indices, counter-clockwise seen from outside (outward normals)
struct TriMesh {
  RowMatX3d V;
  RowMatX3i F;
  int num_vertices() const { return static_cast<int>(V.rows()); }
  int num_faces() const { return static_cast<int>(F.rows()); }
};

/// Linear tetrahedral mesh.
///   V  #V by 3  node positions (mm)
///   T  #T by 4  node indices, positively oriented: det[v1-v0, v2-v0, v3-v0] > 0
struct TetMesh {
  RowMatX3d V;
  RowMatX4i T;
  int num_nodes() const { return static_cast<int>(V.rows()); }
  int num_tets() const { return static_cast<int>(T.rows()); }
};

/// Signed volume of tet (a,b,c,d): det[b-a, c-a, d-a] / 6.
double tet_signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c, const Eigen::Vector3d& d);

/// Signed volume enclosed by a closed, outward-oriented triangle mesh (divergence theorem).
double enclosed_volume(const TriMesh& mesh);

/// Per-vertex area-weighted unit normals.  N  #V by 3
RowMatX3d vertex_normals(const TriMesh& mesh);

/// Axis-aligned bounding box extent (max - min) per axis.
Eigen::Vector3d bbox_extent(const RowMatX3d& V);

}  // namespace softdeca
