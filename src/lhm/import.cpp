// softdeca import (see import.hpp and docs/import.md): a rig in its own topology -> the layered
// head model in that topology.
//
// Automatic landmarks (no --landmarks file), in the project's axes (+Y up, +Z out of the face):
//   nose tip  the skin vertex of largest z          top of the head  the skin vertex of largest y
//   eyes      the centres of the recognised eyeballs (when the rig has both and so does the template)
// A similarity (Umeyama: rotation, uniform scale, translation; without eyes scale and
// translation only) takes the template's points onto the rig's; the nose tip and the top of the
// head then stay landmark pairs of the registration. Every template landmark lands on the rig
// vertex nearest its registered template vertex.
#include "lhm/import.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/mesh_io.hpp"
#include "core/timer.hpp"
#include "lhm/geometry.hpp"
#include "lhm/gltf.hpp"
#include "lhm/rig.hpp"

namespace softdeca::lhm {

using V3 = Eigen::Vector3d;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool contains(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

SourceRig read_obj_folder(const std::filesystem::path& dir) {
  SourceRig rig;
  rig.file = dir.string();
  rig.format = "obj-folder";
  rig.default_units = "mm";
  const std::filesystem::path neutral = dir / "neutral.obj";
  if (!std::filesystem::exists(neutral))
    throw InputError(rig.file, "neutral.obj", "missing (expected a folder with neutral.obj and one OBJ per shape)");
  RigPart part;
  part.name = "neutral";
  part.mesh = read_surface(neutral);
  std::vector<std::filesystem::path> shapes;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && lower(e.path().extension().string()) == ".obj" && e.path().filename() != "neutral.obj")
      shapes.push_back(e.path());
  std::sort(shapes.begin(), shapes.end());
  for (const auto& f : shapes) {
    const TriMesh s = read_surface(f);
    if (s.num_vertices() != part.mesh.num_vertices())
      throw InputError(f.string(), "vertices", "has " + std::to_string(s.num_vertices()) + " vertices (expected " +
                                                   std::to_string(part.mesh.num_vertices()) + ", as neutral.obj)");
    part.target_names.push_back(f.stem().string());
    part.deltas.push_back(s.V - part.mesh.V);
  }
  rig.parts.push_back(std::move(part));
  return rig;
}

double metres_per_unit_factor_mm(const std::string& units, const std::string& file) {
  if (units == "m") return 1000.0;
  if (units == "cm") return 10.0;
  if (units == "mm") return 1.0;
  throw InputError(file, "--units", "unknown unit '" + units + "' (expected m, cm or mm)");
}

/// Largest |delta| over all targets of a part.
double max_motion(const RigPart& p) {
  double m = 0;
  for (const auto& D : p.deltas) m = std::max(m, D.rows() ? D.rowwise().norm().maxCoeff() : 0.0);
  return m;
}

/// InputError unless every edge of `skin` lies in one or two faces and every boundary vertex
/// lies on exactly two boundary edges (boundary loops that can be closed).
void check_manifold_with_boundary(const TriMesh& skin, const std::string& file) {
  std::map<std::pair<int, int>, int> count;
  for (int f = 0; f < skin.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = skin.F(f, k), b = skin.F(f, (k + 1) % 3);
      if (a == b) throw InputError(file, "skin", "face " + std::to_string(f) + " is degenerate (repeated vertex)");
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<int> boundary_degree(skin.num_vertices(), 0);
  for (const auto& [e, c] : count) {
    if (c > 2)
      throw InputError(file, "skin", "edge " + std::to_string(e.first) + "-" + std::to_string(e.second) + " lies in " +
                                         std::to_string(c) + " faces (expected a manifold surface, at most 2)");
    if (c == 1) ++boundary_degree[e.first], ++boundary_degree[e.second];
  }
  for (int v = 0; v < skin.num_vertices(); ++v)
    if (boundary_degree[v] != 0 && boundary_degree[v] != 2)
      throw InputError(file, "skin", "boundary vertex " + std::to_string(v) + " lies on " +
                                         std::to_string(boundary_degree[v]) + " boundary edges (expected 2: simple boundary loops)");
}

/// Whether a part looks like an eyeball: radius 9..16 mm and distances to its centroid within 8 %.
bool sphere_like(const TriMesh& m, V3* centre) {
  if (m.num_vertices() < 20) return false;
  const V3 c = m.V.colwise().mean().transpose();
  const Eigen::VectorXd r = (m.V.rowwise() - c.transpose()).rowwise().norm();
  const double mean = r.mean();
  const double sd = std::sqrt((r.array() - mean).square().mean());
  if (centre) *centre = c;
  return mean >= 9.0 && mean <= 16.0 && sd <= 0.08 * mean;
}

/// Role of a non-skin part by name, else by geometry: "eyeball", "teeth", "gums", or "".
std::string part_role(const RigPart& p, const TriMesh& mm) {
  const std::string n = lower(p.name);
  if (contains(n, "teeth") || contains(n, "tooth")) return "teeth";
  if (contains(n, "gum") || contains(n, "tongue")) return "gums";
  const bool eye_word = contains(n, "eyeball") || (contains(n, "eye") && !contains(n, "lash") && !contains(n, "blend") &&
                                                   !contains(n, "occlusion") && !contains(n, "lacrimal") &&
                                                   !contains(n, "brow") && !contains(n, "lid") && !contains(n, "socket"));
  if (eye_word && sphere_like(mm, nullptr)) return "eyeball";
  if (contains(n, "eyeball")) return "eyeball";
  if (n.find_first_of("abcdefghijklmnopqrstuvwxyz") == std::string::npos || contains(n, "mesh_"))
    if (sphere_like(mm, nullptr)) return "eyeball";
  return "";
}

/// Whether the canonical ARKit shape has a side (Left/Right).
bool sided(const std::string& canonical) {
  const auto ends = [&](const char* s) {
    const std::size_t n = std::char_traits<char>::length(s);
    return canonical.size() > n && canonical.compare(canonical.size() - n, n, s) == 0;
  };
  return ends("Left") || ends("Right");
}

/// `name` without a trailing side marker (_L, _R, Left, Right, _Left, _Right; any case), or "".
std::string strip_side(const std::string& name) {
  const std::string l = lower(name);
  for (const char* suf : {"_left", "_right", "left", "right", "_l", "_r"}) {
    const std::size_t n = std::char_traits<char>::length(suf);
    if (l.size() > n && l.compare(l.size() - n, n, suf) == 0) return name.substr(0, name.size() - n);
  }
  return "";
}

}  // namespace

SourceRig read_source_rig(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) return read_obj_folder(path);
  const std::string ext = lower(path.extension().string());
  if (ext != ".glb" && ext != ".gltf")
    throw InputError(path.string(), "", "unknown rig format (expected a .glb, a .gltf or a folder with neutral.obj)");
  SourceRig rig;
  rig.file = path.string();
  rig.format = "gltf";
  rig.default_units = "m";
  for (GltfMesh& g : read_gltf_meshes(path)) {
    RigPart p;
    p.name = g.name;
    p.mesh.V = std::move(g.V);
    p.mesh.F = std::move(g.F);
    p.target_names = std::move(g.target_names);
    p.deltas = std::move(g.deltas);
    rig.parts.push_back(std::move(p));
  }
  return rig;
}

