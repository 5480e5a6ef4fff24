#pragma once
// Tet meshes with named regions and boundary sets, as the general solver reads them:
// Gmsh .msh (v2.2 ASCII, v4.1 ASCII and binary) and VTU readers, and a box generator for tests.
#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca::fem {

/// A named boundary set: its nodes (sorted, unique) and, for surface groups, its triangles
/// (#F by 3, node indices; used for tractions).
struct BoundarySet {
  std::vector<int> nodes;
  RowMatX3i faces;
};

struct FemMesh {
  TetMesh mesh;                            ///< T positively oriented
  std::vector<int> region;                 ///< #T, index into region_names
  std::vector<std::string> region_names;   ///< at least one ("default" without physical volumes)
  std::map<std::string, BoundarySet> sets; ///< named boundary sets
};

/// Box [0, size] split into cells(0) x cells(1) x cells(2) cubes of 6 tets each (Freudenthal,
/// conforming). Interior nodes are moved by up to `perturb` cell widths per axis (uniform random,
/// `seed`), so perturb > 0 gives an unstructured mesh with planar faces. Sets: xmin, xmax, ymin,
/// ymax, zmin, zmax (nodes and outward triangles). One region "default".
FemMesh box_mesh(const Eigen::Vector3d& size, const Eigen::Vector3i& cells, double perturb = 0.0,
                 unsigned seed = 1);

/// Reads .msh (Gmsh 2.2 ASCII, 4.1 ASCII or 4.1 binary in either byte order: linear tets;
/// physical volumes -> regions, physical surfaces -> sets with faces, physical points/curves ->
/// node sets) or .vtu (core read_vtu: every VTK encoding and compressor, non-tet cells skipped;
/// an integer cell field "region" or "gmsh:physical" gives regions). Tets come out positively
/// oriented (orient_tets). Throws InputError(path, ...).
FemMesh read_fem_mesh(const std::filesystem::path& path);

/// Boundary triangles of a tet mesh (faces used by one tet), outward oriented. #F by 3.
RowMatX3i boundary_faces(const TetMesh& mesh);

/// Boundary nodes whose coordinate along `axis` lies in [lo, hi], with the boundary triangles
/// whose three corners all do: a geometric set for meshes without named groups.
BoundarySet select_boundary(const TetMesh& mesh, int axis, double lo, double hi);

}  // namespace softdeca::fem
