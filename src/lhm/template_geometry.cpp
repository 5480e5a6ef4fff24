// Procedural template anatomy: meshes the fields of anatomy.hpp (CGAL Mesh_3 via
// mesh_implicit_surface, PMP isotropic remeshing), builds teeth, eyes and muscles as parametric
// tubes, and places the landmarks. Deterministic: fixed seeds, sequential CGAL, no clocks.
#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

#include "core/log.hpp"
#include "core/timer.hpp"
#include "lhm/anatomy.hpp"
#include "lhm/geometry.hpp"
#include "lhm/icosphere.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

namespace {

using anatomy::V3;
constexpr int kRing = 12;  // vertices per cross-section ring of a parametric tube

// Process CPU seconds (the build is sequential; wall time depends on the machine's load).
double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// Append mesh b to a (vertex indices shifted).
void append(TriMesh& a, const TriMesh& b) {
  const int nv = a.num_vertices(), nf = a.num_faces();
  a.V.conservativeResize(nv + b.num_vertices(), 3);
  a.F.conservativeResize(nf + b.num_faces(), 3);
  a.V.bottomRows(b.num_vertices()) = b.V;
  a.F.bottomRows(b.num_faces()) = b.F.array() + nv;
}

void make_outward(TriMesh& m) {
  if (enclosed_volume(m) < 0)
    for (int f = 0; f < m.num_faces(); ++f) std::swap(m.F(f, 1), m.F(f, 2));
}

// Closed tube through rings (each kRing points, ring-major). Open paths get a fan cap with a
// centre vertex at each end (vertex layout: rings, then the two cap centres); closed loops
// join the last ring to the first. Outward orientation.
TriMesh tube_from_rings(const std::vector<std::vector<V3>>& rings, bool closed_loop) {
  const int n = static_cast<int>(rings.size());
  TriMesh m;
  m.V.resize(n * kRing + (closed_loop ? 0 : 2), 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < kRing; ++k) m.V.row(i * kRing + k) = rings[i][k];
  std::vector<Eigen::Vector3i> f;
  const int segs = closed_loop ? n : n - 1;
  for (int i = 0; i < segs; ++i) {
    const int j = (i + 1) % n;
    for (int k = 0; k < kRing; ++k) {
      const int k1 = (k + 1) % kRing;
      const int a = i * kRing + k, b = i * kRing + k1, c = j * kRing + k1, d = j * kRing + k;
      f.push_back({a, b, c});
      f.push_back({a, c, d});
    }
  }
  if (!closed_loop) {
    const int c0 = n * kRing, c1 = c0 + 1;
    // Cap centres: the middle of the section (between its u = 0 vertices), which sees the
    // whole ring even where a sheet bends with the skin.
    const V3 m0 = 0.5 * (rings[0][kRing / 4] + rings[0][3 * kRing / 4]);
    const V3 m1 = 0.5 * (rings[n - 1][kRing / 4] + rings[n - 1][3 * kRing / 4]);
    m.V.row(c0) = m0;
    m.V.row(c1) = m1;
    for (int k = 0; k < kRing; ++k) {
      const int k1 = (k + 1) % kRing;
      f.push_back({c0, k1, k});
      f.push_back({c1, (n - 1) * kRing + k, (n - 1) * kRing + k1});
    }
  }
  m.F.resize(static_cast<int>(f.size()), 3);
  for (int i = 0; i < static_cast<int>(f.size()); ++i) m.F.row(i) = f[i].transpose();
  make_outward(m);
  return m;
}

// Circular tube of radius r about a polyline (rotation-minimising frames).
TriMesh circular_tube(const std::vector<V3>& path, double r) {
  std::vector<std::vector<V3>> rings;
  V3 prev_u = V3::UnitY();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const V3 t = (path[std::min(i + 1, path.size() - 1)] - path[i > 0 ? i - 1 : 0]).normalized();
    V3 u = (prev_u - prev_u.dot(t) * t).normalized();
    const V3 w = t.cross(u);
    prev_u = u;
    std::vector<V3> ring;
    for (int k = 0; k < kRing; ++k) {
      const double a = 2 * M_PI * k / kRing;
      ring.push_back(path[i] + r * (std::cos(a) * u + std::sin(a) * w));
    }
    rings.push_back(ring);
  }
  return tube_from_rings(rings, false);
}

