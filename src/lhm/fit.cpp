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
//               spreads these corrections smoothly over the skull (zero at anchors far from
//               every landmark, e.g. the back of the cranium); muscles follow it by their
//               share s / (s + b) of the tissue depth (s, b: distances to skin and skull), so
//               the tissue is compressed or stretched rather than carried through the skin.
//  3. clearance every skull and muscle vertex closer than the required thickness to the skin
//               (or outside it) is pushed inward to that thickness; verified face by face
//               (a Lipschitz bound proves most faces clear, CGAL's exact triangle test on the
//               skin's AABB tree decides the rest) and repeated with a larger margin if needed;
//               faces that still cross (long faces chording under an inward bulge of the skin)
//               move the part away from the skin around them, 0.5 mm a round.
//  4. rebuild   wraps (build_wraps), tets (template's layer count), embedding.
//  5. rig       blendshape deltas transferred by the warp's Jacobian: D'_v = Jf(S_v) D_v.
//
// fit_model_to() is the same path for a skin of another topology (softdeca import): the warp
// goes to the template skin registered onto that skin (FitTarget::warp_target), steps 2-4 use
// the skin itself (landmarks on its vertices), the rig's own eyeballs may replace the warped
// ones, and step 5 is skipped (the rig brings its own blendshapes). fit_model() calls it with
// the new skin as its own warp target.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/timer.hpp"
#include "lhm/forensic.hpp"
#include "lhm/geometry.hpp"
#include "lhm/import.hpp"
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

/// Share w (#P) of the skull correction that points P (#P by 3) between skull and skin follow:
///   w = s / (s + b),   s = distance to the skin, b = distance to the (uncorrected) skull,
/// 1 on the bone, 0 on the skin. The tissue between them is stretched or compressed instead of
/// carried: a point at depth s below the skin moves by about w (d - t) = s (d - t) / d when
/// the skull at depth d moves by d - t, i.e. by less than its own depth s (it keeps about the
/// share s / d of the new depth t). The full share moved the nasalis up to 3 mm toward the
/// skin and through it where the subnasale depth was cut from 22.4 to 18.5 mm.
Eigen::VectorXd tissue_share(const RowMatX3d& P, const SurfaceQuery& skin, const SurfaceQuery& skull) {
  Eigen::VectorXd w(P.rows());
  for (Eigen::Index v = 0; v < P.rows(); ++v) {
    const V3 x = P.row(v).transpose();
    const double s = skin.distance(x), b = skull.distance(x);
    w(v) = s + b > 1e-12 ? s / (s + b) : 1.0;
  }
  return w;
}

/// Step 2: depth-statistics correction of the skull and the pivot; muscles (and their origin
/// and insertion) follow it by their tissue_share (q_skin: the query of m.skin). Returns a JSON report.
Json place_skull(HeadModel& m, const SurfaceQuery& q_skin) {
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
  // Muscle points in one block: vertices, then origin and insertion of each muscle.
  const Eigen::Index nv = m.muscles.num_vertices();
  RowMatX3d P(nv + 2 * static_cast<Eigen::Index>(m.muscle_table.size()), 3);
  P.topRows(nv) = m.muscles.V;
  for (std::size_t i = 0; i < m.muscle_table.size(); ++i) {
    P.row(nv + 2 * i) = m.muscle_table[i].origin.transpose();
    P.row(nv + 2 * i + 1) = m.muscle_table[i].insertion.transpose();
  }
  const Eigen::VectorXd w = tissue_share(P, q_skin, skull);
  P += w.asDiagonal() * (correction.apply(P) - P);
  m.muscles.V = P.topRows(nv);
  for (std::size_t i = 0; i < m.muscle_table.size(); ++i) {
    m.muscle_table[i].origin = P.row(nv + 2 * i).transpose();
    m.muscle_table[i].insertion = P.row(nv + 2 * i + 1).transpose();
  }
  m.skull.V = correction.apply(m.skull.V);
  m.jaw_pivot = correction.apply(m.jaw_pivot);
  return report;
}

