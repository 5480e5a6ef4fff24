#include "core/mesh_io.hpp"

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/vtk_xml.hpp"

namespace fs = std::filesystem;

namespace softdeca {

TriMesh read_surface(const fs::path& path) {
  const std::string file = path.string();
  if (!fs::exists(path)) throw InputError(file, "", "file not found");
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(file, points, polygons) || points.empty())
    throw InputError(file, "", "cannot read a polygon mesh (expected .obj, .ply, .off or .stl)");
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double x = points[i][k];
      if (!std::isfinite(x))
        throw InputError(file, "vertex " + std::to_string(i),
                         "coordinate is NaN or infinite (expected finite mm)");
      m.V(static_cast<Eigen::Index>(i), k) = x;
    }
  }
  m.F.resize(static_cast<Eigen::Index>(polygons.size()), 3);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    if (polygons[f].size() != 3)
      throw InputError(file, "face " + std::to_string(f),
                       "has " + std::to_string(polygons[f].size()) +
                           " vertices (expected triangles only)");
    for (int k = 0; k < 3; ++k) {
      if (polygons[f][k] >= points.size())
        throw InputError(file, "face " + std::to_string(f), "vertex index out of range");
      m.F(static_cast<Eigen::Index>(f), k) = static_cast<int>(polygons[f][k]);
    }
  }
  return m;
}

void validate_closed_manifold(const TriMesh& mesh, const std::string& file,
                              const std::string& what) {
  if (mesh.num_vertices() == 0 || mesh.num_faces() == 0)
    throw InputError(file, what, "empty mesh");
  if (!mesh.V.allFinite()) {
    for (int v = 0; v < mesh.num_vertices(); ++v)
      if (!mesh.V.row(v).allFinite())
        throw InputError(file, what + " vertex " + std::to_string(v),
                         "coordinate is NaN or infinite (expected finite mm)");
  }
  std::vector<int> used(mesh.num_vertices(), 0);
  // Directed half-edge counts: in a closed, consistently oriented manifold every directed edge
  // (a,b) appears exactly once and its twin (b,a) exactly once.
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(static_cast<std::size_t>(mesh.num_faces()) * 3);
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
  };
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a < 0 || b < 0 || c < 0 || a >= mesh.num_vertices() || b >= mesh.num_vertices() ||
        c >= mesh.num_vertices())
      throw InputError(file, what + " face " + std::to_string(f), "vertex index out of range");
    if (a == b || b == c || a == c)
      throw InputError(file, what + " face " + std::to_string(f), "repeats a vertex");
    const Eigen::Vector3d pa = mesh.V.row(a), pb = mesh.V.row(b), pc = mesh.V.row(c);
    if ((pb - pa).cross(pc - pa).norm() <= 1e-14 * (1.0 + (pb - pa).squaredNorm()))
      throw InputError(file, what + " face " + std::to_string(f), "has zero area (degenerate)");
    used[a] = used[b] = used[c] = 1;
    for (auto [u, w] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      if (++directed[key(u, w)] > 1)
        throw InputError(file, what + " edge " + std::to_string(u) + "-" + std::to_string(w),
                         "is non-manifold or inconsistently oriented (expected each edge in "
                         "exactly two faces with opposite directions)");
    }
  }
  for (const auto& [k, count] : directed) {
    const int u = static_cast<int>(k >> 32), w = static_cast<int>(k & 0xffffffffu);
    if (!directed.count(key(w, u)))
      throw InputError(file, what + " edge " + std::to_string(u) + "-" + std::to_string(w),
                       "is a boundary edge (expected a closed surface)");
  }
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (!used[v])
      throw InputError(file, what + " vertex " + std::to_string(v), "is not used by any face");
}

void write_obj(const fs::path& path, const TriMesh& mesh, const std::vector<ObjGroup>& groups) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << "# softdeca OBJ, units: mm\n";
  char buf[128];
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
    out << buf;
  }
  auto write_faces = [&](int first, int count) {
    for (int f = first; f < first + count; ++f)
      out << "f " << mesh.F(f, 0) + 1 << ' ' << mesh.F(f, 1) + 1 << ' ' << mesh.F(f, 2) + 1 << '\n';
  };
  if (groups.empty()) {
    write_faces(0, mesh.num_faces());
  } else {
    for (const auto& g : groups) {
      out << "g " << g.name << '\n';
      write_faces(g.first_face, g.num_faces);
    }
  }
  if (!out) throw std::runtime_error("write failed: " + path.string());
}