// First point where `f` turns negative along o + s d (s in [0, smax]), refined by bisection.
bool march_to_surface(double (*f)(const V3&), const V3& o, const V3& d, double smax, V3* out) {
  double prev = 0;
  for (double s = 0.25; s <= smax; s += 0.25) {
    if (f(o + s * d) < 0) {
      double a = prev, b = s;
      for (int it = 0; it < 40; ++it) {
        const double m = 0.5 * (a + b);
        (f(o + m * d) < 0 ? b : a) = m;
      }
      *out = o + b * d;
      return true;
    }
    prev = s;
  }
  return false;
}

// Newton projection onto {f = 0} along the gradient.
V3 project(double (*f)(const V3&), V3 p) {
  for (int it = 0; it < 30; ++it) {
    const double v = f(p);
    if (std::abs(v) < 1e-6) break;
    p -= v * anatomy::gradient(f, p);
  }
  return p;
}

// Soft-tissue thickness below skin point P along -n: the first depth where bone or a skin
// cavity (eye socket, mouth) begins, capped at 40 mm.
double tissue_below(const V3& P, const V3& n) {
  for (double d = 0.25; d < 40.0; d += 0.25) {
    const V3 q = P - d * n;
    if (anatomy::bone(q) < 0 || (d > 0.5 && anatomy::skin(q) > 0)) return d;
  }
  return 40.0;
}

struct MuscleSpec {
  std::string group;
  V3 a, b;            // origin and insertion guesses (left side, or midline); ring: centre, radii
  double width, thickness;  // cross-section (mm)
  double alpha0, alpha1;    // depth as a fraction of the local tissue thickness, origin..insertion
  bool ring = false;
  bool paired = true;
};

// Neighbour indices along a sweep of n samples (wrapping for loops, clamped for open paths).
int prev_index(int i, int n, bool loop) { return loop ? (i + n - 1) % n : std::max(i - 1, 0); }
int next_index(int i, int n, bool loop) { return loop ? (i + 1) % n : std::min(i + 1, n - 1); }

// Three-point smoothing x_i <- (x_{i-1} + 2 x_i + x_{i+1}) / 4 (open paths keep their ends).
template <class T>
void smooth_along(std::vector<T>& x, bool loop, int passes) {
  const int n = static_cast<int>(x.size());
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<T> y = x;
    for (int i = loop ? 0 : 1; i < (loop ? n : n - 1); ++i)
      y[i] = (x[prev_index(i, n, loop)] + 2.0 * x[i] + x[next_index(i, n, loop)]) / 4.0;
    x = y;
  }
}

// Running minimum over the 3-neighbourhood (keeps a limit where it applies, then smoothing).
void min_filter(std::vector<double>& x, bool loop) {
  const int n = static_cast<int>(x.size());
  std::vector<double> y = x;
  for (int i = 0; i < n; ++i)
    y[i] = std::min({x[prev_index(i, n, loop)], x[i], x[next_index(i, n, loop)]});
  x = y;
}

// One cross-section of a muscle sweep: a planar ring in the plane through the centreline point
// c spanned by the lateral e and the skin-side normal n (both perpendicular to the centreline
// tangent). Ring vertex k at angle th_k = 2 pi k / 12:
//   x_k = c + s (u_k e + (b(u_k) + v_k) n),  u_k = w/2 cos th_k,  v_k = h/2 sin th_k,
// where b(u) is the skin height above the centre's skin point at lateral offset u (the sheet
// bends with the skin across its width) and s in (0, 1] the section's scale.
struct Section {
  V3 c, n, e;
  V3 skin_point;  // skin above c (u = 0)
  double w = 0, h = 0, scale = 1;
};

