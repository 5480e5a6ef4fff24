// Skin, muscle and skull wraps: radial shrink-wraps of one icosphere about a centre inside the
// cranium, verified with CGAL (AABB triangle tests, closest points) and pushed out until clean.
//
// Every wrap is r_i d_i (d_i the unit icosphere directions, r_i > 0) about one centre c. Such a
// surface is star-shaped about c, so it never self-intersects and keeps the icosphere's outward
// orientation (det[r0 d0, r1 d1, r2 d2] = r0 r1 r2 det[d0, d1, d2] > 0). Along a direction u
// inside face (0,1,2) with spherical barycentrics l_i, the face's radius is
// |sum l_i d_i| / sum(l_i / r_i), a weighted harmonic mean of the r_i: monotone in every r_i,
// so r^inner_i < r^outer_i at every vertex nests the whole surfaces.
#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/log.hpp"
#include "core/timer.hpp"
#include "lhm/geometry.hpp"
#include "lhm/icosphere.hpp"
#include "lhm/pipeline.hpp"

namespace softdeca::lhm {

namespace {

using V3 = Eigen::Vector3d;
using Adjacency = std::vector<std::vector<int>>;

Adjacency vertex_neighbours(const TriMesh& m) {
  Adjacency adj(m.num_vertices());
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
  for (auto& n : adj) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return adj;
}

// Nearest icosphere direction to unit u by greedy ascent of u . d over the vertex graph (the
// icosphere's vertex graph is a Delaunay triangulation of the sphere, so the walk ends at the
// nearest vertex), starting from `start`.
int nearest_direction(const RowMatX3d& D, const Adjacency& adj, const V3& u, int start) {
  int cur = start;
  double best = D.row(cur).dot(u);
  for (bool moved = true; moved;) {
    moved = false;
    for (int n : adj[cur]) {
      const double d = D.row(n).dot(u);
      if (d > best) best = d, cur = n, moved = true;
    }
  }
  return cur;
}

// The skin vertex of the landmark `name`, -1 if the model has none.
int landmark_skin_vertex(const HeadModel& model, const std::string& name) {
  for (const Landmark& l : model.landmarks)
    if (l.name == name) return l.skin_vertex;
  return -1;
}

// Raw radius per direction covering `surface`: every surface vertex q raises the radius of its
// nearest direction and that direction's 1-ring to |q - c|; the farthest ray hit along each
// direction counts too. Directions the surface never reaches get -1.
Eigen::VectorXd covering_radius(const TriMesh& surface, const SurfaceQuery& query, const V3& c,
                                const RowMatX3d& D, const Adjacency& adj) {
  Eigen::VectorXd r = Eigen::VectorXd::Constant(D.rows(), -1.0);
  int guess = 0;
  for (int v = 0; v < surface.num_vertices(); ++v) {
    const V3 q = V3(surface.V.row(v)) - c;
    const double len = q.norm();
    if (len < 1e-9) continue;
    guess = nearest_direction(D, adj, q / len, guess);
    r(guess) = std::max(r(guess), len);
    for (int n : adj[guess]) r(n) = std::max(r(n), len);
  }
  for (int i = 0; i < D.rows(); ++i) r(i) = std::max(r(i), query.ray_hit(c, D.row(i), true));
  return r;
}

// r <- max(r_min, (r + mean of neighbours) / 2), a few sweeps: smooths while never dropping
// below the covering radius.
void smooth_up(Eigen::VectorXd& r, const Eigen::VectorXd& r_min, const Adjacency& adj,
               int sweeps) {
  for (int s = 0; s < sweeps; ++s) {
    Eigen::VectorXd next = r;
    for (int i = 0; i < r.size(); ++i) {
      double m = 0;
      for (int n : adj[i]) m += r(n);
      next(i) = std::max(r_min(i), 0.5 * (r(i) + m / adj[i].size()));
    }
    r = next;
  }
}

TriMesh radial_mesh(const RowMatX3d& D, const RowMatX3i& F, const V3& c,
                    const Eigen::VectorXd& r) {
  TriMesh m;
  m.F = F;
  m.V.resize(D.rows(), 3);
  for (int i = 0; i < D.rows(); ++i) m.V.row(i) = (c + r(i) * V3(D.row(i))).transpose();
  return m;
}

// Push out (by `step` mm, with the 1-ring) the vertices of every wrap face that intersects the
// surface, then of every face that a surface vertex lies outside of (radially: |q - c| beyond
// the wrap's ray hit along q - c), until neither happens. Returns the number of sweeps.
int push_out_intersections(Eigen::VectorXd& r, const TriMesh& mesh, const SurfaceQuery& surface,
                           const RowMatX3d& D, const RowMatX3i& F, const Adjacency& adj,
                           const V3& c, double step) {
  for (int sweep = 0; sweep < 200; ++sweep) {
    const TriMesh w = radial_mesh(D, F, c, r);
    std::vector<char> hit(D.rows(), 0);
    bool any = false;
    for (int f = 0; f < F.rows(); ++f) {
      if (surface.intersects_triangle(w.V.row(F(f, 0)), w.V.row(F(f, 1)), w.V.row(F(f, 2)))) {
        for (int k = 0; k < 3; ++k) hit[F(f, k)] = 1;
        any = true;
      }
    }
    if (!any) {
      const SurfaceQuery wq(w);
      for (int v = 0; v < mesh.num_vertices(); ++v) {
        const V3 q = V3(mesh.V.row(v)) - c;
        const double t = wq.ray_hit(c, q, false);  // wrap radius along q, in units of |q|
        if (t < 0 || t > 1.0 + 1e-9) continue;
        Eigen::Vector3d p;
        int face = 0;
        wq.distance(c + t * q, &p, &face);
        for (int k = 0; k < 3; ++k) hit[F(face, k)] = 1;
        any = true;
      }
    }
    if (!any) return sweep;
    Eigen::VectorXd next = r;
    for (int i = 0; i < r.size(); ++i) {
      if (!hit[i]) continue;
      next(i) = std::max(next(i), r(i) + step);
      for (int n : adj[i]) next(n) = std::max(next(n), r(n) + 0.5 * step);
    }
    r = next;
  }
  throw std::runtime_error("build_wraps: wrap still intersects its surface after 200 sweeps");
}

// Pull the wrap in below `skin`: every skin vertex q must lie at least `clearance` outside the
// wrap along its ray from c (the wrap's radius along q - c at most |q - c| - clearance). A vertex
// that does not pulls the three vertices of the wrap face its ray crosses in by the excess (the
// face's radius along a ray is a weighted harmonic mean of its vertex radii, so moving all three
// by the excess moves the crossing by at least that much), never below `floor` * r. Only those
// three move (no 1-ring), so the wrap leaves the bone only next to the offending skin.
// Radial wraps close over concavities (orbits, the mouth pocket, under the jaw) like a drum; this
// puts the skin there back above the skull wrap, i.e. inside the tets. Returns the sweeps used.
int pull_in_below(Eigen::VectorXd& r, const TriMesh& skin, const std::vector<int>& exposed,
                  const RowMatX3d& D, const RowMatX3i& F, const V3& c,
                  double clearance, double floor) {
  const Eigen::VectorXd r_min = floor * r;
  for (int sweep = 0; sweep < 50; ++sweep) {
    const TriMesh w = radial_mesh(D, F, c, r);
    const SurfaceQuery wq(w);
    Eigen::VectorXd next = r;
    bool any = false;
    for (int v : exposed) {
      const V3 q = V3(skin.V.row(v)) - c;
      const double len = q.norm();
      const double t = wq.ray_hit(c, q, false);  // wrap radius along q, in units of |q|
      if (t < 0) continue;
      const double excess = t * len - (len - clearance);
      if (excess <= 0) continue;
      Eigen::Vector3d p;
      int face = 0;
      wq.distance(c + t * q, &p, &face);
      for (int k = 0; k < 3; ++k) {
        const int i = F(face, k);
        next(i) = std::max(r_min(i), std::min(next(i), r(i) - excess - 0.05));
      }
      any = true;
    }
    if (!any) return sweep;
    if ((next - r).cwiseAbs().maxCoeff() < 1e-9) return sweep;  // held at the floor
    r = next;
  }
  return 50;
}

// Skin vertices seen from outside: the ray along the outward vertex normal meets neither the skin
// nor the eyes again. The rest lines the mouth pocket and the eye sockets (hidden behind lips,
// lids and eyeballs), which the wraps do not follow.
std::vector<int> exposed_skin_vertices(const HeadModel& model, const SurfaceQuery& skin) {
  const RowMatX3d N = vertex_normals(model.skin);
  std::unique_ptr<SurfaceQuery> eyes;
  if (model.eyes.num_faces() > 0) eyes = std::make_unique<SurfaceQuery>(model.eyes);
  std::vector<int> out;
  for (int v = 0; v < model.skin.num_vertices(); ++v) {
    const V3 n = N.row(v).transpose();
    const V3 p = V3(model.skin.V.row(v)) + 1e-3 * n;
    if (skin.ray_hit(p, n, false) >= 0) continue;
    if (eyes && eyes->ray_hit(p, n, false) >= 0) continue;
    out.push_back(v);
  }
  return out;
}

// Make `outer` at least `t` from `inner`: radially (r_out >= r_in + t) and in distance (every
// vertex of each wrap at least t from the other wrap); violators push `outer` out.
void enforce_gap(const Eigen::VectorXd& inner, Eigen::VectorXd& outer, double t,
                 const RowMatX3d& D, const RowMatX3i& F, const Adjacency& adj, const V3& c) {
  const double want = t * 1.02 + 1e-3;
  for (int i = 0; i < outer.size(); ++i) outer(i) = std::max(outer(i), inner(i) + want);
  const TriMesh in = radial_mesh(D, F, c, inner);
  const SurfaceQuery q_in(in);
  for (int sweep = 0; sweep < 100; ++sweep) {
    const TriMesh out = radial_mesh(D, F, c, outer);
    const SurfaceQuery q_out(out);
    Eigen::VectorXd next = outer;
    bool any = false;
    for (int i = 0; i < outer.size(); ++i) {
      const double d_in = q_out.distance(in.V.row(i));   // inner vertex to outer surface
      const double d_out = q_in.distance(out.V.row(i));  // outer vertex to inner surface
      const double d = std::min(d_in, d_out);
      if (d < want) {
        const double push = want - d + 0.05;
        next(i) = std::max(next(i), outer(i) + push);
        for (int n : adj[i]) next(n) = std::max(next(n), outer(n) + 0.5 * push);
        any = true;
      }
    }
    if (!any) return;
    outer = next;
  }
  throw std::runtime_error("build_wraps: minimum layer thickness not reached after 100 sweeps");
}

// The wrap centre, from the skin and the eyes, not from the bone: in the mid-sagittal plane at
// the eyes' height (e = the centre of the eyeballs' bounding box, the midpoint between the two
// eyeball centres; without eyeballs the midpoint of the eye_centre_L/R landmarks), halfway
// between the front and the back of the skin along the face's axis +Z through e (the head's
// length at eye level, nasion to occiput). The head is longest and roughly round there, so the
// rays from this point meet the skin, the muscles and the skull about squarely, and the point
// lies in the braincase behind the orbits, about level with the ear canals. It follows the skin
// and eyes the wraps are built around (template, fit and import alike) and does not move when the
// bone is edited (template version 3 lowered the vertex and cut the spine off the cranium: the
// former centre, from the fixed bone's bounding box, moved 2-4 mm with that and changed the tets
// at the mouth; docs/model-format.md). If that point is not well inside the skull it moves
// towards the cranium's centroid until it is.
V3 wrap_centre(const HeadModel& model, const SurfaceQuery& skull, const SurfaceQuery& skin) {
  V3 e;
  if (model.eyes.num_vertices() > 0) {
    e = 0.5 * (model.eyes.V.colwise().minCoeff() + model.eyes.V.colwise().maxCoeff()).transpose();
  } else {
    const int eye_l = landmark_skin_vertex(model, "eye_centre_L"), eye_r = landmark_skin_vertex(model, "eye_centre_R");
    if (eye_l < 0 || eye_r < 0)
      throw std::invalid_argument("build_wraps: the model has neither eyeballs nor eye_centre_L / eye_centre_R landmarks (the wrap centre)");
    e = 0.5 * (V3(model.skin.V.row(eye_l)) + V3(model.skin.V.row(eye_r)));
  }
  const V3 axis(0, 0, 1);
  const double front = skin.ray_hit(e, axis, true), back = skin.ray_hit(e, -axis, true);
  if (front < 0 || back < 0)
    throw std::invalid_argument("build_wraps: the face's axis through the eyes' midpoint misses the skin (the wrap centre)");
  V3 c = e + 0.5 * (front - back) * axis;
  V3 mean = V3::Zero();
  int n = 0;
  for (int v = 0; v < model.skull.num_vertices(); ++v) {
    if (model.skull_part(v) != kCranium) continue;
    mean += V3(model.skull.V.row(v));
    ++n;
  }
  if (n == 0) throw std::invalid_argument("build_wraps: skull has no cranium vertices");
  mean /= n;
  for (int it = 0; it <= 20; ++it) {
    const V3 p = c + (mean - c) * it / 20.0;
    if (skull.inside(p) && skull.distance(p) > 5.0) return p;
  }
  throw std::invalid_argument("build_wraps: no point found well inside the cranium");
}

}  // namespace

void build_wraps(HeadModel& model, int level, double min_thickness_mm, double skin_clearance_mm) {
  if (model.skin.num_faces() == 0 || model.skull.num_faces() == 0)
    throw std::invalid_argument("build_wraps: model has no skin or skull");
  if (model.skull_part.size() != model.skull.num_vertices())
    throw std::invalid_argument("build_wraps: skull_part size differs from skull vertex count");
  Timer timer;
  const TriMesh sphere = icosphere(level);
  const RowMatX3d& D = sphere.V;
  const RowMatX3i& F = sphere.F;
  const Adjacency adj = vertex_neighbours(sphere);
  const SurfaceQuery q_skull(model.skull), q_skin(model.skin);
  const V3 c = wrap_centre(model, q_skull, q_skin);
  constexpr double kOffset = 0.5;  // clearance between a wrap and its surface (mm)
  const double edge_angle = std::acos(D.row(F(0, 0)).dot(D.row(F(0, 1))));

  // Radii of a wrap around a closed surface that every direction meets: covering radius plus
  // the offset, smoothed (never below that), pushed out of any intersection.
  auto covering_wrap = [&](const TriMesh& surface, const SurfaceQuery& query, const char* name) {
    const Eigen::VectorXd cover = covering_radius(surface, query, c, D, adj);
    if (cover.minCoeff() <= 0)
      throw std::invalid_argument(std::string("build_wraps: a direction from the centre misses the ") + name);
    const Eigen::VectorXd r_min = cover.array() + kOffset;
    Eigen::VectorXd r = r_min;
    smooth_up(r, r_min, adj, 3);
    push_out_intersections(r, surface, query, D, F, adj, c, 0.3);
    return r;
  };
  Eigen::VectorXd rb = covering_wrap(model.skull, q_skull, "skull");
  // Skin wrap (before the muscle wrap, which sits between where there is no muscle).
  Eigen::VectorXd rs = covering_wrap(model.skin, q_skin, "skin");

  // Skull wrap below the skin (where the drum over a concavity covers skin); bone that the skin
  // comes closer to than the clearance ends up outside the skull wrap (check_model reports it).
  const std::vector<int> exposed = exposed_skin_vertices(model, q_skin);
  pull_in_below(rb, model.skin, exposed, D, F, c, skin_clearance_mm, 0.3);

  // Muscle wrap: around the muscles where a direction meets one, else 40% of the way from the
  // skull wrap to the skin wrap; blended over a few rings, never below either requirement.
  Eigen::VectorXd rm_min = rb.array() + 0.4 * (rs - rb).array();
  std::unique_ptr<SurfaceQuery> q_muscle;
  if (model.muscles.num_faces() > 0) {
    q_muscle = std::make_unique<SurfaceQuery>(model.muscles);
    const Eigen::VectorXd rc = covering_radius(model.muscles, *q_muscle, c, D, adj);
    for (int i = 0; i < rc.size(); ++i)
      if (rc(i) > 0) rm_min(i) = std::max(rm_min(i), rc(i) + kOffset);
  }
  Eigen::VectorXd rm = rm_min;
  smooth_up(rm, rm_min, adj, 4);
  if (q_muscle) push_out_intersections(rm, model.muscles, *q_muscle, D, F, adj, c, 0.3);

  // Nesting with the minimum thickness: skull wrap < muscle wrap < skin wrap.
  enforce_gap(rb, rm, min_thickness_mm, D, F, adj, c);
  enforce_gap(rm, rs, min_thickness_mm, D, F, adj, c);

  model.skull_wrap = radial_mesh(D, F, c, rb);
  model.muscle_wrap = radial_mesh(D, F, c, rm);
  model.skin_wrap = radial_mesh(D, F, c, rs);
  model.level = level;

  // Part per skull-wrap vertex: that of the nearest skull face's first vertex (lower teeth
  // count as mandible, upper teeth and spine as cranium).
  model.skull_wrap_part.resize(D.rows());
  for (int i = 0; i < D.rows(); ++i) {
    int face = 0;
    q_skull.distance(model.skull_wrap.V.row(i), nullptr, &face);
    const int part = model.skull_part(model.skull.F(face, 0));
    model.skull_wrap_part(i) = (part == kMandible || part == kLowerTeeth) ? kMandible : kCranium;
  }
  log::info("wraps: level %d, %d vertices, centre (%.1f, %.1f, %.1f), edge angle %.2f deg (%.2f s)",
            level, static_cast<int>(D.rows()), c.x(), c.y(), c.z(), edge_angle * 180 / M_PI,
            timer.seconds());
}

}  // namespace softdeca::lhm