namespace {

void write_vtu_ascii(const fs::path& path, const TetMesh& mesh, const std::vector<VtuField>& cell_fields,
                     const std::vector<VtuField>& point_fields) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out.precision(9);
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<UnstructuredGrid>\n"
      << "<Piece NumberOfPoints=\"" << mesh.num_nodes() << "\" NumberOfCells=\"" << mesh.num_tets()
      << "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (int v = 0; v < mesh.num_nodes(); ++v)
    out << mesh.V(v, 0) << ' ' << mesh.V(v, 1) << ' ' << mesh.V(v, 2) << '\n';
  out << "</DataArray>\n</Points>\n<Cells>\n"
      << "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (int t = 0; t < mesh.num_tets(); ++t)
    out << mesh.T(t, 0) << ' ' << mesh.T(t, 1) << ' ' << mesh.T(t, 2) << ' ' << mesh.T(t, 3) << '\n';
  out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (int t = 0; t < mesh.num_tets(); ++t) out << 4 * (t + 1) << '\n';
  out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (int t = 0; t < mesh.num_tets(); ++t) out << "10\n";
  out << "</DataArray>\n</Cells>\n";
  auto write_fields = [&](const char* tag, const std::vector<VtuField>& fields, int count) {
    if (fields.empty()) return;
    out << '<' << tag << ">\n";
    for (const auto& f : fields) {
      if (static_cast<int>(f.values.size()) != f.components * count)
        throw std::logic_error("VTU field " + f.name + " has the wrong size");
      out << "<DataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\""
          << f.components << "\" format=\"ascii\">\n";
      for (std::size_t i = 0; i < f.values.size(); ++i)
        out << f.values[i] << ((i + 1) % f.components == 0 ? '\n' : ' ');
      out << "</DataArray>\n";
    }
    out << "</" << tag << ">\n";
  };
  write_fields("CellData", cell_fields, mesh.num_tets());
  write_fields("PointData", point_fields, mesh.num_nodes());
  out << "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  if (!out) throw std::runtime_error("write failed: " + path.string());
}

