// Box generator, boundary extraction, Gmsh (2.2 ASCII, 4.1 ASCII and binary) and VTU readers.
#include "fem/fem_mesh.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"
#include "core/mesh_io.hpp"
#include "fem/model.hpp"

namespace softdeca::fem {
namespace {

// Outward faces of a positively oriented tet (0,1,2,3).
constexpr int kTetFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

std::vector<int> unique_sorted(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

RowMatX3i to_rows(const std::vector<std::array<int, 3>>& f) {
  RowMatX3i F(static_cast<int>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) F.row(i) << f[i][0], f[i][1], f[i][2];
  return F;
}

}  // namespace

RowMatX3i boundary_faces(const TetMesh& m) {
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> count;
  for (int t = 0; t < m.num_tets(); ++t)
    for (const auto& lf : kTetFaces) {
      std::array<int, 3> f{m.T(t, lf[0]), m.T(t, lf[1]), m.T(t, lf[2])};
      std::array<int, 3> key = f;
      std::sort(key.begin(), key.end());
      auto& e = count[key];
      e.first++;
      e.second = f;
    }
  std::vector<std::array<int, 3>> out;
  for (const auto& [key, e] : count)
    if (e.first == 1) out.push_back(e.second);
  return to_rows(out);
}

BoundarySet select_boundary(const TetMesh& mesh, int axis, double lo, double hi) {
  const RowMatX3i B = boundary_faces(mesh);
  auto inside = [&](int n) { return mesh.V(n, axis) >= lo && mesh.V(n, axis) <= hi; };
  BoundarySet s;
  std::vector<std::array<int, 3>> faces;
  for (int i = 0; i < B.rows(); ++i) {
    bool all = true;
    for (int k = 0; k < 3; ++k) {
      if (inside(B(i, k))) s.nodes.push_back(B(i, k));
      else all = false;
    }
    if (all) faces.push_back({B(i, 0), B(i, 1), B(i, 2)});
  }
  s.nodes = unique_sorted(s.nodes);
  s.faces = to_rows(faces);
  return s;
}

FemMesh box_mesh(const Eigen::Vector3d& size, const Eigen::Vector3i& n, double perturb, unsigned seed) {
  FemMesh out;
  TetMesh& m = out.mesh;
  const int nx = n.x() + 1, ny = n.y() + 1, nz = n.z() + 1;
  auto id = [&](int i, int j, int k) { return i + nx * (j + ny * k); };
  m.V.resize(nx * ny * nz, 3);
  const Eigen::Vector3d h = size.cwiseQuotient(n.cast<double>());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        Eigen::Vector3d p(i * h.x(), j * h.y(), k * h.z());
        const bool interior = i > 0 && j > 0 && k > 0 && i < nx - 1 && j < ny - 1 && k < nz - 1;
        if (interior && perturb > 0)
          for (int a = 0; a < 3; ++a) p[a] += perturb * h[a] * U(rng);
        m.V.row(id(i, j, k)) = p.transpose();
      }
  // Freudenthal: one tet per axis permutation, along the path 000 -> ... -> 111.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.T.resize(6 * n.x() * n.y() * n.z(), 4);
  int t = 0;
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          m.T(t, 0) = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            c[p[s]]++;
            m.T(t, s + 1) = id(c[0], c[1], c[2]);
          }
          ++t;
        }
  orient_tets(m, "box_mesh");
  out.region.assign(m.num_tets(), 0);
  out.region_names = {"default"};
  const char* names[3][2] = {{"xmin", "xmax"}, {"ymin", "ymax"}, {"zmin", "zmax"}};
  for (int a = 0; a < 3; ++a) {
    const double tol = 1e-9 * size[a];
    out.sets[names[a][0]] = select_boundary(m, a, -tol, tol);
    out.sets[names[a][1]] = select_boundary(m, a, size[a] - tol, size[a] + tol);
  }
  return out;
}