std::vector<V3> section_ring(const Section& q) {
  std::vector<V3> ring;
  for (int k = 0; k < kRing; ++k) {
    const double th = 2 * M_PI * k / kRing;
    const double u = q.scale * 0.5 * q.w * std::cos(th), v = q.scale * 0.5 * q.h * std::sin(th);
    const V3 Q = project(anatomy::skin_base, q.skin_point + u * q.e);
    // Bend relative to the centre's skin point, limited so the section stays a thin band.
    const double b = std::clamp((Q - q.skin_point).dot(q.n), -0.25 * std::abs(u), 0.25 * std::abs(u));
    ring.push_back(q.c + u * q.e + (b + v) * q.n);
  }
  return ring;
}

// Sections of a muscle whose centreline follows the skin at a depth (fraction alpha of the
// local tissue thickness T, clamped to keep >= 0.9 mm above and below), smoothed along the
// sweep. Each section lies in the plane normal to the smoothed centreline; its lateral axis is
// the skin normal projected onto that plane, crossed with the tangent (a rotation-minimising
// frame tied to the skin, so sheets stay parallel to it). Section extents obey the curvature
// bound x . K <= 0.8 (K = dT/ds, the centreline curvature vector): adjacent section planes
// then never meet inside the tube.
std::vector<Section> muscle_sections(std::vector<V3> skin_path, const MuscleSpec& s, bool loop) {
  const int n = static_cast<int>(skin_path.size());
  // Smoothed path on the skin.
  for (int pass = 0; pass < 4; ++pass) {
    smooth_along(skin_path, loop, 1);
    for (V3& p : skin_path) p = project(anatomy::skin_base, p);
  }
  std::vector<V3> normal(n), centre(n);
  std::vector<double> depth(n), thick(n);
  for (int i = 0; i < n; ++i) {
    const double u01 = loop ? 0.5 : static_cast<double>(i) / (n - 1);
    const V3& P = skin_path[i];
    const V3 nP = anatomy::gradient(anatomy::skin_base, P);
    V3 t = skin_path[next_index(i, n, loop)] - skin_path[prev_index(i, n, loop)];
    t = (t - t.dot(nP) * nP).normalized();
    const V3 e = t.cross(nP).normalized();
    // Local thickness: the smallest over the centre and both lateral edges.
    double T = tissue_below(P, nP);
    for (double side : {-1.0, 1.0}) {
      const V3 Q = project(anatomy::skin_base, P + side * 0.5 * s.width * e);
      T = std::min(T, tissue_below(Q, anatomy::gradient(anatomy::skin_base, Q)));
    }
    const double h = std::min(s.thickness, std::max(0.5, T - 1.8));
    const double alpha = s.alpha0 + (s.alpha1 - s.alpha0) * u01;
    normal[i] = nP;
    thick[i] = h;
    depth[i] = std::clamp(alpha * T, 0.9 + h / 2, std::max(0.9 + h / 2, T - 0.9 - h / 2));
  }
  for (int pass = 0; pass < 3; ++pass) {
    min_filter(thick, loop);
    smooth_along(depth, loop, 1);
  }
  smooth_along(normal, loop, 2);
  for (int i = 0; i < n; ++i) {
    normal[i].normalize();
    centre[i] = skin_path[i] - depth[i] * normal[i];
  }
  // Smoothing never lifts the centreline towards the skin (across a skin crease the smoothed
  // curve would cut above the crease's floor): a sample keeps its smoothed position only where
  // that is at least as deep (skin field no larger).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<V3> smoothed = centre;
    smooth_along(smoothed, loop, 1);
    for (int i = 0; i < n; ++i)
      if (anatomy::skin(smoothed[i]) <= anatomy::skin(centre[i])) centre[i] = smoothed[i];
  }

  std::vector<Section> sec(n);
  std::vector<V3> tangent(n);
  for (int i = 0; i < n; ++i)
    tangent[i] = (centre[next_index(i, n, loop)] - centre[prev_index(i, n, loop)]).normalized();
  std::vector<double> scale(n, 1.0);
  for (int i = 0; i < n; ++i) {
    Section& q = sec[i];
    const V3& t = tangent[i];
    q.c = centre[i];
    q.n = (normal[i] - normal[i].dot(t) * t).normalized();
    q.e = t.cross(q.n);
    q.skin_point = project(anatomy::skin_base, q.c + depth[i] * q.n);
    q.w = s.width;
    q.h = thick[i];
    // Curvature vector from the neighbouring tangents (one-sided at open ends).
    const int a = prev_index(i, n, loop), b = next_index(i, n, loop);
    const double ds = (centre[b] - centre[a]).norm();
    const V3 K = ds > 0 ? V3((tangent[b] - tangent[a]) / ds) : V3::Zero();
    for (int it = 0; it < 30; ++it) {
      q.scale = scale[i];
      double reach = 0;
      for (const V3& x : section_ring(q)) reach = std::max(reach, (x - q.c).dot(K));
      if (reach <= 0.8) break;
      scale[i] *= 0.9;
    }
  }
  for (int pass = 0; pass < 2; ++pass) min_filter(scale, loop);
  smooth_along(scale, loop, 2);
  for (int i = 0; i < n; ++i) sec[i].scale = scale[i];
  return sec;
}

