// fit_model(): the template's layered head model fitted to a new skin in template topology
// (paper Sec. 3.1.2; DESIGN §3 "Fitting").
//
//  1. warp      f = RBF(template skin -> new skin) on farthest-point centres (landmarks first);
//               skull, muscles (and their origin/insertion), landmark skull points, jaw pivot
//               and axis follow f; each eyeball follows f as a similarity (its centre warped,
//               its radius scaled by det(Jf)^(1/3)) so it stays a sphere.
//  2. skull     data-driven placement from soft-tissue depth statistics: at each landmark with a
//               published range [lo, hi] (forensic.hpp) the warped depth d (skin vertex to the
//               nearest skull point; it carries the identity's local scale) is blended halfway
//               toward the published mean and clamped to the range:
//                   t = clamp(0.5 d + 0.5 (lo + hi) / 2, lo, hi);
//               the skull moves by (d - t) toward the skin at that landmark, and a second RBF
//               spreads these corrections smoothly over skull and muscles (zero at anchors far
//               from every landmark, e.g. the back of the cranium).
//  3. clearance every skull and muscle vertex closer than the required thickness to the skin
//               (or outside it) is pushed inward to that thickness; verified with CGAL
//               (surfaces_intersect) and repeated with a larger margin if needed.
//  4. rebuild   wraps (build_wraps), tets (template's layer count), embedding.
//  5. rig       blendshape deltas transferred by the warp's Jacobian: D'_v = Jf(S_v) D_v.
#include <algorithm>
#include <stdexcept>

#include "core/log.hpp"
#include "core/timer.hpp"
#include "lhm/forensic.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rbf.hpp"
#include "lhm/rig.hpp"