/// Signed clearance of points P (#P by 3) to the closed skin: distance to the skin, positive
/// inside, negative outside; optionally the closest skin points (#P by 3).
/// Sign: when the closest point c lies strictly inside skin face f (barycentric coordinates
/// all > 1e-6), the segment from p to c crosses no other face, so p is inside iff
/// (p - c) . n_f < 0 (n_f the outward face normal). Otherwise (c on an edge or vertex, where a
/// single face normal can mislead) CGAL's exact ray-based side test decides.
Eigen::VectorXd signed_clearance(const RowMatX3d& P, const TriMesh& skin, const SurfaceQuery& q,
                                 RowMatX3d* closest = nullptr) {
  Eigen::VectorXd d(P.rows());
  if (closest) closest->resize(P.rows(), 3);
  for (Eigen::Index v = 0; v < P.rows(); ++v) {
    const V3 x = P.row(v).transpose();
    V3 c;
    int f = -1;
    const double dist = q.distance(x, &c, &f);
    if (closest) closest->row(v) = c.transpose();
    const V3 a = skin.V.row(skin.F(f, 0)).transpose(), b = skin.V.row(skin.F(f, 1)).transpose(),
             e = skin.V.row(skin.F(f, 2)).transpose();
    const V3 n = (b - a).cross(e - a);
    const double area2 = n.squaredNorm();
    // Barycentric coordinates of c in (a, b, e).
    const double la = (b - c).cross(e - c).dot(n) / area2, lb = (e - c).cross(a - c).dot(n) / area2;
    const double le = 1.0 - la - lb;
    const double side = (x - c).dot(n);
    bool inside;
    if (std::min({la, lb, le}) > 1e-6 && std::abs(side) > 1e-9 * std::sqrt(area2) * std::max(dist, 1e-9)) inside = side < 0;
    else inside = q.inside(x);
    d(v) = inside ? dist : -dist;
  }
  return d;
}

/// Refreshes the signed clearance d and closest skin points C (see signed_clearance) of the
/// vertices `moved` of `part`.
void refresh_clearance(const TriMesh& part, const std::vector<int>& moved, const TriMesh& skin, const SurfaceQuery& q,
                       Eigen::VectorXd& d, RowMatX3d& C) {
  RowMatX3d P(moved.size(), 3), Cm;
  for (std::size_t i = 0; i < moved.size(); ++i) P.row(i) = part.V.row(moved[i]);
  const Eigen::VectorXd dm = signed_clearance(P, skin, q, &Cm);
  for (std::size_t i = 0; i < moved.size(); ++i) d(moved[i]) = dm(i), C.row(moved[i]) = Cm.row(i);
}

/// Step 3: push vertices v of `part` whose signed clearance d(v) (see signed_clearance; C the
/// closest skin points) is below need(v) to the point at need(v) inside the skin along the
/// closest-point direction, then refresh d and C of the moved vertices only (the skin is fixed,
/// so the others keep theirs). Returns the number of vertices moved.
int push_inside(TriMesh& part, const TriMesh& skin, const SurfaceQuery& q, const Eigen::VectorXd& need,
                Eigen::VectorXd& d, RowMatX3d& C) {
  std::vector<int> moved;
  RowMatX3d N;
  for (int v = 0; v < part.num_vertices(); ++v) {
    const double thickness = need(v);
    if (d(v) >= thickness) continue;
    const V3 x = part.V.row(v).transpose(), c = C.row(v).transpose();
    V3 inward = d(v) > 0 ? V3(x - c) : V3(c - x);
    if (inward.norm() < 1e-9) {
      if (N.rows() == 0) N = vertex_normals(part);
      inward = -N.row(v).transpose();
    }
    part.V.row(v) = (c + thickness * inward.normalized()).transpose();
    moved.push_back(v);
  }
  refresh_clearance(part, moved, skin, q, d, C);
  return static_cast<int>(moved.size());
}

/// Faces of `part` that touch the skin (or have a vertex outside it); raises their vertices'
/// required clearance in `need` (#P) for the next push. Cheap proof of clearance first: the
/// distance to the skin is 1-Lipschitz, so every point p of face (v0, v1, v2) has
///   dist(p) >= d_i - max_j |v_j - v_i|   for each vertex i with clearance d_i > 0,
/// and the segment v_i -> p stays inside; faces where this bound is positive are clear. Only
/// the remaining faces get CGAL's exact triangle-surface intersection test (skin AABB tree).
std::vector<int> touching_faces(const TriMesh& part, const Eigen::VectorXd& clearance, const SurfaceQuery& q,
                                Eigen::VectorXd* need) {
  std::vector<int> touching;
  for (int f = 0; f < part.num_faces(); ++f) {
    double bound = -1.0, reach_max = 0;
    for (int i = 0; i < 3; ++i) {
      const int vi = part.F(f, i);
      double reach = 0;
      for (int j = 1; j < 3; ++j) reach = std::max(reach, (part.V.row(part.F(f, (i + j) % 3)) - part.V.row(vi)).norm());
      bound = std::max(bound, clearance(vi) - reach);
      reach_max = std::max(reach_max, reach);
    }
    if (bound > 0) continue;
    const bool outside = clearance(part.F(f, 0)) < 0 || clearance(part.F(f, 1)) < 0 || clearance(part.F(f, 2)) < 0;
    if (!outside && !q.intersects_triangle(part.V.row(part.F(f, 0)).transpose(), part.V.row(part.F(f, 1)).transpose(),
                                           part.V.row(part.F(f, 2)).transpose()))
      continue;
    touching.push_back(f);
    // Next round: clearance beyond the face's reach, which the bound then proves clear -
    // capped at 3 mm: longer faces (coarse muscle tubes chording through the curved skin)
    // would be pushed deep into the head; move_away_from_skin handles those.
    for (int i = 0; i < 3; ++i) (*need)(part.F(f, i)) = std::max((*need)(part.F(f, i)), std::min(1.05 * reach_max, 3.0));
  }
  return touching;
}