// ---------------------------------------------------------------- Gmsh
namespace {

struct GmshData {
  std::map<std::pair<int, int>, std::string> physical_names;  // (dim, tag) -> name
  std::unordered_map<long, int> node_index;                    // gmsh node tag -> index
  std::vector<Eigen::Vector3d> nodes;
  std::vector<std::array<long, 4>> tets;
  std::vector<int> tet_physical;
  std::map<std::pair<int, int>, std::vector<std::vector<long>>> lower;  // (dim, phys) -> elements
};

[[noreturn]] void bad(const std::string& file, const std::string& what) {
  throw InputError(file, "mesh", what);
}

int nodes_of_type(int type) {
  switch (type) {
    case 15: return 1;  // point
    case 1: return 2;   // line
    case 2: return 3;   // triangle
    case 4: return 4;   // tet
    case 3: return 4;   // quad
    case 8: return 3;   // line3
    case 9: return 6;   // tri6
    case 11: return 10; // tet10
    default: return -1;
  }
}
int dim_of_type(int type) {
  switch (type) {
    case 15: return 0;
    case 1: case 8: return 1;
    case 2: case 3: case 9: return 2;
    default: return 3;
  }
}

/// Every section ends with its $End marker (a misspelt or missing one means the section's counts
/// and its data disagree, or the file was cut): reads the next token and checks it.
void expect_section_end(std::istream& in, const std::string& file, const std::string& section) {
  std::string end;
  in >> end;
  const std::string want = "$End" + section.substr(1);
  if (end != want)
    throw InputError(file, section, "'" + (end.empty() ? std::string("end of file") : end) + "' after the section's data (expected " + want + ")");
}

void add_element(GmshData& g, const std::string& file, int type, int physical, const std::vector<long>& nodes) {
  if (type == 4) {
    g.tets.push_back({nodes[0], nodes[1], nodes[2], nodes[3]});
    g.tet_physical.push_back(physical);
  } else if (dim_of_type(type) == 3) {
    bad(file, "element type " + std::to_string(type) + " (expected linear tetrahedra, type 4)");
  } else if (physical != 0 && (type == 15 || type == 1 || type == 2)) {
    g.lower[{dim_of_type(type), physical}].push_back(nodes);
  }
}

void read_physical_names(std::istream& in, GmshData& g) {
  int n = 0;
  in >> n;
  std::string line;
  std::getline(in, line);
  for (int i = 0; i < n; ++i) {
    std::getline(in, line);
    std::istringstream ls(line);
    int dim = 0, tag = 0;
    ls >> dim >> tag;
    std::string rest;
    std::getline(ls, rest);
    const auto a = rest.find('"'), b = rest.rfind('"');
    g.physical_names[{dim, tag}] = (a != std::string::npos && b > a) ? rest.substr(a + 1, b - a - 1) : std::to_string(tag);
  }
}

void read_v2(std::istream& in, GmshData& g, const std::string& file) {
  std::string tok;
  while (in >> tok) {
    if (tok == "$PhysicalNames") {
      read_physical_names(in, g);
      expect_section_end(in, file, tok);
    } else if (tok == "$Nodes") {
      long n = 0;
      in >> n;
      for (long i = 0; i < n; ++i) {
        long id;
        Eigen::Vector3d p;
        in >> id >> p.x() >> p.y() >> p.z();
        g.node_index[id] = static_cast<int>(g.nodes.size());
        g.nodes.push_back(p);
      }
      if (!in) bad(file, "truncated or malformed Gmsh 2 file");
      expect_section_end(in, file, tok);
    } else if (tok == "$Elements") {
      long n = 0;
      in >> n;
      for (long i = 0; i < n; ++i) {
        long id;
        int type, ntags;
        in >> id >> type >> ntags;
        std::vector<int> tags(ntags);
        for (auto& t : tags) in >> t;
        const int nn = nodes_of_type(type);
        if (nn < 0) bad(file, "unsupported Gmsh element type " + std::to_string(type));
        std::vector<long> nodes(nn);
        for (auto& v : nodes) in >> v;
        add_element(g, file, type, ntags > 0 ? tags[0] : 0, nodes);
      }
      if (!in) bad(file, "truncated or malformed Gmsh 2 file");
      expect_section_end(in, file, tok);
    }
    if (!in) bad(file, "truncated or malformed Gmsh 2 file");
  }
}

// The numbers of a Gmsh 4.1 section, ASCII or binary. Binary 4.1 stores each field with the
// C type the format names: int (4 bytes), size_t (data-size bytes, 8 on 64-bit) and double,
// in the byte order of the writer (the int 1 after the header tells which).
class MshNumbers {
 public:
  MshNumbers(std::istream& in, const std::string& file, bool binary, bool swap, int size_bytes)
      : in_(in), file_(file), binary_(binary), swap_(swap), size_bytes_(size_bytes) {}