// Keeps every ring vertex >= kClearance inside the skin mesh: sections too close shrink
// (their neighbours follow, so extents vary smoothly).
constexpr double kClearance = 1.0;
void keep_inside_skin(std::vector<Section>& sec, bool loop, const SurfaceQuery& skin) {
  const int n = static_cast<int>(sec.size());
  std::vector<double> scale(n);
  for (int i = 0; i < n; ++i) {
    Section& q = sec[i];
    // The centre itself must be deep enough: move it along -n by the deficit.
    // (Iterated: in a skin crease the depth grows slower than the step.)
    for (int it = 0; it < 10; ++it) {
      const double deficit = kClearance + 0.5 * q.h + 0.1 + skin.signed_distance(q.c);
      if (deficit <= 0) break;
      q.c -= deficit * q.n;
    }
    for (int it = 0; it < 30; ++it) {
      double clearance = 1e300;
      for (const V3& x : section_ring(q)) clearance = std::min(clearance, -skin.signed_distance(x));
      if (clearance >= kClearance) break;
      q.scale *= 0.9;
    }
    scale[i] = q.scale;
  }
  for (int pass = 0; pass < 2; ++pass) min_filter(scale, loop);
  for (int i = 0; i < n; ++i) sec[i].scale = std::min(sec[i].scale, scale[i]);
}

std::vector<std::vector<V3>> rings_of(const std::vector<Section>& sec) {
  std::vector<std::vector<V3>> rings;
  for (const Section& q : sec) rings.push_back(section_ring(q));
  return rings;
}

// The first face of the tube that crosses the skin mesh, or -1.
int face_crossing_skin(const TriMesh& tube, const SurfaceQuery& skin) {
  for (int f = 0; f < tube.num_faces(); ++f)
    if (skin.intersects_triangle(tube.V.row(tube.F(f, 0)), tube.V.row(tube.F(f, 1)),
                                 tube.V.row(tube.F(f, 2))))
      return f;
  return -1;
}

V3 front_hit(double x, double y) {
  V3 p;
  if (!march_to_surface(anatomy::skin, {x, y, 250}, {0, 0, -1}, 400, &p))
    throw std::logic_error("template: no skin at x=" + std::to_string(x) + " y=" + std::to_string(y));
  return p;
}