/// For faces that cross the skin with every vertex inside it (a long face chording under an
/// inward bulge of the skin, e.g. the nasalis under the subnasale crease; a per-vertex push
/// cannot clear it without pushing those vertices far deeper than needed): moves the part's
/// vertices near each such face f away from the skin, smoothly, so the tube's cross-sections
/// keep their shape:
///   x  +=  step * phi(|x - g_f| / R_f) * n_f,   phi(r) = (1 - r)^4 (4 r + 1) for r < 1 (Wendland C2),
/// g_f the face centroid, R_f its longest edge (at least 3 mm), n_f the mean inward direction
/// of its vertices (away from their closest skin points C; d the signed clearance, see
/// signed_clearance). A vertex's total move per call is capped at `step`. Returns the moved
/// vertices.
std::vector<int> move_away_from_skin(TriMesh& part, const std::vector<int>& faces, const Eigen::VectorXd& d,
                                     const RowMatX3d& C, double step) {
  RowMatX3d shift = RowMatX3d::Zero(part.num_vertices(), 3);
  for (int f : faces) {
    V3 g = V3::Zero(), n = V3::Zero();
    double R = 3.0;
    for (int i = 0; i < 3; ++i) {
      const V3 x = part.V.row(part.F(f, i)).transpose();
      g += x / 3.0;
      const V3 c = C.row(part.F(f, i)).transpose();
      const V3 away = d(part.F(f, i)) > 0 ? V3(x - c) : V3(c - x);
      if (away.norm() > 1e-9) n += away.normalized();
      R = std::max(R, (x - V3(part.V.row(part.F(f, (i + 1) % 3)).transpose())).norm());
    }
    if (n.norm() < 1e-9) continue;
    n.normalize();
    for (int v = 0; v < part.num_vertices(); ++v) {
      const double r = (V3(part.V.row(v).transpose()) - g).norm() / R;
      if (r >= 1.0) continue;
      shift.row(v) += step * std::pow(1.0 - r, 4) * (4.0 * r + 1.0) * n.transpose();
    }
  }
  std::vector<int> moved;
  for (int v = 0; v < part.num_vertices(); ++v) {
    const double len = shift.row(v).norm();
    if (len < 1e-12) continue;
    part.V.row(v) += std::min(1.0, step / len) * shift.row(v);
    moved.push_back(v);
  }
  return moved;
}

/// InputError naming the first landmark of `m` whose skin vertex is not a vertex of m.skin.
void check_landmark_vertices(const HeadModel& m) {
  const int n = m.skin.num_vertices();
  for (const Landmark& l : m.landmarks)
    if (l.skin_vertex < 0 || l.skin_vertex >= n)
      throw InputError("template " + m.identity, "landmarks/skin_vertex",
                       "landmark '" + l.name + "' has skin vertex " + std::to_string(l.skin_vertex) + ", expected 0.." +
                           std::to_string(n - 1));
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
  check_landmark_vertices(tmpl);
  // A skin in template topology is its own warp target; landmarks keep their vertices.
  FitTarget target;
  target.skin = tmpl.skin;
  target.skin.V = skin.V;
  target.warp_target = skin.V;
  for (const Landmark& l : tmpl.landmarks) target.landmark_vertices.push_back(l.skin_vertex);
  target.transfer_blendshapes = true;
  return fit_model_to(tmpl, target, name, options, report);
}

