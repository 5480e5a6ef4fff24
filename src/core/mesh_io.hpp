#pragma once
// Mesh files: OBJ/PLY/OFF surfaces in, OBJ surfaces out, VTU tet meshes in and out.
#include <cstddef>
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

/// How write_vtu stores its arrays. ascii is the default and what ParaView shows as text;
/// binary is base64 inside each <DataArray>; appended_raw / appended_base64 put all arrays in
/// one <AppendedData> block (raw bytes, or base64 text) as ParaView saves by default.
enum class VtuEncoding { ascii, binary, appended_raw, appended_base64 };
enum class VtuCompressor { none, zlib, lzma };  ///< vtkZLibDataCompressor, vtkLZMADataCompressor
struct VtuWriteOptions {
  VtuEncoding encoding = VtuEncoding::ascii;
  VtuCompressor compressor = VtuCompressor::none;  ///< ignored for ascii
  bool header_uint64 = false;                       ///< header_type UInt64 (else UInt32)
  std::size_t block_size = 32768;                   ///< uncompressed bytes per compressed block
};

/// Write a VTU (XML UnstructuredGrid) that ParaView opens. Points Float64, connectivity and
/// offsets Int32, types UInt8 (all 10), fields Float64. Binary output is bitwise exact.
void write_vtu(const std::filesystem::path& path, const TetMesh& mesh,
               const std::vector<VtuField>& cell_fields = {},
               const std::vector<VtuField>& point_fields = {},
               const VtuWriteOptions& options = {});

/// What read_vtu dropped: cells that are not linear tetrahedra (VTK type 10).
struct VtuReadInfo {
  int skipped_cells = 0;
  std::map<int, int> skipped_by_type;  ///< VTK cell type -> count (5 triangle, 3 line, 1 vertex...)
};

/// Read a VTU (VTK XML UnstructuredGrid, one Piece) as VTK, ParaView and meshio write it: ascii,
/// binary (inline base64) or appended (raw or base64) arrays; header_type UInt32 or UInt64;
/// uncompressed, vtkZLibDataCompressor or vtkLZMADataCompressor; any integer type for
/// connectivity/offsets/types and any numeric type for points. The tetrahedra (type 10) are
/// kept in file order, as written (not re-oriented); other cells are skipped, counted in `info`
/// and in one log line. `cell_fields` receives each one-component numeric CellData array,
/// restricted to the kept tets. Every node is kept, used or not.
/// Throws InputError(file, array or element, "... (expected ...)") on malformed XML,
/// truncated data, bad base64, failed decompression, sizes that disagree with
/// NumberOfPoints/NumberOfCells, an unknown compressor or out-of-range connectivity.
TetMesh read_vtu(const std::filesystem::path& path,
                 std::map<std::string, std::vector<double>>* cell_fields = nullptr,
                 VtuReadInfo* info = nullptr);

}  // namespace softdeca