const std::vector<MuscleSpec>& muscle_specs() {
  static const std::vector<MuscleSpec> specs = {
      // group, origin guess, insertion guess, width, thickness, alpha origin, alpha insertion
      {"frontalis", {24, 88, 50}, {24, 26, 88}, 30, 2.0, 0.6, 0.4},
      {"corrugator", {7, 12, 92}, {26, 20, 88}, 8, 2.0, 0.7, 0.4},
      {"orbicularis_oculi", {32, 1, 0}, {23, 18, 0}, 8, 2.0, 0.5, 0.5, true},
      {"procerus", {0, -6, 98}, {0, 20, 92}, 10, 1.6, 0.6, 0.4, false, false},
      {"nasalis", {17, -37, 92}, {5, -22, 103}, 7, 1.6, 0.6, 0.4},
      {"levator_labii_superioris", {24, -16, 84}, {12, -52, 96}, 10, 2.5, 0.75, 0.4},
      {"zygomaticus_major", {55, -18, 58}, {26, -61, 88}, 10, 4.0, 0.75, 0.4},
      {"zygomaticus_minor", {44, -14, 70}, {17, -53, 94}, 7, 3.0, 0.75, 0.4},
      {"risorius", {60, -62, 40}, {27, -63, 86}, 8, 2.5, 0.5, 0.4},
      {"buccinator", {44, -62, 50}, {27, -62, 84}, 12, 3.0, 0.8, 0.6},
      {"orbicularis_oris", {0, -62, 0}, {29, 14, 0}, 7, 3.0, 0.45, 0.45, true, false},
      {"depressor_anguli_oris", {32, -96, 66}, {26, -66, 88}, 10, 3.0, 0.75, 0.4},
      {"depressor_labii_inferioris", {18, -93, 78}, {9, -73, 94}, 9, 3.0, 0.75, 0.4},
      {"mentalis", {6, -80, 90}, {6, -98, 88}, 7, 3.0, 0.75, 0.4},
      {"masseter", {58, -24, 30}, {56, -80, 5}, 16, 5.0, 0.75, 0.75},
      {"platysma", {42, -140, 10}, {30, -98, 60}, 30, 1.5, 0.4, 0.5},
  };
  return specs;
}

void build_muscles(HeadModel& model) {
  const SurfaceQuery skin(model.skin);
  model.muscles = TriMesh{};
  model.muscle_table.clear();
  constexpr int kSamples = 14, kLoopSamples = 32;
  for (const MuscleSpec& s : muscle_specs()) {
    for (int side : s.paired ? std::vector<int>{+1, -1} : std::vector<int>{0}) {
      const double sx = side == -1 ? -1.0 : 1.0;
      std::vector<V3> path;
      Muscle mu;
      mu.group = s.group;
      mu.side = side;
      mu.name = s.group + (side == 1 ? "_L" : side == -1 ? "_R" : "");
      if (s.ring) {
        // a = (centre x, centre y), b = (radius x, radius y): a loop seen from the front.
        for (int i = 0; i < kLoopSamples; ++i) {
          const double phi = 2 * M_PI * i / kLoopSamples;
          path.push_back(front_hit(sx * (s.a.x() + s.b.x() * std::cos(phi)),
                                   s.a.y() + s.b.y() * std::sin(phi)));
        }
      } else {
        const V3 a(sx * s.a.x(), s.a.y(), s.a.z()), b(sx * s.b.x(), s.b.y(), s.b.z());
        for (int i = 0; i < kSamples; ++i)
          path.push_back(project(anatomy::skin_base, a + (b - a) * i / (kSamples - 1.0)));
      }
      // Sweep, then shrink until the tube is free of self-intersections and of the skin
      // (deterministic: fixed factors, fixed order).
      std::vector<Section> sec = muscle_sections(path, s, s.ring);
      keep_inside_skin(sec, s.ring, skin);
      std::vector<std::vector<V3>> rings = rings_of(sec);
      TriMesh tube = tube_from_rings(rings, s.ring);
      // Fallback: a fold shrinks every section; a face across the skin (a tube segment
      // spanning a concave skin crease) moves the sections it joins, and their neighbours,
      // 0.3 mm deeper and shrinks them.
      const int n = static_cast<int>(sec.size());
      for (int it = 0; it < 40; ++it) {
        const int self = count_self_intersections(tube);
        const int cross = face_crossing_skin(tube, skin);
        if (self == 0 && cross < 0) break;
        if (it == 0)
          log::info("template: muscle %s: %d self-intersections%s before the fallback",
                    mu.name.c_str(), self, cross >= 0 ? ", crosses the skin" : "");
        if (it == 39) log::info("template: muscle %s still intersecting", mu.name.c_str());
        if (self > 0)
          for (Section& q : sec) q.scale *= 0.9;
        if (cross >= 0) {
          std::set<int> hit;
          for (int k = 0; k < 3; ++k) {
            const int r = tube.F(cross, k) / kRing;  // cap centres map to r = n: clamp
            for (int d = -1; d <= 1; ++d)
              hit.insert(s.ring ? (r + d + n) % n : std::clamp(r + d, 0, n - 1));
          }
          for (int r : hit) {
            sec[r].c -= 0.3 * sec[r].n;
            sec[r].scale *= 0.95;
          }
        }
        rings = rings_of(sec);
        tube = tube_from_rings(rings, s.ring);
      }
      auto centre = [&](int i) {
        V3 c = V3::Zero();
        for (const V3& q : rings[i]) c += q / kRing;
        return c;
      };
      // Fibres run along the sweep: first ring (origin, at bone) to last ring (insertion). For
      // rings, origin and insertion are opposite points of the loop (see muscle_fibre_direction).
      mu.origin = centre(0);
      mu.insertion = centre(s.ring ? kLoopSamples / 2 : kSamples - 1);
      mu.first_face = model.muscles.num_faces();
      mu.num_faces = tube.num_faces();
      append(model.muscles, tube);
      model.muscle_table.push_back(mu);
    }
  }
}