// Little-endian bytes of integers and doubles, whatever the host's byte order.
void put_le(std::vector<std::uint8_t>& out, std::uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
}
void put_double(std::vector<std::uint8_t>& out, double x) {
  std::uint64_t bits;
  std::memcpy(&bits, &x, 8);
  put_le(out, bits, 8);
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

// One array of a binary VTU: the section it belongs to, its attributes and its bytes.
struct BinaryArray {
  const char* section;
  std::string attributes;
  std::vector<std::uint8_t> bytes;
};

std::vector<BinaryArray> binary_arrays(const TetMesh& mesh, const std::vector<VtuField>& cell_fields,
                                       const std::vector<VtuField>& point_fields) {
  std::vector<BinaryArray> arrays;
  BinaryArray points{"Points", "type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"", {}};
  for (int v = 0; v < mesh.num_nodes(); ++v)
    for (int k = 0; k < 3; ++k) put_double(points.bytes, mesh.V(v, k));
  arrays.push_back(std::move(points));
  BinaryArray conn{"Cells", "type=\"Int32\" Name=\"connectivity\"", {}};
  BinaryArray offsets{"Cells", "type=\"Int32\" Name=\"offsets\"", {}};
  BinaryArray types{"Cells", "type=\"UInt8\" Name=\"types\"", {}};
  for (int t = 0; t < mesh.num_tets(); ++t) {
    for (int k = 0; k < 4; ++k) put_le(conn.bytes, static_cast<std::uint32_t>(mesh.T(t, k)), 4);
    put_le(offsets.bytes, static_cast<std::uint32_t>(4 * (t + 1)), 4);
    types.bytes.push_back(10);
  }
  arrays.push_back(std::move(conn));
  arrays.push_back(std::move(offsets));
  arrays.push_back(std::move(types));
  auto add_fields = [&](const char* section, const std::vector<VtuField>& fields, int count) {
    for (const auto& f : fields) {
      if (static_cast<int>(f.values.size()) != f.components * count)
        throw std::logic_error("VTU field " + f.name + " has the wrong size");
      BinaryArray a{section,
                    "type=\"Float64\" Name=\"" + xml_escape(f.name) + "\" NumberOfComponents=\"" +
                        std::to_string(f.components) + "\"",
                    {}};
      for (double x : f.values) put_double(a.bytes, x);
      arrays.push_back(std::move(a));
    }
  };
  add_fields("CellData", cell_fields, mesh.num_tets());
  add_fields("PointData", point_fields, mesh.num_nodes());
  return arrays;
}

void write_vtu_binary(const fs::path& path, const TetMesh& mesh, const std::vector<VtuField>& cell_fields,
                      const std::vector<VtuField>& point_fields, const VtuWriteOptions& opt) {
  const std::string compressor = opt.compressor == VtuCompressor::zlib   ? "vtkZLibDataCompressor"
                                 : opt.compressor == VtuCompressor::lzma ? "vtkLZMADataCompressor"
                                                                         : "";
  const int header_bytes = opt.header_uint64 ? 8 : 4;
  const bool appended = opt.encoding != VtuEncoding::binary;
  const bool base64 = opt.encoding != VtuEncoding::appended_raw;
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\""
      << (opt.header_uint64 ? "UInt64" : "UInt32") << '"';
  if (!compressor.empty()) out << " compressor=\"" << compressor << '"';
  out << ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << mesh.num_nodes() << "\" NumberOfCells=\""
      << mesh.num_tets() << "\">\n";
  std::string stream;  // the appended data
  std::string open_section;  // the section element the last array went into
  for (const BinaryArray& a : binary_arrays(mesh, cell_fields, point_fields)) {
    if (open_section != a.section) {
      if (!open_section.empty()) out << "</" << open_section << ">\n";
      open_section = a.section;
      out << '<' << open_section << ">\n";
    }
    const vtk::EncodedArray e = vtk::encode_array(a.bytes, header_bytes, compressor, opt.block_size);
    // VTK pads the base64 of the header and of the data separately.
    auto as_base64 = [&] {
      return vtk::encode_base64(e.header.data(), e.header.size()) + vtk::encode_base64(e.data.data(), e.data.size());
    };
    if (!appended) {
      out << "<DataArray " << a.attributes << " format=\"binary\">\n" << as_base64() << "\n</DataArray>\n";
      continue;
    }
    out << "<DataArray " << a.attributes << " format=\"appended\" offset=\"" << stream.size() << "\"/>\n";
    if (base64) {
      stream += as_base64();
    } else {
      stream.append(e.header.begin(), e.header.end());
      stream.append(e.data.begin(), e.data.end());
    }
  }
  if (!open_section.empty()) out << "</" << open_section << ">\n";
  out << "</Piece>\n</UnstructuredGrid>\n";
  if (appended)
    out << "<AppendedData encoding=\"" << (base64 ? "base64" : "raw") << "\">\n_" << stream << "\n</AppendedData>\n";
  out << "</VTKFile>\n";
  if (!out) throw std::runtime_error("write failed: " + path.string());
}

}  // namespace

void write_vtu(const fs::path& path, const TetMesh& mesh, const std::vector<VtuField>& cell_fields,
               const std::vector<VtuField>& point_fields, const VtuWriteOptions& options) {
  if (options.encoding == VtuEncoding::ascii) write_vtu_ascii(path, mesh, cell_fields, point_fields);
  else write_vtu_binary(path, mesh, cell_fields, point_fields, options);
}

namespace {

// NumberOfPoints / NumberOfCells: 0 .. INT_MAX (node and tet indices are int).
int count_attribute(const vtk::XmlElement& e, const char* key, const std::string& file) {
  const std::string* a = e.attribute(key);
  if (!a) throw InputError(file, std::string("Piece.") + key, "missing (expected a count)");
  std::istringstream is(*a);
  long long n = -1;
  std::string rest;
  if (!(is >> n) || (is >> rest) || n < 0 || n > INT_MAX)
    throw InputError(file, std::string("Piece.") + key, "'" + *a + "' (expected an integer in [0, 2^31-1])");
  return static_cast<int>(n);
}

const vtk::XmlElement* named_array(const vtk::XmlElement* parent, const std::string& name) {
  if (!parent) return nullptr;
  for (const auto& c : parent->children) {
    const std::string* n = c.attribute("Name");
    if (c.name == "DataArray" && n && *n == name) return &c;
  }
  return nullptr;
}

bool numeric_type(const vtk::XmlElement& a) {
  static const std::set<std::string> kNumeric = {"Int8",  "UInt8",  "Int16", "UInt16",  "Int32",
                                                 "UInt32", "Int64", "UInt64", "Float32", "Float64"};
  const std::string* t = a.attribute("type");
  return t && kNumeric.count(*t);
}

void expect_count(std::size_t got, std::size_t want, const std::string& file, const std::string& field,
                  const std::string& why) {
  if (got != want)
    throw InputError(file, field, "wrong size: " + std::to_string(got) + " values (expected " + why + " = " +
                                      std::to_string(want) + ")");
}

}  // namespace

namespace {

// Points: #V by 3, any numeric type, finite.
RowMatX3d read_points(const vtk::VtkXmlFile& v, const vtk::XmlElement& piece, int np) {
  const vtk::XmlElement* pts = piece.child("Points");
  const vtk::XmlElement* array = pts ? pts->child("DataArray") : nullptr;
  if (!array) throw InputError(v.file, "Points", "missing (expected <Points><DataArray .../></Points>)");
  if (vtk::components_of(v, *array, "Points") != 3)
    throw InputError(v.file, "Points", "NumberOfComponents is not 3 (expected 3)");
  const std::vector<double> xyz = vtk::read_reals(v, *array, "Points");
  expect_count(xyz.size(), 3 * static_cast<std::size_t>(np), v.file, "Points", "3 x NumberOfPoints");
  RowMatX3d V(np, 3);
  for (int i = 0; i < np; ++i)
    for (int k = 0; k < 3; ++k) {
      V(i, k) = xyz[3 * i + k];
      if (!std::isfinite(V(i, k)))
        throw InputError(v.file, "Points", "point " + std::to_string(i) + " is NaN or infinite (expected finite)");
    }
  return V;
}

// The tets among the cells, in file order: T (#T by 4) and, per tet, its cell index (`kept`).
// Cell c spans connectivity[offsets[c-1], offsets[c]) (VTK 9 may add a leading 0 to offsets).
RowMatX4i read_tets(const vtk::VtkXmlFile& v, const vtk::XmlElement& piece, int np, int nc, std::vector<int>* kept,
                    VtuReadInfo* skipped) {
  const vtk::XmlElement* cells = piece.child("Cells");
  auto cell_array = [&](const char* name) {
    const vtk::XmlElement* a = named_array(cells, name);
    if (!a) throw InputError(v.file, name, "missing (expected <DataArray Name=\"" + std::string(name) + "\"> in <Cells>)");
    return vtk::read_integers(v, *a, name);
  };
  const std::vector<std::int64_t> types = cell_array("types");
  expect_count(types.size(), nc, v.file, "types", "NumberOfCells");
  std::vector<std::int64_t> offsets = cell_array("offsets");
  if (offsets.size() == static_cast<std::size_t>(nc) + 1 && offsets[0] == 0) offsets.erase(offsets.begin());
  expect_count(offsets.size(), nc, v.file, "offsets", "NumberOfCells");
  const std::vector<std::int64_t> conn = cell_array("connectivity");

  std::vector<std::int64_t> firsts;  // first connectivity entry of each kept tet
  std::int64_t begin = 0;
  for (int c = 0; c < nc; ++c) {
    const std::int64_t end = offsets[c];
    if (end < begin || end > static_cast<std::int64_t>(conn.size()))
      throw InputError(v.file, "offsets", "cell " + std::to_string(c) + " ends at " + std::to_string(end) +
                                              " (expected non-decreasing offsets <= " + std::to_string(conn.size()) +
                                              ", the connectivity size)");
    if (types[c] == 10) {
      const std::string cell = "cell " + std::to_string(c);
      if (end - begin != 4)
        throw InputError(v.file, cell, "tetrahedron with " + std::to_string(end - begin) + " points (expected 4)");
      for (std::int64_t k = begin; k < end; ++k)
        if (conn[k] < 0 || conn[k] >= np)
          throw InputError(v.file, cell, "connectivity refers to point " + std::to_string(conn[k]) +
                                             " (expected 0 <= index < " + std::to_string(np) + " = NumberOfPoints)");
      kept->push_back(c);
      firsts.push_back(begin);
    } else {
      skipped->skipped_cells++;
      skipped->skipped_by_type[static_cast<int>(types[c])]++;
    }
    begin = end;
  }
  if (kept->empty())
    throw InputError(v.file, "types", "no tetrahedra among " + std::to_string(nc) + " cells (expected VTK type 10)");
  RowMatX4i T(static_cast<int>(kept->size()), 4);
  for (int t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 4; ++k) T(t, k) = static_cast<int>(conn[firsts[t] + k]);
  return T;
}

// One-component numeric CellData arrays, restricted to the kept cells.
void read_cell_fields(const vtk::VtkXmlFile& v, const vtk::XmlElement& piece, int nc, const std::vector<int>& kept,
                      std::map<std::string, std::vector<double>>* fields) {
  const vtk::XmlElement* cd = piece.child("CellData");
  if (!cd) return;
  for (const auto& a : cd->children) {
    const std::string* name = a.attribute("Name");
    if (a.name != "DataArray" || !name || !numeric_type(a)) continue;
    const std::string field = "CellData." + *name;
    if (vtk::components_of(v, a, field) != 1) continue;
    const std::vector<double> values = vtk::read_reals(v, a, field);
    expect_count(values.size(), nc, v.file, field, "NumberOfCells");
    std::vector<double>& out = (*fields)[*name];
    out.resize(kept.size());
    for (std::size_t t = 0; t < kept.size(); ++t) out[t] = values[kept[t]];
  }
}

}  // namespace

TetMesh read_vtu(const fs::path& path, std::map<std::string, std::vector<double>>* cell_fields, VtuReadInfo* info) {
  const std::string file = path.string();
  if (!fs::exists(path)) throw InputError(file, "", "file not found");
  const vtk::VtkXmlFile v = vtk::read_vtk_xml(file);
  const std::string* type = v.root.attribute("type");
  if (!type || *type != "UnstructuredGrid")
    throw InputError(file, "VTKFile.type", "'" + (type ? *type : std::string()) + "' (expected UnstructuredGrid)");
  const vtk::XmlElement* grid = v.root.child("UnstructuredGrid");
  if (!grid) throw InputError(file, "UnstructuredGrid", "missing (expected <UnstructuredGrid> in <VTKFile>)");
  const vtk::XmlElement* piece = nullptr;
  int pieces = 0;
  for (const auto& c : grid->children)
    if (c.name == "Piece") piece = pieces++ ? piece : &c;
  if (pieces != 1) throw InputError(file, "Piece", std::to_string(pieces) + " pieces (expected exactly one)");
  const int np = count_attribute(*piece, "NumberOfPoints", file);
  const int nc = count_attribute(*piece, "NumberOfCells", file);

  TetMesh m;
  m.V = read_points(v, *piece, np);
  std::vector<int> kept;
  VtuReadInfo skipped;
  m.T = read_tets(v, *piece, np, nc, &kept, &skipped);
  if (skipped.skipped_cells > 0) {
    std::string by_type;
    for (const auto& [t, n] : skipped.skipped_by_type)
      by_type += (by_type.empty() ? "" : ", ") + std::to_string(n) + " of VTK type " + std::to_string(t);
    log::info("%s: kept %d tetrahedra, skipped %d other cells (%s)", file.c_str(), m.num_tets(),
              skipped.skipped_cells, by_type.c_str());
  }
  if (info) *info = skipped;
  if (cell_fields) read_cell_fields(v, *piece, nc, kept, cell_fields);
  return m;
}

}  // namespace softdeca
