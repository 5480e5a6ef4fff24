#include "core/mesh_io.hpp"

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"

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

void write_vtu(const fs::path& path, const TetMesh& mesh, const std::vector<VtuField>& cell_fields,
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

namespace {
// Extract the text between the opening tag that contains `needle` and the next "</DataArray>".
bool data_array_text(const std::string& xml, std::size_t from, const std::string& needle,
                     std::string* text, std::size_t* tag_pos) {
  std::size_t p = xml.find(needle, from);
  if (p == std::string::npos) return false;
  std::size_t tag_start = xml.rfind('<', p);
  std::size_t body = xml.find('>', p);
  std::size_t end = xml.find("</DataArray>", body);
  if (body == std::string::npos || end == std::string::npos) return false;
  *text = xml.substr(body + 1, end - body - 1);
  if (tag_pos) *tag_pos = tag_start;
  return true;
}
}  // namespace

TetMesh read_vtu(const fs::path& path, std::map<std::string, std::vector<double>>* cell_fields) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(file, "", "file not found");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  if (xml.find("UnstructuredGrid") == std::string::npos)
    throw InputError(file, "", "not a VTU UnstructuredGrid file");
  if (xml.find("format=\"binary\"") != std::string::npos ||
      xml.find("format=\"appended\"") != std::string::npos)
    throw InputError(file, "", "only ASCII VTU is supported (save as ASCII in ParaView)");
  auto attr_int = [&](const char* name) {
    std::size_t p = xml.find(name);
    if (p == std::string::npos) throw InputError(file, name, "missing");
    return std::stoi(xml.substr(xml.find('"', p) + 1));
  };
  const int np = attr_int("NumberOfPoints"), nc = attr_int("NumberOfCells");
  TetMesh m;
  m.V.resize(np, 3);
  m.T.resize(nc, 4);
  std::string text;
  std::size_t points_pos = xml.find("<Points>");
  if (points_pos == std::string::npos || !data_array_text(xml, points_pos, "DataArray", &text, nullptr))
    throw InputError(file, "Points", "missing");
  {
    std::istringstream is(text);
    for (int i = 0; i < np; ++i)
      for (int k = 0; k < 3; ++k)
        if (!(is >> m.V(i, k)) || !std::isfinite(m.V(i, k)))
          throw InputError(file, "Points", "too few or non-finite coordinates");
  }
  if (!data_array_text(xml, 0, "Name=\"connectivity\"", &text, nullptr))
    throw InputError(file, "connectivity", "missing");
  {
    std::istringstream is(text);
    for (int t = 0; t < nc; ++t)
      for (int k = 0; k < 4; ++k)
        if (!(is >> m.T(t, k)) || m.T(t, k) < 0 || m.T(t, k) >= np)
          throw InputError(file, "connectivity", "index missing or out of range");
  }
  if (data_array_text(xml, 0, "Name=\"types\"", &text, nullptr)) {
    std::istringstream is(text);
    int type;
    while (is >> type)
      if (type != 10) throw InputError(file, "types", "only tetrahedra (VTK type 10) are supported");
  }
  if (cell_fields) {
    std::size_t cd = xml.find("<CellData");
    std::size_t cd_end = xml.find("</CellData>");
    std::size_t pos = cd;
    while (cd != std::string::npos && pos < cd_end) {
      std::size_t tag_pos;
      if (!data_array_text(xml, pos + 1, "<DataArray", &text, &tag_pos) || tag_pos > cd_end) break;
      std::size_t name_p = xml.find("Name=\"", tag_pos);
      std::string name = xml.substr(name_p + 6, xml.find('"', name_p + 6) - name_p - 6);
      std::istringstream is(text);
      std::vector<double> values;
      double x;
      while (is >> x) values.push_back(x);
      if (static_cast<int>(values.size()) == nc) (*cell_fields)[name] = std::move(values);
      pos = xml.find("</DataArray>", tag_pos);
    }
  }
  return m;
}

}  // namespace softdeca