PreparedRig prepare_rig(const SourceRig& rig, const ImportOptions& options) {
  const std::string& file = rig.file;
  const std::string units = options.units.empty() ? rig.default_units : options.units;
  const double to_mm = metres_per_unit_factor_mm(units, file);
  PreparedRig out;
  Json rep;
  rep["file"] = file;
  rep["format"] = rig.format;
  rep["units"] = units;
  rep["mm_per_unit"] = to_mm;

  // ---- the skin ----
  int skin = -1;
  if (!options.skin_mesh.empty()) {
    for (std::size_t i = 0; i < rig.parts.size() && skin < 0; ++i)
      if (rig.parts[i].name == options.skin_mesh) skin = static_cast<int>(i);
    for (std::size_t i = 0; i < rig.parts.size() && skin < 0; ++i)
      if (lower(rig.parts[i].name) == lower(options.skin_mesh)) skin = static_cast<int>(i);
    if (skin < 0) {
      std::string names;
      for (const RigPart& p : rig.parts) names += (names.empty() ? "" : ", ") + p.name;
      throw InputError(file, "--skin-mesh", "no mesh named '" + options.skin_mesh + "' (expected one of: " + names + ")");
    }
    rep["skin_rule"] = "--skin-mesh";
  } else {
    for (std::size_t i = 0; i < rig.parts.size(); ++i)
      if (max_motion(rig.parts[i]) > 0 &&
          (skin < 0 || rig.parts[i].mesh.num_vertices() > rig.parts[skin].mesh.num_vertices()))
        skin = static_cast<int>(i);
    if (skin < 0)
      throw InputError(file, "morph targets",
                       "no mesh has morph targets that move it (expected the ARKit blendshapes as morph targets)");
    rep["skin_rule"] = "the largest mesh moved by the morph targets";
  }
  const RigPart& sp = rig.parts[skin];
  if (sp.deltas.empty() || max_motion(sp) == 0)
    throw InputError(file, "morph targets",
                     "skin mesh '" + sp.name + "' has no morph targets that move it (expected the ARKit blendshapes)");
  if (sp.mesh.num_vertices() < 100)
    throw InputError(file, "skin", "mesh '" + sp.name + "' has " + std::to_string(sp.mesh.num_vertices()) +
                                       " vertices (expected at least 100)");
  if (!sp.mesh.V.allFinite()) throw InputError(file, "skin", "non-finite coordinates (expected finite numbers)");
  out.skin.V = sp.mesh.V * to_mm;
  out.skin.F = sp.mesh.F;
  const double height = bbox_extent(out.skin.V).y();
  if (!(height >= 100.0 && height <= 800.0))
    throw InputError(file, "--units", "skin is " + std::to_string(height) + " mm tall in " + units +
                                          " (expected 100..800 mm: give --units m, cm or mm)");
  check_manifold_with_boundary(out.skin, file);
  rep["skin"] = {{"mesh", sp.name}, {"vertices", out.skin.num_vertices()}, {"faces", out.skin.num_faces()},
                 {"height_mm", height}};

  // ---- closed for the wraps and the clearance tests ----
  // Self-intersections of the rig's own skin (real rigs have some, e.g. where the lids meet
  // the eye sockets) are reported, not refused: the checks measure what they do.
  const auto self_pairs = self_intersecting_faces(out.skin);
  const int self = static_cast<int>(self_pairs.size());
  {
    Json where = Json::array();
    V3 lo = V3::Constant(1e300), hi = V3::Constant(-1e300);
    for (const auto& [a, b] : self_pairs)
      for (int f : {a, b})
        for (int k = 0; k < 3; ++k) lo = lo.cwiseMin(out.skin.V.row(out.skin.F(f, k)).transpose()), hi = hi.cwiseMax(out.skin.V.row(out.skin.F(f, k)).transpose());
    rep["skin_self_intersections"] = {{"face_pairs", self}};
    if (self > 0) {
      rep["skin_self_intersections"]["box_mm"] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), hi.z()}};
      log::warn("import: the rig's skin has %d pairs of intersecting faces within (%.1f %.1f %.1f)..(%.1f %.1f %.1f) mm",
                self, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
    }
  }
  out.closed_skin = close_boundary_loops(out.skin, &out.boundary_loops);
  if (out.boundary_loops > 0) {
    const int self_closed = count_self_intersections(out.closed_skin) - self;
    if (self_closed > 0)
      throw InputError(file, "skin", "closing its " + std::to_string(out.boundary_loops) + " boundary loop(s) by a fan gives " +
                                         std::to_string(self_closed) + " intersecting face pairs (expected a neck cut that a fan to its centroid closes)");
  }
  rep["skin"]["boundary_loops_closed"] = out.boundary_loops;

  // ---- shapes onto the 52 ARKit names ----
  const auto& names = arkit_names();
  out.blendshapes.names.assign(names.begin(), names.end());
  out.blendshapes.deltas.assign(52, RowMatX3d::Zero(out.skin.num_vertices(), 3));
  std::vector<std::vector<std::string>> source(52);
  Json unknown = Json::array(), duplicates = Json::array();
  for (std::size_t t = 0; t < sp.target_names.size(); ++t) {
    const std::string& n = sp.target_names[t];
    int i = arkit_index(n);
    bool half = false;
    if (i < 0) {
      const std::string base = strip_side(n);
      const int j = base.empty() ? -1 : arkit_index(base);
      if (j >= 0 && !sided(names[j])) i = j, half = true;
    }
    if (i < 0) {
      unknown.push_back(n);
      continue;
    }
    if (!half && !source[i].empty()) {
      duplicates.push_back(n);
      continue;
    }
    out.blendshapes.deltas[i] += sp.deltas[t] * to_mm;
    source[i].push_back(n);
  }
  Json mapping = Json::object(), halves = Json::object(), missing = Json::array();
  for (int i = 0; i < 52; ++i) {
    if (source[i].empty()) missing.push_back(names[i]);
    else if (source[i].size() == 1) mapping[names[i]] = source[i][0];
    else halves[names[i]] = source[i];
  }
  rep["shapes"] = {{"source_targets", static_cast<int>(sp.target_names.size())},
                   {"mapped", 52 - static_cast<int>(missing.size())},
                   {"one_to_one", mapping},
                   {"summed_halves", halves},
                   {"missing_zero", missing},
                   {"unknown_ignored", unknown},
                   {"duplicates_ignored", duplicates}};
  if (!missing.empty()) log::warn("import: %d ARKit shapes missing (zero): %s", static_cast<int>(missing.size()), missing.dump().c_str());
  if (!unknown.empty()) log::warn("import: %d unknown shapes ignored: %s", static_cast<int>(unknown.size()), unknown.dump().c_str());

  // ---- other parts ----
  Json parts = Json::array();
  std::vector<TriMesh> eyeballs;
  for (std::size_t i = 0; i < rig.parts.size(); ++i) {
    if (static_cast<int>(i) == skin) continue;
    TriMesh mm = rig.parts[i].mesh;
    mm.V *= to_mm;
    if (!mm.V.allFinite()) throw InputError(file, "meshes", "mesh '" + rig.parts[i].name + "' has non-finite coordinates");
    const std::string role = part_role(rig.parts[i], mm);
    Json e = {{"mesh", rig.parts[i].name}, {"vertices", mm.num_vertices()}, {"role", role.empty() ? "ignored" : role},
              {"max_motion_mm", max_motion(rig.parts[i]) * to_mm}};
    if (role == "eyeball") {
      V3 c;
      sphere_like(mm, &c);
      e["centre_mm"] = {c.x(), c.y(), c.z()};
      eyeballs.push_back(mm);
    }
    parts.push_back(e);
  }
  // Two eyeballs, one each side: the model's eyes (left = +X first).
  std::string eyes_used = "none recognised: the template's eyeballs, carried by the warp";
  if (eyeballs.size() == 2 && (eyeballs[0].V.col(0).mean() > 0) != (eyeballs[1].V.col(0).mean() > 0)) {
    if (eyeballs[0].V.col(0).mean() < 0) std::swap(eyeballs[0], eyeballs[1]);
    out.eyes.V.resize(eyeballs[0].num_vertices() + eyeballs[1].num_vertices(), 3);
    out.eyes.F.resize(eyeballs[0].num_faces() + eyeballs[1].num_faces(), 3);
    out.eyes.V << eyeballs[0].V, eyeballs[1].V;
    out.eyes.F << eyeballs[0].F, (eyeballs[1].F.array() + eyeballs[0].num_vertices()).matrix();
    eyes_used = "the rig's two eyeballs (fill the eye sockets; landmarks of the registration)";
  } else if (!eyeballs.empty()) {
    eyes_used = std::to_string(eyeballs.size()) + " eyeball(s), not one per side: the template's, carried by the warp";
  }
  rep["parts"] = parts;
  rep["eyes"] = eyes_used;
  rep["teeth_and_gums"] = "recognised and reported; the jaw is placed by the registered skin (teeth not used yet)";
  out.report = rep;
  return out;
}