HeadModel fit_model_to(const HeadModel& tmpl, const FitTarget& target, const std::string& name,
                       const FitOptions& options, Json* report) {
  if (target.warp_target.rows() != tmpl.skin.num_vertices())
    throw std::invalid_argument("fit_model_to: warp target has " + std::to_string(target.warp_target.rows()) +
                                " rows, the template skin " + std::to_string(tmpl.skin.num_vertices()));
  if (target.landmark_vertices.size() != tmpl.landmarks.size())
    throw std::invalid_argument("fit_model_to: one target vertex per template landmark expected");
  check_landmark_vertices(tmpl);
  const RowMatX3d& warped_skin = target.warp_target;
  Json times = Json::object(), info = Json::object();
  Timer timer;
  auto lap = [&](const char* stage) {
    times[stage] = timer.seconds();
    log::info("fit %s: %s %.2f s", name.c_str(), stage, times[stage].get<double>());
    timer.reset();
  };

  HeadModel m = tmpl;
  m.identity = name;
  m.skin = target.skin;
  for (std::size_t i = 0; i < m.landmarks.size(); ++i) m.landmarks[i].skin_vertex = target.landmark_vertices[i];

  // 1. warp
  std::vector<int> seeds;
  for (const Landmark& l : tmpl.landmarks) seeds.push_back(l.skin_vertex);
  const std::vector<int> centres = farthest_point_sample(tmpl.skin.V, options.max_centres, seeds);
  const RbfWarp warp(rows(tmpl.skin.V, centres), rows(warped_skin, centres));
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
  if (target.eyes.num_vertices() > 0) m.eyes = target.eyes;
  else warp_eyes(m.eyes, warp);
  lap("warp");

  // 2. skull placement from depth statistics (the skin is final: one query for steps 2 and 3)
  const SurfaceQuery q(m.skin);
  info["skull_placement"] = place_skull(m, q);
  lap("skull_placement");

  // 3. clearance: skull and muscles strictly inside the skin
  {
    const SurfaceQuery q0(tmpl.skin);
    auto min_of = [](const Eigen::VectorXd& d) { return d.size() ? d.minCoeff() : 1e300; };
    const double need_skull =
        std::min(options.min_thickness_mm, std::max(0.2, min_of(signed_clearance(tmpl.skull.V, tmpl.skin, q0))));
    const double need_muscle =
        std::min(options.min_thickness_mm, std::max(0.2, min_of(signed_clearance(tmpl.muscles.V, tmpl.skin, q0))));
    lap("clearance_template");
    int moved_skull = 0, moved_muscle = 0, rounds = 0, touching = 1;
    Eigen::VectorXd d_skull, d_muscle;
    Eigen::VectorXd need_s = Eigen::VectorXd::Constant(m.skull.num_vertices(), need_skull);
    Eigen::VectorXd need_m = Eigen::VectorXd::Constant(m.muscles.num_vertices(), need_muscle);
    RowMatX3d c_skull, c_muscle;
    d_skull = signed_clearance(m.skull.V, m.skin, q, &c_skull);
    d_muscle = signed_clearance(m.muscles.V, m.skin, q, &c_muscle);
    std::vector<int> touch_s, touch_m;
    while (touching > 0 && rounds < 4) {
      moved_skull += push_inside(m.skull, m.skin, q, need_s, d_skull, c_skull);
      moved_muscle += push_inside(m.muscles, m.skin, q, need_m, d_muscle, c_muscle);
      ++rounds;
      touch_s = touching_faces(m.skull, d_skull, q, &need_s);
      touch_m = touching_faces(m.muscles, d_muscle, q, &need_m);
      touching = static_cast<int>(touch_s.size() + touch_m.size());
    }
    // Faces still touching chord under the skin: move the part away from the skin around them,
    // 0.5 mm a round (at most 8 mm), re-pushing any vertex that comes too close elsewhere.
    int away_rounds = 0;
    const int touching_after_push = touching;
    while (touching > 0 && away_rounds < 16) {
      refresh_clearance(m.skull, move_away_from_skin(m.skull, touch_s, d_skull, c_skull, 0.5), m.skin, q, d_skull, c_skull);
      refresh_clearance(m.muscles, move_away_from_skin(m.muscles, touch_m, d_muscle, c_muscle, 0.5), m.skin, q, d_muscle, c_muscle);
      moved_skull += push_inside(m.skull, m.skin, q, need_s, d_skull, c_skull);
      moved_muscle += push_inside(m.muscles, m.skin, q, need_m, d_muscle, c_muscle);
      ++away_rounds;
      touch_s = touching_faces(m.skull, d_skull, q, &need_s);
      touch_m = touching_faces(m.muscles, d_muscle, q, &need_m);
      touching = static_cast<int>(touch_s.size() + touch_m.size());
    }
    const bool touches = touching > 0;
    if (touches)
      log::info("fit %s: %d skull or muscle faces still touch the skin after %d + %d rounds", name.c_str(), touching,
                rounds, away_rounds);
    info["clearance"] = {{"skull_required_mm", need_skull}, {"muscle_required_mm", need_muscle},
                         {"skull_vertices_moved", moved_skull}, {"muscle_vertices_moved", moved_muscle},
                         {"rounds", rounds}, {"faces_touching_after_push", touching_after_push},
                         {"move_away_rounds", away_rounds}, {"touches_skin", touches}, {"skull_min_mm", min_of(d_skull)},
                         {"muscles_min_mm", min_of(d_muscle)}};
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
  if (target.transfer_blendshapes && tmpl.blendshapes.deltas.size() == tmpl.blendshapes.names.size() &&
      !tmpl.blendshapes.deltas.empty()) {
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