bool in_mouth_region(const V3& c) {
  return std::abs(c.x()) < 34.0 && std::abs(c.y() - anatomy::kMouthY) < 14.0 && c.z() > 70.0;
}
bool in_eye_region(const V3& c) {
  return (V3(std::abs(c.x()), c.y(), c.z()) - anatomy::kEyeCentreL).norm() < 24.0;
}

// Skin mesh: Mesh_3 with a sizing field fine at the mouth slit (0.8 mm) and eyelids (1.2 mm)
// and coarse (2 x edge) elsewhere, then isotropic remeshing to `edge` away from the mouth,
// then Newton projection of the remeshed vertices (away from mouth and eyes) back onto the
// field, which restores the accuracy the coarse Mesh_3 pass gave up.
TriMesh mesh_skin(double edge) {
  ImplicitMeshOptions o;
  o.centre = {0, -20, 0};
  o.radius = 180;
  // Coarse Mesh_3 (facet distance 0.8 mm, 2 x edge away from mouth and eyes): the remesh and
  // the projection below restore the accuracy, for less Delaunay refinement.
  o.facet_distance = 0.8;
  const double coarse = 2.0 * edge;
  o.facet_size = [coarse](const V3& p) {
    const double dm = std::max({std::abs(p.x()) - 26.0, std::abs(p.y() - anatomy::kMouthY) - 6.0,
                                75.0 - p.z(), 0.0});
    const V3 m(std::abs(p.x()), p.y(), p.z());
    const double de = std::max((m - anatomy::kEyeCentreL).norm() - 18.0, 0.0);
    return std::min({coarse, 0.8 + 0.5 * dm, 1.2 + 0.5 * de});
  };
  o.seed = 1;
  Timer t;
  const double cpu0 = cpu_seconds();
  TriMesh skin = mesh_implicit_surface(anatomy::skin, o);
  log::info("template: skin Mesh_3 %d vertices (%.2f s, cpu %.2f s)", skin.num_vertices(), t.seconds(),
            cpu_seconds() - cpu0);
  isotropic_remesh(skin, edge, 3, [](const V3& c) { return !in_mouth_region(c); });
  for (int v = 0; v < skin.num_vertices(); ++v) {
    V3 p = skin.V.row(v);
    if (in_mouth_region(p) || in_eye_region(p)) continue;
    for (int it = 0; it < 3; ++it) p -= anatomy::skin(p) * anatomy::gradient(anatomy::skin, p);
    skin.V.row(v) = p;
  }
  return skin;
}

TriMesh mesh_part(double (*f)(const V3&), const V3& centre, double radius, double size,
                  std::uint32_t seed) {
  ImplicitMeshOptions o;
  o.centre = centre;
  o.radius = radius;
  o.default_size = size;
  o.facet_distance = 0.5;
  o.seed = seed;
  return mesh_implicit_surface(f, o);
}

int nearest_vertex(const TriMesh& m, const V3& p) {
  int best = 0;
  double bd = 1e300;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double d = (V3(m.V.row(v)) - p).squaredNorm();
    if (d < bd) bd = d, best = v;
  }
  return best;
}