std::vector<std::pair<std::string, int>> read_landmark_file(const std::filesystem::path& file, const HeadModel& tmpl,
                                                            int num_skin_vertices) {
  Json j;
  try {
    j = read_json(file);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(file.string(), "", std::string("not a JSON object of landmark names to vertex indices: ") + e.what());
  }
  if (!j.is_object())
    throw InputError(file.string(), "", "expected a JSON object {\"nose_tip\": VERTEX, ...}");
  std::set<std::string> known;
  std::string list;
  for (const Landmark& l : tmpl.landmarks) known.insert(l.name), list += (list.empty() ? "" : ", ") + l.name;
  std::vector<std::pair<std::string, int>> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!known.count(it.key()))
      throw InputError(file.string(), it.key(), "unknown landmark (expected one of: " + list + ")");
    if (!it.value().is_number_integer())
      throw InputError(file.string(), it.key(), "expected a vertex index (integer)");
    const long long v = it.value().get<long long>();
    if (v < 0 || v >= num_skin_vertices)
      throw InputError(file.string(), it.key(), "vertex " + std::to_string(v) + " (expected 0.." +
                                                    std::to_string(num_skin_vertices - 1) + ")");
    out.emplace_back(it.key(), static_cast<int>(v));
  }
  return out;
}

TriMesh close_boundary_loops(const TriMesh& skin, int* loops) {
  // Boundary half-edges a -> b (in a face, reverse in none); next[a] = b walks each loop.
  std::set<std::pair<int, int>> half;
  for (int f = 0; f < skin.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) half.insert({skin.F(f, k), skin.F(f, (k + 1) % 3)});
  std::map<int, int> next;
  for (const auto& [a, b] : half)
    if (!half.count({b, a})) next[a] = b;
  TriMesh out = skin;
  std::vector<V3> centres;
  std::vector<Eigen::RowVector3i> faces;
  std::set<int> seen;
  for (const auto& [start, unused] : next) {
    if (seen.count(start)) continue;
    std::vector<int> loop;
    for (int v = start; !seen.count(v); v = next.at(v)) {
      seen.insert(v);
      loop.push_back(v);
      if (!next.count(v)) break;
    }
    V3 c = V3::Zero();
    for (int v : loop) c += skin.V.row(v).transpose() / static_cast<double>(loop.size());
    const int ci = skin.num_vertices() + static_cast<int>(centres.size());
    centres.push_back(c);
    // Face (b, a, c) for boundary edge a -> b: the cap's orientation agrees with the skin's.
    for (int a : loop) faces.emplace_back(next.at(a), a, ci);
  }
  out.V.conservativeResize(skin.num_vertices() + static_cast<int>(centres.size()), 3);
  for (std::size_t i = 0; i < centres.size(); ++i) out.V.row(skin.num_vertices() + i) = centres[i].transpose();
  out.F.conservativeResize(skin.num_faces() + static_cast<int>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) out.F.row(skin.num_faces() + i) = faces[i];
  if (loops) *loops = static_cast<int>(centres.size());
  return out;
}

