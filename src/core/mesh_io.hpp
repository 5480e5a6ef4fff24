#pragma once
// Mesh files: OBJ/PLY/OFF surfaces in, OBJ surfaces and VTU tet meshes out.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca {

/// Read a triangle surface (.obj, .ply, .off, .stl) through CGAL's polygon-soup reader.
/// Throws InputError naming the file on unreadable files, non-triangles, NaN/inf coordinates
/// or out-of-range indices. Does not check manifoldness (see validate_closed_manifold).
TriMesh read_surface(const std::filesystem::path& path);

/// Checks that `mesh` is a closed, edge-manifold, consistently oriented triangle mesh with
/// finite coordinates, no degenerate (zero-area) faces and no unreferenced vertices.
/// Throws InputError(file, what, ...) describing the first problem found.
void validate_closed_manifold(const TriMesh& mesh, const std::string& file,
                              const std::string& what = "surface");

/// Write an OBJ. Optional `groups`: consecutive face ranges named as OBJ groups ("g name"),
/// given as (name, first face, face count).
struct ObjGroup {
  std::string name;
  int first_face = 0;
  int num_faces = 0;
};
void write_obj(const std::filesystem::path& path, const TriMesh& mesh,
               const std::vector<ObjGroup>& groups = {});

/// Named per-cell / per-point fields for VTU output. Each field has 1 or 3 components.
struct VtuField {
  std::string name;
  int components = 1;
  std::vector<double> values;  // size = components * count
};

/// Write a VTU (XML UnstructuredGrid, ASCII) that ParaView opens.
void write_vtu(const std::filesystem::path& path, const TetMesh& mesh,
               const std::vector<VtuField>& cell_fields = {},
               const std::vector<VtuField>& point_fields = {});

/// Read a VTU written by write_vtu or by other tools (ASCII, tetrahedra only), with its
/// Int/Float cell data arrays of one component. Throws InputError on anything else.
TetMesh read_vtu(const std::filesystem::path& path,
                 std::map<std::string, std::vector<double>>* cell_fields = nullptr);

}  // namespace softdeca