  int integer(const char* what) {
    if (!binary_) return ascii<int>(what);
    return static_cast<int>(static_cast<std::int32_t>(bytes(4, what)));
  }
  long size(const char* what) {
    if (!binary_) return ascii<long>(what);
    const std::uint64_t x = bytes(size_bytes_, what);
    if (x > static_cast<std::uint64_t>(LONG_MAX)) fail(what, "size " + std::to_string(x) + " (expected < 2^63)");
    return static_cast<long>(x);
  }
  double real(const char* what) {
    if (!binary_) return ascii<double>(what);
    const std::uint64_t bits = bytes(8, what);
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  // A count that must fit the bytes left in the file (guards allocations on corrupt input).
  long count(const char* what, std::uintmax_t file_size) {
    const long n = size(what);
    if (n < 0 || static_cast<std::uintmax_t>(n) > file_size)
      fail(what, "count " + std::to_string(n) + " (expected 0 <= count <= file size " + std::to_string(file_size) + ")");
    return n;
  }
  // After a section name, binary data starts past the one newline that ends the name's line.
  void start_section() {
    if (binary_ && in_.get() != '\n') fail("section", "no newline after the section name (expected binary data next)");
  }
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file_, field, what);
  }

 private:
  template <typename T>
  T ascii(const char* what) {
    T x{};
    if (!(in_ >> x)) fail(what, "truncated or not a number (expected a Gmsh 4.1 " + std::string(what) + ")");
    return x;
  }
  std::uint64_t bytes(int n, const char* what) {
    unsigned char b[8];
    if (!in_.read(reinterpret_cast<char*>(b), n))
      fail(what, "file ends inside binary data (expected " + std::to_string(n) + " more bytes)");
    std::uint64_t x = 0;
    for (int i = 0; i < n; ++i) x |= static_cast<std::uint64_t>(b[swap_ ? n - 1 - i : i]) << (8 * i);
    return x;
  }
  std::istream& in_;
  const std::string& file_;
  bool binary_, swap_;
  int size_bytes_;
};