namespace {

/// Components of faces `keep` (face adjacency through shared edges); returns a label per face
/// (-1 where !keep) and the component sizes.
std::vector<int> face_components(const TriMesh& m, const std::vector<char>& keep, std::vector<int>* sizes) {
  std::map<std::pair<int, int>, std::vector<int>> by_edge;
  for (int f = 0; f < m.num_faces(); ++f)
    if (keep[f])
      for (int k = 0; k < 3; ++k) {
        const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
        by_edge[{std::min(a, b), std::max(a, b)}].push_back(f);
      }
  std::vector<int> label(m.num_faces(), -1);
  sizes->clear();
  for (int s = 0; s < m.num_faces(); ++s) {
    if (!keep[s] || label[s] >= 0) continue;
    const int id = static_cast<int>(sizes->size());
    int count = 0;
    std::vector<int> stack = {s};
    label[s] = id;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      ++count;
      for (int k = 0; k < 3; ++k) {
        const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
        for (int g : by_edge[{std::min(a, b), std::max(a, b)}])
          if (label[g] < 0) label[g] = id, stack.push_back(g);
      }
    }
    sizes->push_back(count);
  }
  return label;
}

}  // namespace

TriMesh outer_skin(const TriMesh& skin, const TriMesh& eyes, std::vector<int>* vertex_map, Json* report) {
  // Hidden vertices: the ray along the outward normal meets the (closed) skin or the eyes again.
  const TriMesh closed = close_boundary_loops(skin);
  const SurfaceQuery q(closed);
  std::unique_ptr<SurfaceQuery> qe;
  if (eyes.num_faces() > 0) qe = std::make_unique<SurfaceQuery>(eyes);
  const RowMatX3d N = vertex_normals(skin);
  std::vector<char> hidden(skin.num_vertices(), 0);
  for (int v = 0; v < skin.num_vertices(); ++v) {
    const V3 n = N.row(v).transpose();
    if (n.norm() < 0.5) continue;
    const V3 p = skin.V.row(v).transpose() + 1e-3 * n;
    hidden[v] = q.ray_hit(p, n, false) >= 0 || (qe && qe->ray_hit(p, n, false) >= 0);
  }
  // Faces with at most one hidden vertex; the largest component; hidden islands of fewer than
  // 200 faces inside it filled back (flicker of the ray test, not a socket).
  std::vector<char> keep(skin.num_faces(), 0);
  for (int f = 0; f < skin.num_faces(); ++f)
    keep[f] = hidden[skin.F(f, 0)] + hidden[skin.F(f, 1)] + hidden[skin.F(f, 2)] <= 1;
  std::vector<int> sizes;
  std::vector<int> label = face_components(skin, keep, &sizes);
  const int largest = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (int f = 0; f < skin.num_faces(); ++f) keep[f] = label[f] == largest;
  std::vector<char> drop(skin.num_faces());
  for (int f = 0; f < skin.num_faces(); ++f) drop[f] = !keep[f];
  std::vector<int> drop_sizes;
  const std::vector<int> drop_label = face_components(skin, drop, &drop_sizes);
  int filled = 0;
  for (int f = 0; f < skin.num_faces(); ++f)
    if (drop[f] && drop_sizes[drop_label[f]] < 200) keep[f] = 1, ++filled;
  // Compact, then close every boundary loop (neck cut, mouth slit, eye openings) by a fan.
  std::vector<int> index(skin.num_vertices(), -1);
  TriMesh part;
  int nf = 0, nv = 0;
  for (int f = 0; f < skin.num_faces(); ++f) nf += keep[f];
  part.F.resize(nf, 3);
  for (int f = 0, k = 0; f < skin.num_faces(); ++f) {
    if (!keep[f]) continue;
    for (int c = 0; c < 3; ++c) {
      int& i = index[skin.F(f, c)];
      if (i < 0) i = nv++;
      part.F(k, c) = i;
    }
    ++k;
  }
  part.V.resize(nv, 3);
  for (int v = 0; v < skin.num_vertices(); ++v)
    if (index[v] >= 0) part.V.row(index[v]) = skin.V.row(v);
  // The seen part of a manifold skin can still pinch at a vertex (two openings touching): a
  // limit of this method, not bad input.
  try {
    check_manifold_with_boundary(part, "outer skin");
  } catch (const InputError& e) {
    throw std::runtime_error(std::string("import: the rig's outer skin cannot be closed: ") + e.what());
  }
  int loops = 0;
  TriMesh out = close_boundary_loops(part, &loops);
  if (vertex_map) *vertex_map = index;
  if (report)
    *report = {{"hidden_vertices", static_cast<int>(std::count(hidden.begin(), hidden.end(), 1))},
               {"faces_kept", nf}, {"faces_dropped", skin.num_faces() - nf}, {"faces_filled_back", filled},
               {"loops_closed", loops}, {"self_intersections", count_self_intersections(out)}};
  return out;
}