void place_landmarks(HeadModel& model) {
  auto lateral = [](double side, double y, double z) {
    V3 p;
    if (!march_to_surface(anatomy::skin, {side * 250, y, z}, {-side, 0, 0}, 400, &p))
      throw std::logic_error("template: no lateral skin");
    return p;
  };
  auto along = [](const V3& target, const V3& dir) {
    V3 p;
    if (!march_to_surface(anatomy::skin, target + 150 * dir.normalized(), -dir.normalized(), 300, &p))
      throw std::logic_error("template: no skin");
    return p;
  };
  struct L {
    std::string name;
    V3 p;
  };
  std::vector<L> pts = {
      {"forehead", front_hit(0, 50)},      {"glabella", front_hit(0, 13)},
      {"nasion", front_hit(0, 2)},         {"rhinion", front_hit(0, -18)},
      {"nose_tip", front_hit(0, -35)},     {"subnasale", front_hit(0, -47.5)},
      {"upper_lip", front_hit(0, -56.5)},  {"lower_lip", front_hit(0, -68)},
      {"chin", front_hit(0, -92)},
  };
  {
    V3 p;
    if (!march_to_surface(anatomy::skin, {0, -250, 66}, {0, 1, 0}, 300, &p))
      throw std::logic_error("template: no menton");
    pts.push_back({"menton", p});
  }
  for (int side : {1, -1}) {
    const double s = side;
    const std::string suf = side == 1 ? "_L" : "_R";
    const V3 eye(s * anatomy::kEyeCentreL.x(), anatomy::kEyeCentreL.y(), anatomy::kEyeCentreL.z());
    pts.push_back({"cheek" + suf, front_hit(s * 40, -32)});
    pts.push_back({"zygion" + suf, lateral(s, -8, 20)});
    // Over the gonion, from outside and slightly below (a steeper approach lands under the
    // angle, where the inward normal passes beneath the mandible).
    pts.push_back({"jaw_angle" + suf, along({s * 50, -82, -4}, {s * 0.95, -0.3, -0.1})});
    pts.push_back({"temple" + suf, lateral(s, 28, 40)});
    pts.push_back({"mouth_corner" + suf, front_hit(s * (anatomy::kMouthHalfWidth + 0.5), anatomy::kMouthY)});
    pts.push_back({"brow_inner" + suf, front_hit(s * 13, 17)});
    pts.push_back({"brow_outer" + suf, front_hit(s * 46, 15)});
    pts.push_back({"upper_lid" + suf, front_hit(s * 32, 8)});
    pts.push_back({"lower_lid" + suf, front_hit(s * 32, -8.5)});
    pts.push_back({"eye_centre" + suf, eye});  // skin vertex nearest the eyeball centre
    pts.push_back({"nostril" + suf, front_hit(s * 12, -44)});
  }
  const SurfaceQuery skull(model.skull);
  model.landmarks.clear();
  for (const L& l : pts) {
    Landmark lm;
    lm.name = l.name;
    lm.skin_vertex = nearest_vertex(model.skin, l.p);
    Eigen::Vector3d c;
    skull.distance(model.skin.V.row(lm.skin_vertex), &c);
    lm.skull_point = c;
    model.landmarks.push_back(lm);
  }
}

}  // namespace