// $Entities, $Nodes and $Elements of Gmsh 4.1, ASCII or binary (same fields, same order).
void read_v4(std::istream& in, GmshData& g, const std::string& file, MshNumbers& num, std::uintmax_t file_size) {
  std::map<std::pair<int, int>, int> entity_physical;  // (dim, entity) -> first physical tag
  std::string tok;
  while (in >> tok) {
    if (tok == "$PhysicalNames") {
      read_physical_names(in, g);
      expect_section_end(in, file, tok);
    } else if (tok == "$Entities") {
      num.start_section();
      long count[4];
      for (long& c : count) c = num.count("$Entities", file_size);
      for (int dim = 0; dim < 4; ++dim)
        for (long e = 0; e < count[dim]; ++e) {
          const int tag = num.integer("$Entities tag");
          const int nbox = dim == 0 ? 3 : 6;
          for (int i = 0; i < nbox; ++i) num.real("$Entities bounding box");
          const long nphys = num.count("$Entities physical tags", file_size);
          for (long i = 0; i < nphys; ++i) {
            const int p = num.integer("$Entities physical tag");
            if (i == 0) entity_physical[{dim, tag}] = std::abs(p);
          }
          if (dim > 0) {
            const long nb = num.count("$Entities bounding entities", file_size);
            for (long i = 0; i < nb; ++i) num.integer("$Entities bounding entity");
          }
        }
      expect_section_end(in, file, tok);
    } else if (tok == "$Nodes") {
      num.start_section();
      const long blocks = num.count("$Nodes", file_size);
      num.size("$Nodes");  // total nodes
      num.size("$Nodes");  // min tag
      num.size("$Nodes");  // max tag
      for (long b = 0; b < blocks; ++b) {
        num.integer("$Nodes entity dim");
        num.integer("$Nodes entity tag");
        const int parametric = num.integer("$Nodes parametric");
        const long nb = num.count("$Nodes block size", file_size);
        if (parametric) bad(file, "parametric Gmsh nodes are not supported");
        std::vector<long> ids(nb);
        for (auto& id : ids) id = num.size("$Nodes node tag");
        for (long i = 0; i < nb; ++i) {
          Eigen::Vector3d p;
          for (int k = 0; k < 3; ++k) p[k] = num.real("$Nodes coordinate");
          g.node_index[ids[i]] = static_cast<int>(g.nodes.size());
          g.nodes.push_back(p);
        }
      }
      expect_section_end(in, file, tok);
    } else if (tok == "$Elements") {
      num.start_section();
      const long blocks = num.count("$Elements", file_size);
      num.size("$Elements");  // total elements
      num.size("$Elements");  // min tag
      num.size("$Elements");  // max tag
      for (long b = 0; b < blocks; ++b) {
        const int edim = num.integer("$Elements entity dim");
        const int etag = num.integer("$Elements entity tag");
        const int type = num.integer("$Elements element type");
        const long nb = num.count("$Elements block size", file_size);
        const int nn = nodes_of_type(type);
        if (nn < 0) bad(file, "unsupported Gmsh element type " + std::to_string(type));
        auto it = entity_physical.find({edim, etag});
        const int phys = it == entity_physical.end() ? 0 : it->second;
        std::vector<long> nodes(nn);
        for (long e = 0; e < nb; ++e) {
          num.size("$Elements element tag");
          for (auto& v : nodes) v = num.size("$Elements node tag");
          add_element(g, file, type, phys, nodes);
        }
      }
      expect_section_end(in, file, tok);
    }
    if (!in) bad(file, "truncated or malformed Gmsh 4 file");
  }
}