namespace {

int argmax_column(const RowMatX3d& V, int col, int n) {
  int best = 0;
  for (int v = 1; v < n; ++v)
    if (V(v, col) > V(best, col)) best = v;
  return best;
}

int nearest_vertex(const RowMatX3d& V, int n, const V3& p) {
  int best = 0;
  double bd = 1e300;
  for (int v = 0; v < n; ++v) {
    const double d = (V.row(v).transpose() - p).squaredNorm();
    if (d < bd) bd = d, best = v;
  }
  return best;
}

int template_landmark(const HeadModel& tmpl, const std::string& name) {
  for (const Landmark& l : tmpl.landmarks)
    if (l.name == name) return l.skin_vertex;
  return -1;
}

}  // namespace

HeadModel import_model(const HeadModel& tmpl, const PreparedRig& rig,
                       const std::vector<std::pair<std::string, int>>& landmarks, const ImportOptions& options,
                       const std::string& name, Json* report) {
  Json times = Json::object();
  Timer timer;
  const int n = rig.skin.num_vertices();
  const TriMesh& target = rig.closed_skin;

  // ---- landmarks ----
  std::vector<VertexPair> pairs;
  Eigen::Matrix4d initial = Eigen::Matrix4d::Identity();
  bool use_initial = false;
  Json lm_report;
  if (!landmarks.empty()) {
    for (const auto& [lname, v] : landmarks) pairs.push_back({lname, template_landmark(tmpl, lname), v});
    lm_report["method"] = "--landmarks file: similarity and RBF on the given pairs";
  } else {
    int t_nose = template_landmark(tmpl, "nose_tip");
    if (t_nose < 0) t_nose = argmax_column(tmpl.skin.V, 2, tmpl.skin.num_vertices());
    const int t_top = argmax_column(tmpl.skin.V, 1, tmpl.skin.num_vertices());
    const int r_nose = argmax_column(rig.skin.V, 2, n), r_top = argmax_column(rig.skin.V, 1, n);
    pairs.push_back({"nose_tip", t_nose, r_nose});
    pairs.push_back({"vertex", t_top, r_top});
    std::vector<V3> A = {tmpl.skin.V.row(t_nose).transpose(), tmpl.skin.V.row(t_top).transpose()};
    std::vector<V3> B = {rig.skin.V.row(r_nose).transpose(), rig.skin.V.row(r_top).transpose()};
    bool eyes = false;
    if (rig.eyes.num_vertices() > 0 && tmpl.eyes.num_vertices() > 0) {
      HeadModel tmp;
      tmp.eyes = rig.eyes;
      const auto re = eyeball_centres(tmp), te = eyeball_centres(tmpl);
      for (int s = 0; s < 2; ++s) A.push_back(te[s]), B.push_back(re[s]);
      eyes = true;
    }
    RowMatX3d Am(A.size(), 3), Bm(B.size(), 3);
    for (std::size_t i = 0; i < A.size(); ++i) Am.row(i) = A[i].transpose(), Bm.row(i) = B[i].transpose();
    initial = similarity_from_points(Am, Bm);
    use_initial = true;
    lm_report["method"] = std::string("automatic: nose tip (largest z), top of the head (largest y)") +
                          (eyes ? ", eyeball centres" : "") + " -> similarity; nose tip and top as registration pairs";
  }
  Json reg;
  const RowMatX3d registered =
      register_surface(tmpl.skin, target, pairs, options.registration, use_initial ? &initial : nullptr, &reg);
  times["registration"] = timer.seconds();
  timer.reset();

  // The skin the anatomy is fitted into: the rig's outer skin (sockets off, openings closed).
  std::vector<int> outer_index;
  Json outer_report;
  FitTarget ft;
  ft.skin = outer_skin(rig.skin, rig.eyes, &outer_index, &outer_report);
  ft.warp_target = registered;
  ft.eyes = rig.eyes;
  times["outer_skin"] = timer.seconds();
  timer.reset();

  // Every template landmark onto the rig vertex nearest its registered vertex (given ones kept).
  std::map<std::string, int> given(landmarks.begin(), landmarks.end());
  std::vector<int> rig_vertex;
  Json lms = Json::array();
  for (const Landmark& l : tmpl.landmarks) {
    const V3 p = registered.row(l.skin_vertex).transpose();
    const auto it = given.find(l.name);
    const int v = it != given.end() ? it->second : nearest_vertex(rig.skin.V, n, p);
    rig_vertex.push_back(v);
    const int o = outer_index[v] >= 0 ? outer_index[v] : nearest_vertex(ft.skin.V, ft.skin.num_vertices(), rig.skin.V.row(v).transpose());
    ft.landmark_vertices.push_back(o);
    lms.push_back({{"name", l.name}, {"rig_vertex", v}, {"source", it != given.end() ? "file" : "registration"},
                   {"distance_to_registered_mm", (rig.skin.V.row(v).transpose() - p).norm()},
                   {"on_outer_skin", outer_index[v] >= 0}});
  }
  lm_report["landmarks"] = lms;

  // ---- fit's path ----
  Json fit;
  HeadModel m = fit_model_to(tmpl, ft, name, options.fit, &fit);
  times["fit"] = fit["timings_s"];
  timer.reset();

  // ---- the rig's own topology: its skin (sockets included), landmarks on it, its shapes ----
  const TriMesh outer = m.skin;
  m.skin = rig.skin;
  for (std::size_t i = 0; i < m.landmarks.size(); ++i) m.landmarks[i].skin_vertex = rig_vertex[i];
  embed_skin(m);
  m.blendshapes = rig.blendshapes;
  times["embedding"] = timer.seconds();
  timer.reset();

  // What crosses what: the bone and muscles against the outer skin (must not) and against the
  // whole rig skin (its mouth socket lines the teeth: reported); outer vertices outside the tets.
  int outer_outside = 0;
  for (int v = 0; v < n; ++v) outer_outside += outer_index[v] >= 0 && m.embedding.dist[v] > 0;
  Json cross = {{"skull_crosses_outer_skin", surfaces_intersect(m.skull, outer)},
                {"muscles_cross_outer_skin", surfaces_intersect(m.muscles, outer)},
                {"skull_crosses_rig_skin", surfaces_intersect(m.skull, rig.skin)},
                {"muscles_cross_rig_skin", surfaces_intersect(m.muscles, rig.skin)},
                {"outer_skin_vertices_outside_tets", outer_outside},
                {"socket_vertices", static_cast<int>(std::count(outer_index.begin(), outer_index.end(), -1))}};
  times["intersections"] = timer.seconds();
  if (report)
    *report = {{"registration", reg}, {"landmarks", lm_report}, {"outer_skin", outer_report}, {"intersections", cross},
               {"fit", fit["fit"]}, {"timings_s", times}};
  return m;
}

}  // namespace softdeca::lhm