void build_template_geometry(HeadModel& model, const TemplateOptions& options) {
  if (!(options.skin_edge_mm >= 0.5 && options.skin_edge_mm <= 10.0))
    throw std::invalid_argument("skin_edge_mm must be in [0.5, 10]");
  Timer timer;
  const double cpu0 = cpu_seconds();
  model.skin = mesh_skin(options.skin_edge_mm);
  log::info("template: skin %d vertices (%.2f s, cpu %.2f s)", model.skin.num_vertices(), timer.seconds(), cpu_seconds() - cpu0);

  // Eyes: two spheres (icosphere level 3) in the sockets.
  model.eyes = TriMesh{};
  for (double s : {1.0, -1.0}) {
    TriMesh e = icosphere(3);
    const V3 c(s * anatomy::kEyeCentreL.x(), anatomy::kEyeCentreL.y(), anatomy::kEyeCentreL.z());
    for (int v = 0; v < e.num_vertices(); ++v)
      e.V.row(v) = (anatomy::kEyeRadius * V3(e.V.row(v)) + c).transpose();
    append(model.eyes, e);
  }

  // Skull: cranium, mandible, spine (Mesh_3: 4, 3.5 and 4 mm facets, 0.5 mm facet distance),
  // teeth (tubes about the dental arches).
  TriMesh cranium = mesh_part(anatomy::cranium, {0, -20, -10}, 175, 4.0, 2);
  log::info("template: cranium %d vertices (%.2f s, cpu %.2f s)", cranium.num_vertices(), timer.seconds(), cpu_seconds() - cpu0);
  TriMesh mandible = mesh_part(anatomy::mandible, {0, -85, 55}, 140, 3.5, 3);
  log::info("template: mandible %d vertices (%.2f s, cpu %.2f s)", mandible.num_vertices(), timer.seconds(), cpu_seconds() - cpu0);
  TriMesh spine = mesh_part(anatomy::spine, {0, -105, -40}, 95, 4.0, 4);
  log::info("template: spine %d vertices (%.2f s, cpu %.2f s)", spine.num_vertices(), timer.seconds(), cpu_seconds() - cpu0);
  TriMesh upper = circular_tube(anatomy::dental_arch(true), anatomy::kToothRadius * 0.97);
  TriMesh lower = circular_tube(anatomy::dental_arch(false), anatomy::kToothRadius * 0.97);
  model.skull = TriMesh{};
  std::vector<int> part;
  auto add_part = [&](const TriMesh& m, SkullPart p) {
    append(model.skull, m);
    part.insert(part.end(), m.num_vertices(), p);
  };
  add_part(cranium, kCranium);
  add_part(mandible, kMandible);
  add_part(upper, kUpperTeeth);
  add_part(lower, kLowerTeeth);
  add_part(spine, kSpine);
  model.skull_part = Eigen::Map<Eigen::VectorXi>(part.data(), static_cast<int>(part.size()));

  build_muscles(model);
  place_landmarks(model);
  log::info("template: muscles, landmarks (%.2f s, cpu %.2f s)", timer.seconds(), cpu_seconds() - cpu0);

  // Jaw: the condyles are the tops of the rami; pivot at their midpoint, axis +X.
  double top = -1e9, zsum = 0;
  int cnt = 0;
  for (int v = 0; v < mandible.num_vertices(); ++v) top = std::max(top, mandible.V(v, 1));
  for (int v = 0; v < mandible.num_vertices(); ++v)
    if (mandible.V(v, 1) > top - 2.0) zsum += mandible.V(v, 2), ++cnt;
  model.jaw_pivot = V3(0.0, top - 4.0, cnt ? zsum / cnt : 0.0);
  model.jaw_axis = V3::UnitX();
}

Eigen::Vector3d muscle_fibre_direction(const HeadModel& model, int muscle,
                                       const Eigen::Vector3d& p) {
  const Muscle& mu = model.muscle_table.at(muscle);
  const auto F = model.muscles.F.middleRows(mu.first_face, mu.num_faces);
  const int v0 = F.minCoeff(), v1 = F.maxCoeff() + 1;
  const int nv = v1 - v0;
  const bool loop = nv % kRing == 0;
  const int rings = loop ? nv / kRing : (nv - 2) / kRing;
  int best = 0;
  double bd = 1e300;
  for (int i = 0; i < rings * kRing; ++i) {
    const double d = (V3(model.muscles.V.row(v0 + i)) - p).squaredNorm();
    if (d < bd) bd = d, best = i;
  }
  const int ring = best / kRing;
  auto centre = [&](int r) {
    r = loop ? (r + rings) % rings : std::clamp(r, 0, rings - 1);
    V3 c = V3::Zero();
    for (int k = 0; k < kRing; ++k) c += V3(model.muscles.V.row(v0 + r * kRing + k)) / kRing;
    return c;
  };
  const V3 d = centre(ring + 1) - centre(ring - 1);
  return d.norm() > 0 ? V3(d.normalized()) : V3((mu.insertion - mu.origin).normalized());
}

}  // namespace softdeca::lhm