namespace softdeca::lhm {

using V3 = Eigen::Vector3d;

namespace {

/// Rows `idx` of V.
RowMatX3d rows(const RowMatX3d& V, const std::vector<int>& idx) {
  RowMatX3d out(idx.size(), 3);
  for (std::size_t i = 0; i < idx.size(); ++i) out.row(i) = V.row(idx[i]);
  return out;
}

/// Each eyeball (vertices split by the sign of x) moved as a similarity of the warp at its centre.
void warp_eyes(TriMesh& eyes, const RbfWarp& warp) {
  if (eyes.num_vertices() == 0) return;
  for (int s = 0; s < 2; ++s) {
    V3 c = V3::Zero();
    int n = 0;
    for (int v = 0; v < eyes.num_vertices(); ++v)
      if ((eyes.V(v, 0) > 0) == (s == 0)) c += eyes.V.row(v).transpose(), ++n;
    if (!n) continue;
    c /= n;
    const V3 c2 = warp.apply(c);
    const double scale = std::cbrt(std::max(1e-6, warp.jacobian(c).determinant()));
    for (int v = 0; v < eyes.num_vertices(); ++v)
      if ((eyes.V(v, 0) > 0) == (s == 0)) eyes.V.row(v) = (c2 + scale * (V3(eyes.V.row(v).transpose()) - c)).transpose();
  }
}

/// Step 2: depth-statistics correction of skull (and muscles, pivot); returns a JSON report.
Json place_skull(HeadModel& m) {
  Json report = Json::array();
  const SurfaceQuery skull(m.skull);
  std::vector<V3> from, to;
  for (const Landmark& l : m.landmarks) {
    double lo, hi;
    if (!forensic_depth_range(l.name, &lo, &hi)) continue;
    const V3 s = m.skin.V.row(l.skin_vertex).transpose();
    V3 p;
    const double d = skull.distance(s, &p);
    const double t = std::clamp(0.5 * d + 0.25 * (lo + hi), lo, hi);
    if (d < 1e-9) continue;
    from.push_back(p);
    to.push_back(p + (d - t) * (s - p) / d);
    report.push_back({{"landmark", l.name}, {"warped_depth_mm", d}, {"target_depth_mm", t}});
  }
  if (from.size() < 5) return report;
  // Zero-correction anchors: skull vertices at least 45 mm from every corrected point.
  std::vector<int> far;
  for (int v = 0; v < m.skull.num_vertices(); ++v) {
    const V3 x = m.skull.V.row(v).transpose();
    bool ok = true;
    for (const V3& p : from) ok = ok && (x - p).norm() > 45.0;
    if (ok) far.push_back(v);
  }
  RowMatX3d far_pts = rows(m.skull.V, far);
  const std::vector<int> pick = farthest_point_sample(far_pts, 40);
  const int n = static_cast<int>(from.size() + pick.size());
  RowMatX3d C(n, 3), T(n, 3);
  for (std::size_t i = 0; i < from.size(); ++i) C.row(i) = from[i].transpose(), T.row(i) = to[i].transpose();
  for (std::size_t i = 0; i < pick.size(); ++i) C.row(from.size() + i) = T.row(from.size() + i) = far_pts.row(pick[i]);
  const RbfWarp correction(C, T);
  m.skull.V = correction.apply(m.skull.V);
  m.muscles.V = correction.apply(m.muscles.V);
  for (Muscle& mu : m.muscle_table) {
    mu.origin = correction.apply(mu.origin);
    mu.insertion = correction.apply(mu.insertion);
  }
  m.jaw_pivot = correction.apply(m.jaw_pivot);
  return report;
}

/// Step 3: push vertices of `part` that are within `thickness` of the skin (or outside it)
/// inward to `thickness`. Returns the number of vertices moved.
int push_inside(TriMesh& part, const SurfaceQuery& skin, double thickness) {
  int moved = 0;
  const RowMatX3d N = vertex_normals(part);
  for (int v = 0; v < part.num_vertices(); ++v) {
    const V3 x = part.V.row(v).transpose();
    V3 c;
    const double d = skin.distance(x, &c);
    const bool inside = skin.inside(x);
    if (inside && d >= thickness) continue;
    V3 inward = inside ? V3(x - c) : V3(c - x);
    if (inward.norm() < 1e-9) inward = -N.row(v).transpose();
    part.V.row(v) = (c + thickness * inward.normalized()).transpose();
    ++moved;
  }
  return moved;
}

/// Minimum, over vertices of `part` inside the skin, of their distance to the skin (mm);
/// negative when some vertex is outside.
double min_clearance(const TriMesh& part, const SurfaceQuery& skin) {
  double lo = 1e300;
  for (int v = 0; v < part.num_vertices(); ++v) {
    const V3 x = part.V.row(v).transpose();
    const double d = skin.distance(x);
    lo = std::min(lo, skin.inside(x) ? d : -d);
  }
  return lo;
}

}  // namespace

HeadModel fit_model(const HeadModel& tmpl, const TriMesh& skin, const std::string& name, const FitOptions& options) {
  return fit_model(tmpl, skin, name, options, nullptr);
}

HeadModel fit_model(const HeadModel& tmpl, const TriMesh& skin, const std::string& name, const FitOptions& options,
                    Json* report) {
  if (skin.num_vertices() != tmpl.skin.num_vertices())
    throw std::invalid_argument("fit_model: skin has " + std::to_string(skin.num_vertices()) +
                                " vertices, the template " + std::to_string(tmpl.skin.num_vertices()));
  Json times = Json::object(), info = Json::object();
  Timer timer;
  auto lap = [&](const char* stage) {
    times[stage] = timer.seconds();
    log::info("fit %s: %s %.2f s", name.c_str(), stage, times[stage].get<double>());
    timer.reset();
  };

  HeadModel m = tmpl;
  m.identity = name;
  m.skin.V = skin.V;

  // 1. warp
  std::vector<int> seeds;
  for (const Landmark& l : tmpl.landmarks) seeds.push_back(l.skin_vertex);
  const std::vector<int> centres = farthest_point_sample(tmpl.skin.V, options.max_centres, seeds);
  const RbfWarp warp(rows(tmpl.skin.V, centres), rows(skin.V, centres));
  info["rbf_centres"] = warp.num_centres();
  info["rbf_centre_residual_mm"] = warp.centre_residual();
  lap("rbf_solve");
  m.skull.V = warp.apply(tmpl.skull.V);
  m.muscles.V = warp.apply(tmpl.muscles.V);
  for (Muscle& mu : m.muscle_table) {
    mu.origin = warp.apply(mu.origin);
    mu.insertion = warp.apply(mu.insertion);
  }
  m.jaw_axis = (warp.jacobian(tmpl.jaw_pivot) * tmpl.jaw_axis).normalized();
  m.jaw_pivot = warp.apply(tmpl.jaw_pivot);
  warp_eyes(m.eyes, warp);
  lap("warp");

  // 2. skull placement from depth statistics
  info["skull_placement"] = place_skull(m);
  lap("skull_placement");

  // 3. clearance: skull and muscles strictly inside the skin
  {
    const SurfaceQuery q(m.skin);
    const SurfaceQuery q0(tmpl.skin);
    const double need_skull = std::min(options.min_thickness_mm, std::max(0.2, min_clearance(tmpl.skull, q0)));
    const double need_muscle = std::min(options.min_thickness_mm, std::max(0.2, min_clearance(tmpl.muscles, q0)));
    int moved_skull = 0, moved_muscle = 0, rounds = 0;
    for (double margin = 1.0; rounds < 4; margin *= 1.5, ++rounds) {
      moved_skull += push_inside(m.skull, q, need_skull * margin);
      moved_muscle += push_inside(m.muscles, q, need_muscle * margin);
      if (!surfaces_intersect(m.skin, m.skull) && !surfaces_intersect(m.skin, m.muscles)) break;
    }
    info["clearance"] = {{"skull_required_mm", need_skull}, {"muscle_required_mm", need_muscle},
                         {"skull_vertices_moved", moved_skull}, {"muscle_vertices_moved", moved_muscle},
                         {"rounds", rounds + 1}, {"skull_min_mm", min_clearance(m.skull, q)},
                         {"muscles_min_mm", min_clearance(m.muscles, q)}};
    // Landmark skull points: nearest point of the final skull.
    const SurfaceQuery qs(m.skull);
    for (Landmark& l : m.landmarks) {
      V3 p;
      qs.distance(m.skin.V.row(l.skin_vertex).transpose(), &p);
      l.skull_point = p;
    }
  }
  lap("clearance");

  // 4. wraps, tets, embedding
  build_wraps(m, tmpl.level, options.min_thickness_mm);
  lap("wraps");
  build_tet_layers(m, std::max(1, tmpl.tets.layers_per_tissue));
  lap("tets");
  embed_skin(m);
  lap("embedding");

  // 5. rig transfer: D'_v = Jf(S_v) D_v
  if (tmpl.blendshapes.deltas.size() == tmpl.blendshapes.names.size() && !tmpl.blendshapes.deltas.empty()) {
    const int n = tmpl.skin.num_vertices();
    for (auto& D : m.blendshapes.deltas) D.setZero();
    for (int v = 0; v < n; ++v) {
      bool any = false;
      for (const auto& D : tmpl.blendshapes.deltas) any = any || D.row(v).squaredNorm() > 0;
      if (!any) continue;
      const Eigen::Matrix3d J = warp.jacobian(tmpl.skin.V.row(v).transpose());
      for (std::size_t i = 0; i < tmpl.blendshapes.deltas.size(); ++i)
        m.blendshapes.deltas[i].row(v) = (J * tmpl.blendshapes.deltas[i].row(v).transpose()).transpose();
    }
  }
  lap("blendshapes");
  if (report) *report = {{"timings_s", times}, {"fit", info}};
  return m;
}

}  // namespace softdeca::lhm