FemMesh read_msh(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file, "mesh", "cannot open mesh file");
  std::string tok, version;
  int binary = 0, dsize = 0;
  in >> tok >> version >> binary >> dsize;
  if (tok != "$MeshFormat") bad(file, "not a Gmsh .msh file (no $MeshFormat)");
  GmshData g;
  const bool v2 = version.rfind("2", 0) == 0, v41 = version.rfind("4.1", 0) == 0;
  if (!v2 && !v41) bad(file, "Gmsh format version " + version + " (expected 2.2 or 4.1)");
  bool swap = false;
  if (binary != 0) {
    if (!v41) bad(file, "binary Gmsh " + version + " (expected ASCII 2.2, or 4.1 ASCII or binary)");
    if (dsize != 4 && dsize != 8)
      throw InputError(file, "$MeshFormat", "data size " + std::to_string(dsize) + " (expected 8, or 4)");
    // The int 1 written in the writer's byte order: 01 00 00 00 read here means same order.
    unsigned char one[4];
    if (in.get() != '\n' || !in.read(reinterpret_cast<char*>(one), 4))
      throw InputError(file, "$MeshFormat", "file ends before the binary one (expected int 1 after '4.1 1 8')");
    const bool same = one[0] == 1 && one[1] == 0 && one[2] == 0 && one[3] == 0;
    swap = one[0] == 0 && one[1] == 0 && one[2] == 0 && one[3] == 1;
    if (!same && !swap)
      throw InputError(file, "$MeshFormat", "endianness marker is not the int 1 (expected 01 00 00 00 or 00 00 00 01)");
  }
  if (v2) {
    read_v2(in, g, file);
  } else {
    MshNumbers num(in, file, binary != 0, swap, dsize);
    read_v4(in, g, file, num, std::filesystem::file_size(path));
  }
  if (g.tets.empty()) bad(file, "no linear tetrahedra (type 4)");

  FemMesh out;
  TetMesh& m = out.mesh;
  m.V.resize(static_cast<int>(g.nodes.size()), 3);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (!g.nodes[i].allFinite()) bad(file, "node " + std::to_string(i) + " has a non-finite coordinate");
    m.V.row(i) = g.nodes[i].transpose();
  }
  auto node = [&](long tag) {
    auto it = g.node_index.find(tag);
    if (it == g.node_index.end()) bad(file, "element refers to undefined node " + std::to_string(tag));
    return it->second;
  };
  m.T.resize(static_cast<int>(g.tets.size()), 4);
  std::map<int, int> region_of_tag;
  for (size_t t = 0; t < g.tets.size(); ++t) {
    for (int a = 0; a < 4; ++a) m.T(t, a) = node(g.tets[t][a]);
    const int phys = g.tet_physical[t];
    auto it = region_of_tag.find(phys);
    if (it == region_of_tag.end()) {
      auto nm = g.physical_names.find({3, phys});
      out.region_names.push_back(phys == 0 ? "default" : nm != g.physical_names.end() ? nm->second : "region_" + std::to_string(phys));
      it = region_of_tag.emplace(phys, static_cast<int>(out.region_names.size()) - 1).first;
    }
    out.region.push_back(it->second);
  }
  orient_tets(m, file);
  for (const auto& [key, elems] : g.lower) {
    auto nm = g.physical_names.find(key);
    const std::string name = nm != g.physical_names.end() ? nm->second : "set_" + std::to_string(key.second);
    BoundarySet& s = out.sets[name];
    std::vector<std::array<int, 3>> faces;
    for (const auto& e : elems) {
      for (long v : e) s.nodes.push_back(node(v));
      if (key.first == 2) faces.push_back({node(e[0]), node(e[1]), node(e[2])});
    }
    s.nodes = unique_sorted(s.nodes);
    RowMatX3i F = to_rows(faces);
    if (s.faces.rows()) {
      RowMatX3i both(s.faces.rows() + F.rows(), 3);
      both << s.faces, F;
      s.faces = both;
    } else {
      s.faces = F;
    }
  }
  return out;
}

}  // namespace

FemMesh read_fem_mesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!std::filesystem::exists(path)) throw InputError(file, "mesh.file", "mesh file does not exist");
  const std::string ext = path.extension().string();
  if (ext == ".msh") return read_msh(path);
  if (ext == ".vtu") {
    std::map<std::string, std::vector<double>> fields;
    FemMesh out;
    out.mesh = read_vtu(path, &fields);
    orient_tets(out.mesh, file);
    const std::vector<double>* reg = nullptr;
    for (const char* key : {"region", "gmsh:physical"})
      if (fields.count(key)) reg = &fields[key];
    std::map<int, int> index;
    for (int t = 0; t < out.mesh.num_tets(); ++t) {
      const int tag = reg ? static_cast<int>(std::lround((*reg)[t])) : 0;
      auto it = index.find(tag);
      if (it == index.end()) {
        out.region_names.push_back(reg ? "region_" + std::to_string(tag) : "default");
        it = index.emplace(tag, static_cast<int>(out.region_names.size()) - 1).first;
      }
      out.region.push_back(it->second);
    }
    return out;
  }
  throw InputError(file, "mesh.file", "unknown mesh format '" + ext + "' (expected .msh or .vtu)");
}

}  // namespace softdeca::fem
