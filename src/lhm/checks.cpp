// check_model(): every invariant of the layered head model (DESIGN §3, issue 2) measured and
// reported as JSON. Hard invariants that fail go to "problems" (and "ok": false); soft targets
// (tissue depths outside the forensic ranges, poor tet quality) go to "warnings".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lhm/forensic.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/tet_layers.hpp"

namespace softdeca::lhm {
namespace {

/// Linear-interpolated percentile q in [0, 100] of `x` (sorted copy).
double percentile(std::vector<double> x, double q) {
  if (x.empty()) return std::nan("");
  std::sort(x.begin(), x.end());
  const double pos = q / 100.0 * static_cast<double>(x.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < x.size() ? (1 - f) * x[i] + f * x[i + 1] : x[i];
}

Json percentiles(const std::vector<double>& x) {
  Json j;
  for (int q : {5, 25, 50, 75, 95}) j["p" + std::to_string(q)] = percentile(x, q);
  return j;
}

Json vf(const TriMesh& m) { return {{"vertices", m.num_vertices()}, {"faces", m.num_faces()}}; }

// Published soft-tissue depth (skin to bone, mm) per landmark: approximate adult ranges (both
// sexes, normal BMI, about mean +- 2 SD) compiled from De Greef et al. 2006 (Forensic Sci. Int.
// 157, ultrasound, 967 adults) and Stephan & Simpson 2008 (J. Forensic Sci. 53, pooled
// "T-tables"); nose tip: pronasale to the nearest bone (nasal projection). Landmarks without a
// published figure (lids, eye centre, nostrils) are reported without a range.
struct DepthRange {
  const char* name;
  double lo, hi;
};
constexpr DepthRange kForensicDepth[] = {
    {"forehead", 3.0, 7.5},      {"glabella", 4.0, 8.0},       {"nasion", 4.5, 9.0},
    {"rhinion", 1.5, 4.5},       {"nose_tip", 15.0, 32.0},     {"subnasale", 10.0, 19.0},
    {"upper_lip", 9.0, 16.0},    {"lower_lip", 10.0, 17.0},    {"chin", 8.0, 15.0},
    {"menton", 5.0, 11.0},       {"cheek", 8.0, 25.0},         {"zygion", 4.0, 10.0},
    {"jaw_angle", 8.0, 22.0},    {"temple", 6.0, 18.0},        {"mouth_corner", 8.0, 16.0},
    {"brow_inner", 4.0, 9.0},    {"brow_outer", 4.0, 9.0},     {"lower_lid", 4.0, 12.0},
};

std::optional<DepthRange> forensic_range(const std::string& landmark) {
  std::string base = landmark;
  if (base.size() > 2 && (base.substr(base.size() - 2) == "_L" || base.substr(base.size() - 2) == "_R"))
    base.resize(base.size() - 2);
  for (const DepthRange& r : kForensicDepth)
    if (base == r.name) return r;
  return std::nullopt;
}

/// Skin vertices of the face: facing forward (normal z >= 0.3), between menton and forehead
/// heights when those landmarks exist, and within 10 mm of the skin wrap (drops the mouth
/// cavity and the eye sockets' depths).
std::vector<int> face_region(const HeadModel& m, const SurfaceQuery& skin_wrap) {
  double y_lo = -1e300, y_hi = 1e300;
  for (const Landmark& l : m.landmarks) {
    if (l.skin_vertex < 0 || l.skin_vertex >= m.skin.num_vertices()) continue;
    if (l.name == "menton") y_lo = m.skin.V(l.skin_vertex, 1);
    if (l.name == "forehead") y_hi = m.skin.V(l.skin_vertex, 1);
  }
  const RowMatX3d N = vertex_normals(m.skin);
  std::vector<int> out;
  for (int v = 0; v < m.skin.num_vertices(); ++v) {
    const double y = m.skin.V(v, 1);
    if (N(v, 2) < 0.3 || y < y_lo || y > y_hi) continue;
    if (skin_wrap.distance(m.skin.V.row(v).transpose()) > 10.0) continue;
    out.push_back(v);
  }
  return out;
}

/// Counts of the triangles of all tets: interior ones must appear twice, the boundary ones
/// (on skull_wrap and skin_wrap) once; anything else means a non-conforming split.
Json conformity(const TetMesh& mesh, int wrap_faces, std::vector<std::string>& problems) {
  std::vector<std::array<int, 3>> tri;
  tri.reserve(4 * mesh.num_tets());
  for (int t = 0; t < mesh.num_tets(); ++t)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> f;
      for (int i = 0, j = 0; i < 4; ++i)
        if (i != k) f[j++] = mesh.T(t, i);
      std::sort(f.begin(), f.end());
      tri.push_back(f);
    }
  std::sort(tri.begin(), tri.end());
  long once = 0, twice = 0, more = 0;
  for (std::size_t i = 0; i < tri.size();) {
    std::size_t j = i;
    while (j < tri.size() && tri[j] == tri[i]) ++j;
    (j - i == 1 ? once : j - i == 2 ? twice : more) += 1;
    i = j;
  }
  const bool ok = more == 0 && once == 2L * wrap_faces;
  if (!ok)
    problems.push_back("tet split not conforming: " + std::to_string(once) + " boundary triangles (expected " +
                       std::to_string(2L * wrap_faces) + "), " + std::to_string(more) +
                       " triangles in more than two tets");
  return {{"conforming", ok}, {"interior_triangles", twice}, {"boundary_triangles", once},
          {"overshared_triangles", more}};
}

/// Fraction of `inner`'s vertices strictly inside `outer` plus a surface-intersection test.
Json nesting(const char* inner_name, const TriMesh& inner, const char* outer_name, const TriMesh& outer,
             const SurfaceQuery& outer_query, std::vector<std::string>& problems) {
  int outside = 0;
  for (int v = 0; v < inner.num_vertices(); ++v)
    if (!outer_query.inside(inner.V.row(v).transpose())) ++outside;
  const bool cross = surfaces_intersect(inner, outer);
  if (cross || outside > 0)
    problems.push_back(std::string(inner_name) + " not strictly inside " + outer_name + ": " +
                       std::to_string(outside) + " vertices outside" + (cross ? ", surfaces intersect" : ""));
  return {{"inner", inner_name}, {"outer", outer_name}, {"surfaces_intersect", cross},
          {"inner_vertices_outside", outside}, {"ok", !cross && outside == 0}};
}

/// Bone outside the skull wrap (build_wraps keeps the skull wrap below the visible skin, so bone
/// closer to the skin than the clearance pokes out): counts per part and the deepest point. A
/// warning, not a problem: that bone counts as soft tissue in the FEM.
Json skull_outside_wrap(const HeadModel& m, const SurfaceQuery& q_skull_wrap, std::vector<std::string>& warnings) {
  int count[kNumSkullParts] = {}, total = 0;
  double depth = 0.0;
  for (int v = 0; v < m.skull.num_vertices(); ++v) {
    const Eigen::Vector3d p = m.skull.V.row(v).transpose();
    if (q_skull_wrap.inside(p)) continue;
    const int part = v < m.skull_part.size() ? m.skull_part[v] : 0;
    ++count[std::clamp(part, 0, kNumSkullParts - 1)];
    ++total;
    depth = std::max(depth, q_skull_wrap.distance(p));
  }
  Json parts;
  for (int k = 0; k < kNumSkullParts; ++k) parts[kSkullPartNames[k]] = count[k];
  if (total > 0) {
    char text[240];
    std::snprintf(text, sizeof text,
                  "%d skull vertices outside skull_wrap (cranium %d, mandible %d, teeth %d, spine %d), up to %.2f mm", total,
                  count[kCranium], count[kMandible], count[kUpperTeeth] + count[kLowerTeeth], count[kSpine], depth);
    warnings.push_back(text);
  }
  return {{"vertices", total}, {"of", m.skull.num_vertices()}, {"by_part", parts}, {"max_depth_mm", depth},
          {"why", "the skull wrap keeps below the visible skin (build_wraps skin clearance); bone closer to the "
                  "skin than that is soft tissue for the FEM"}};
}

// Adult ranges of the skull measurements (mm): bigonial breadth of the dry mandible about
// 90-100 (Martin's go-go; Farkas 1994 gives 94-104 mm on the living, over the soft tissue);
// vertex-menton of the skull (cranium + mandible, no spine) about 190-210.
constexpr double kBigonialRange[2] = {90.0, 100.0};
constexpr double kVertexMentonRange[2] = {190.0, 210.0};

Json point_json(const Eigen::Vector3d& p) { return Json::array({p.x(), p.y(), p.z()}); }

/// Gonion of one side (side = +1: the subject's left, x > 0; -1: right): among that side's
/// mandible vertices (|x| >= 10 mm, which leaves out the symphysis), those within 2 mm of the
/// extreme along the outward bisector b = (0, -1, -1) / sqrt 2 of the angle between a vertical
/// ramus and a horizontal lower border (the mandibular angle); of these the most lateral one
/// (largest side * x, the everted angle's outer surface). Returns false without mandible.
bool gonion(const HeadModel& m, int side, Eigen::Vector3d* out) {
  const Eigen::Vector3d b = Eigen::Vector3d(0, -1, -1).normalized();
  double best = -1e300;
  for (int v = 0; v < m.skull.num_vertices(); ++v)
    if (m.skull_part[v] == kMandible && side * m.skull.V(v, 0) >= 10.0)
      best = std::max(best, m.skull.V.row(v).dot(b));
  if (best == -1e300) return false;
  double lateral = -1e300;
  for (int v = 0; v < m.skull.num_vertices(); ++v) {
    if (m.skull_part[v] != kMandible || side * m.skull.V(v, 0) < 10.0) continue;
    if (m.skull.V.row(v).dot(b) < best - 2.0 || side * m.skull.V(v, 0) <= lateral) continue;
    lateral = side * m.skull.V(v, 0);
    *out = m.skull.V.row(v).transpose();
  }
  return true;
}

/// Skull measurements in the head frame (+Y up, +Z forward, +X the subject's left):
///   bigonial_breadth_mm  |gonion_L - gonion_R| (see gonion())
///   vertex_menton_mm     skull height along +Y: the highest cranium vertex (vertex) minus the
///                        lowest mandible vertex (menton); the spine is not part of the skull.
///   spine_y_extent_mm    the spine's height range (template version >= 3)
/// Outside the adult ranges: a warning (soft target, like the landmark depths).
Json skull_measurements(const HeadModel& m, std::vector<std::string>& warnings) {
  Json j;
  auto judge = [&](const char* name, double value, const double* range) {
    const bool in = value >= range[0] && value <= range[1];
    j[name] = {{"mm", value}, {"adult_range_mm", {range[0], range[1]}}, {"in_range", in}};
    if (!in) {
      char text[200];
      std::snprintf(text, sizeof text, "%s %.1f mm outside the adult range [%.0f, %.0f]", name, value, range[0], range[1]);
      warnings.push_back(text);
    }
  };
  Eigen::Vector3d gl, gr;
  if (gonion(m, +1, &gl) && gonion(m, -1, &gr)) {
    judge("bigonial_breadth", (gl - gr).norm(), kBigonialRange);
    j["bigonial_breadth"]["gonion_L"] = point_json(gl);
    j["bigonial_breadth"]["gonion_R"] = point_json(gr);
  }
  int top = -1, bottom = -1;
  for (int v = 0; v < m.skull.num_vertices(); ++v) {
    if (m.skull_part[v] == kCranium && (top < 0 || m.skull.V(v, 1) > m.skull.V(top, 1))) top = v;
    if (m.skull_part[v] == kMandible && (bottom < 0 || m.skull.V(v, 1) < m.skull.V(bottom, 1))) bottom = v;
  }
  if (top >= 0 && bottom >= 0) {
    judge("vertex_menton", m.skull.V(top, 1) - m.skull.V(bottom, 1), kVertexMentonRange);
    j["vertex_menton"]["vertex"] = point_json(m.skull.V.row(top).transpose());
    j["vertex_menton"]["menton"] = point_json(m.skull.V.row(bottom).transpose());
  }
  double lo = 1e300, hi = -1e300;
  for (int v = 0; v < m.skull.num_vertices(); ++v)
    if (m.skull_part[v] == kSpine) lo = std::min(lo, m.skull.V(v, 1)), hi = std::max(hi, m.skull.V(v, 1));
  if (hi >= lo) j["spine_y_extent_mm"] = {lo, hi};
  j["frame"] = "head frame: +Y up, +Z forward, +X the subject's left";
  j["measure"] =
      "bigonial: distance of the gonia, each the most lateral mandible vertex (|x| >= 10) within 2 mm of the "
      "extreme along (0,-1,-1)/sqrt2; vertex_menton: highest cranium vertex y minus lowest mandible vertex y "
      "(teeth and spine excluded)";
  return j;
}

}  // namespace

Json check_model(const HeadModel& m) {
  std::vector<std::string> problems, warnings;
  Json j;
  j["identity"] = m.identity;
  j["level"] = m.level;

  // ---- counts ----
  Json counts;
  counts["skin"] = vf(m.skin);
  counts["eyes"] = vf(m.eyes);
  {
    Json skull = vf(m.skull);
    const auto& names = kSkullPartNames;
    for (int p = 0; p < kNumSkullParts; ++p) {
      int nv = 0, nf = 0;
      for (int v = 0; v < m.skull_part.size(); ++v) nv += m.skull_part[v] == p;
      for (int f = 0; f < m.skull.num_faces(); ++f) nf += m.skull_part[m.skull.F(f, 0)] == p;
      skull["parts"][names[p]] = {{"vertices", nv}, {"faces", nf}};
    }
    counts["skull"] = skull;
  }
  counts["muscles"] = vf(m.muscles);
  counts["muscles"]["count"] = static_cast<int>(m.muscle_table.size());
  counts["skin_wrap"] = vf(m.skin_wrap);
  counts["muscle_wrap"] = vf(m.muscle_wrap);
  counts["skull_wrap"] = vf(m.skull_wrap);
  counts["landmarks"] = static_cast<int>(m.landmarks.size());

  const TetLayers& tl = m.tets;
  const int nt = tl.mesh.num_tets();
  {
    Json t;
    t["layers_per_tissue"] = tl.layers_per_tissue;
    t["nodes"] = tl.mesh.num_nodes();
    const char* cls[] = {"free", "cranium", "mandible"};
    for (int c = 0; c < 3; ++c) t["nodes_by_class"][cls[c]] = (tl.node_class.array() == c).count();
    t["tets"] = nt;
    t["tets_by_region"]["fat"] = (tl.region.array() == kFat).count();
    t["tets_by_region"]["muscle_layer"] = (tl.region.array() == kMuscleLayer).count();
    t["muscle_tets"] = (tl.muscle.array() >= 0).count();
    Json per_muscle = Json::object();
    for (std::size_t i = 0; i < m.muscle_table.size(); ++i)
      per_muscle[m.muscle_table[i].name] = (tl.muscle.array() == static_cast<int>(i)).count();
    t["tets_per_muscle"] = per_muscle;
    counts["tets"] = t;
    for (std::size_t i = 0; i < m.muscle_table.size(); ++i)
      if (per_muscle[m.muscle_table[i].name] == 0) warnings.push_back("muscle " + m.muscle_table[i].name + " has no tets");
  }
  j["counts"] = counts;
  if (m.skull_part.size() == m.skull.num_vertices()) j["skull_measurements"] = skull_measurements(m, warnings);

  // ---- tet volumes, quality, conformity ----
  if (nt > 0) {
    const Eigen::VectorXd vol = tet_volumes(tl.mesh);
    const Eigen::VectorXd q = tet_mean_ratio(tl.mesh);
    std::vector<double> v(vol.data(), vol.data() + nt), qv(q.data(), q.data() + nt);
    const double total = vol.sum();
    const double between = enclosed_volume(m.skin_wrap) - enclosed_volume(m.skull_wrap);
    const double rel = std::abs(total - between) / std::abs(between);
    j["tet_volume_mm3"] = {{"min", vol.minCoeff()},       {"median", percentile(v, 50)},
                           {"max", vol.maxCoeff()},       {"total", total},
                           {"between_wraps", between},   {"relative_difference", rel}};
    j["tet_quality"] = {{"measure", "mean ratio 12 (3V)^(2/3) / sum of squared edges, 1 = regular"},
                        {"min", q.minCoeff()}, {"p5", percentile(qv, 5)}, {"median", percentile(qv, 50)}};
    if (!(vol.minCoeff() > 0)) problems.push_back("non-positive tet volume " + std::to_string(vol.minCoeff()));
    if (!(rel < 1e-9)) problems.push_back("tet volume differs from the volume between the wraps by " + std::to_string(rel));
    if (q.minCoeff() < 0.02) warnings.push_back("worst tet mean ratio " + std::to_string(q.minCoeff()) + " < 0.02");
    j["tet_conformity"] = conformity(tl.mesh, m.skull_wrap.num_faces(), problems);
  } else {
    problems.push_back("no tets");
  }

  // ---- wraps: self-intersections, nesting, thickness ----
  {
    Json si;
    for (auto [name, w] : {std::pair{"skin_wrap", &m.skin_wrap}, {"muscle_wrap", &m.muscle_wrap},
                           {"skull_wrap", &m.skull_wrap}}) {
      const int n = count_self_intersections(*w);
      si[name] = n;
      if (n != 0) problems.push_back(std::string(name) + " has " + std::to_string(n) + " self-intersecting face pairs");
    }
    j["wrap_self_intersections"] = si;

    const SurfaceQuery q_skin_wrap(m.skin_wrap), q_muscle_wrap(m.muscle_wrap), q_skull_wrap(m.skull_wrap);
    Json nest = Json::array();
    j["skull_outside_skull_wrap"] = skull_outside_wrap(m, q_skull_wrap, warnings);
    nest.push_back(nesting("skull_wrap", m.skull_wrap, "muscle_wrap", m.muscle_wrap, q_muscle_wrap, problems));
    if (m.muscles.num_faces() > 0)
      nest.push_back(nesting("muscles", m.muscles, "muscle_wrap", m.muscle_wrap, q_muscle_wrap, problems));
    nest.push_back(nesting("muscle_wrap", m.muscle_wrap, "skin_wrap", m.skin_wrap, q_skin_wrap, problems));
    nest.push_back(nesting("skin", m.skin, "skin_wrap", m.skin_wrap, q_skin_wrap, problems));
    j["nesting"] = nest;

    // Layer thickness: min over the vertices of either surface of the distance to the other
    // (both directions, so a vertex of the outer wrap dipping towards the inner one counts).
    auto thickness = [](const TriMesh& a, const TriMesh& b) {
      return std::min(min_vertex_distance(a, b), min_vertex_distance(b, a));
    };
    const double t_sm = thickness(m.skull_wrap, m.muscle_wrap), t_ms = thickness(m.muscle_wrap, m.skin_wrap);
    j["min_layer_thickness_mm"] = {{"skull_wrap_to_muscle_wrap", t_sm},
                                   {"muscle_wrap_to_skin_wrap", t_ms},
                                   {"skull_to_skull_wrap", min_vertex_distance(m.skull, m.skull_wrap)},
                                   {"skin_to_skin_wrap", min_vertex_distance(m.skin, m.skin_wrap)}};
    if (!(std::min(t_sm, t_ms) > 0)) problems.push_back("zero layer thickness between wraps");

    // ---- soft-tissue depth: along the inward skin normal to the skull (forensic convention;
    // nearest-bone distance where the ray misses), see soft_tissue_depth ----
    if (m.skull.num_faces() > 0) {
      const TissueDepth tdv = soft_tissue_depth(m.skin, m.skull);
      std::vector<double> depth;
      const std::vector<int> face = face_region(m, q_skin_wrap);
      for (int v : face) depth.push_back(tdv.along_normal[v]);
      Json td;
      td["measure"] =
          "along the inward skin normal to the first skull hit (nearest bone where it misses or leaves the skin "
          "first); at the landmarks the normal of the skin within 3 mm";
      td["face"] = percentiles(depth);
      td["face"]["vertices"] = static_cast<int>(face.size());
      td["face"]["region"] = "skin vertices with normal z >= 0.3, between menton and forehead, within 10 mm of skin_wrap";
      // The landmarks: landmark_tissue_depths' probe (the inward skin normal over a 3 mm footprint,
      // not the one-ring vertex normal of soft_tissue_depth), on the landmarks with a valid vertex.
      HeadModel probe;
      probe.identity = m.identity;
      probe.skin = m.skin;
      probe.skull = m.skull;
      for (const Landmark& l : m.landmarks)
        if (l.skin_vertex >= 0 && l.skin_vertex < m.skin.num_vertices()) probe.landmarks.push_back(l);
      std::map<std::string, LandmarkDepth> at;
      for (const LandmarkDepth& x : landmark_tissue_depths(probe)) at[x.name] = x;
      Json lm = Json::array();
      int with_range = 0, inside = 0;
      for (const Landmark& l : m.landmarks) {
        Json e;
        e["name"] = l.name;
        if (l.skin_vertex < 0 || l.skin_vertex >= m.skin.num_vertices()) {
          problems.push_back("landmark " + l.name + " has no valid skin vertex");
          continue;
        }
        const LandmarkDepth& x = at.at(l.name);
        const double d = x.along_normal;
        e["depth_mm"] = d;
        e["nearest_bone_mm"] = x.nearest;
        e["ray_hit"] = x.ray_hit;
        if (auto r = forensic_range(l.name)) {
          const bool in = d >= r->lo && d <= r->hi;
          e["forensic_range_mm"] = {r->lo, r->hi};
          e["in_range"] = in;
          ++with_range;
          inside += in;
          if (!in) warnings.push_back("tissue depth at " + l.name + " " + std::to_string(d) + " mm outside [" +
                                      std::to_string(r->lo) + ", " + std::to_string(r->hi) + "]");
        }
        lm.push_back(e);
      }
      td["landmarks"] = lm;
      td["landmarks_in_range"] = inside;
      td["landmarks_with_range"] = with_range;
      td["ranges_source"] = "approx. adult ranges after De Greef et al. 2006 and Stephan & Simpson 2008";
      j["tissue_depth_mm"] = td;
    }
  }

  // ---- embedding ----
  {
    const Embedding& e = m.embedding;
    const int ns = m.skin.num_vertices();
    bool valid = e.tet.size() == ns && e.bary.rows() == ns;
    double sum_err = 0.0;
    if (valid)
      for (int v = 0; v < ns; ++v) {
        valid = valid && e.tet[v] >= 0 && e.tet[v] < nt && e.bary.row(v).allFinite();
        sum_err = std::max(sum_err, std::abs(e.bary.row(v).sum() - 1.0));
      }
    // Interpolating the rest nodes must give the skin for every vertex inside a tet.
    double max_err_inside = 0.0;
    if (valid)
      for (int v = 0; v < ns; ++v) {
        if (e.dist.size() == ns && e.dist[v] > 0) continue;
        Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
        for (int i = 0; i < 4; ++i) x += e.bary(v, i) * tl.mesh.V.row(tl.mesh.T(e.tet[v], i));
        max_err_inside = std::max(max_err_inside, (x - m.skin.V.row(v)).norm());
      }
    if (!valid) problems.push_back("embedding missing or invalid (tet index out of range or NaN)");
    if (valid && (sum_err > 1e-9 || max_err_inside > 1e-6))
      problems.push_back("embedding does not reproduce the skin (error " + std::to_string(max_err_inside) + " mm)");
    j["embedding"] = {{"skin_vertices", ns},
                      {"outside_any_tet", e.num_outside},
                      {"max_outside_distance_mm", e.max_outside_distance},
                      {"max_reproduction_error_mm", max_err_inside},
                      {"max_barycentric_sum_error", sum_err}};
  }

  j["ok"] = problems.empty();
  j["problems"] = problems;
  j["warnings"] = warnings;
  // "ok" first for readers of summary.json.
  Json ordered;
  ordered["ok"] = j["ok"];
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "ok") ordered[it.key()] = it.value();
  return ordered;
}

bool forensic_depth_range(const std::string& landmark, double* lo, double* hi) {
  const auto r = forensic_range(landmark);
  if (!r) return false;
  *lo = r->lo;
  *hi = r->hi;
  return true;
}

}  // namespace softdeca::lhm
