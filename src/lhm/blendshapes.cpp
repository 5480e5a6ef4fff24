// The procedural ARKit rig of the template: 52 smooth, compactly supported skin displacement
// fields around the landmarks (conventions in lhm/rig.hpp), and the linear rig.
//
// Building blocks (all mm):
//   bump(c, R)    Wendland C2 bump around a landmark (compact support, C2).
//   side(x)       smooth one-sided weight for Left/Right shapes (no crease at the midline).
//   jaw weight w  harmonic function over the skin graph: 1 on the lower lip's central part and
//                 the chin, 0 on the upper lip's central part, above the subnasale, behind the
//                 mandible and on the neck. Across the mouth slit it jumps (the two lips are far
//                 apart along the surface), elsewhere it blends smoothly: lower-lip shapes use w,
//                 upper-lip shapes 1 - w, the jaw shapes w times the rigid mandible motion.
//   lids          rotations about the eyeball centre (x axis for up/down, y axis for in/out),
//                 so lids slide over the eyeball at constant radius: the angle profile is 1 at the
//                 lid margin (angle psi of the vertex about the eye centre in the y-z plane) and
//                 falls off toward the brow (upper) or cheek (lower), times a lateral profile
//                 (1 - t^2)^2 that vanishes at the canthi. A blink turns the upper lid by 90% of
//                 the aperture angle between the upper- and lower-lid landmarks.
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <functional>
#include <stdexcept>

#include "lhm/fields.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rig.hpp"

namespace softdeca::lhm {

using V3 = Eigen::Vector3d;
using fields::ellipsoid_bump;
using fields::ellipsoid_plateau;
using fields::side_weight;
using fields::smoothstep;
using fields::wendland;

Eigen::VectorXd harmonic_field(const TriMesh& mesh, const std::vector<char>& fixed, const Eigen::VectorXd& values,
                               const std::vector<char>& active) {
  const int n = mesh.num_vertices();
  auto is_active = [&](int v) { return active.empty() || active[v]; };
  // Free vertices get consecutive unknown indices.
  std::vector<int> unknown(n, -1);
  int nu = 0;
  for (int v = 0; v < n; ++v)
    if (is_active(v) && !fixed[v]) unknown[v] = nu++;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int v = 0; v < n; ++v)
    if (is_active(v) && fixed[v]) u(v) = values(v);
  if (nu == 0) return u;
  // Uniform Laplacian rows of the free vertices: sum_j (u_i - u_j) = 0 over unique edges.
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      edges.emplace_back(a, b);
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nu);
  for (auto [a, b] : edges)
    for (int s = 0; s < 2; ++s) {
      const int i = s ? b : a, j = s ? a : b;
      if (unknown[i] < 0) continue;
      trip.emplace_back(unknown[i], unknown[i], 1.0);
      if (unknown[j] >= 0) trip.emplace_back(unknown[i], unknown[j], -1.0);
      else rhs(unknown[i]) += u(j);  // fixed or inactive (0) neighbour
    }
  Eigen::SparseMatrix<double> L(nu, nu);
  L.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(L);
  if (solver.info() != Eigen::Success) throw std::runtime_error("harmonic_field: Laplacian factorisation failed");
  const Eigen::VectorXd x = solver.solve(rhs);
  for (int v = 0; v < n; ++v)
    if (unknown[v] >= 0) u(v) = x(unknown[v]);
  return u;
}

std::array<V3, 2> eyeball_centres(const HeadModel& m) {
  std::array<V3, 2> c{V3::Zero(), V3::Zero()};
  std::array<int, 2> count{0, 0};
  for (int v = 0; v < m.eyes.num_vertices(); ++v) {
    const int s = m.eyes.V(v, 0) > 0 ? 0 : 1;
    c[s] += m.eyes.V.row(v).transpose();
    ++count[s];
  }
  if (!count[0] || !count[1]) throw std::invalid_argument("the model has no eyeballs on both sides");
  c[0] /= count[0];
  c[1] /= count[1];
  return c;
}

namespace {

Eigen::Matrix3d rotation(const V3& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

/// Sign s such that rotating by s * angle about jaw_axis moves a point below and in front of
/// the pivot (the chin) downward: the opening sense.
double jaw_open_sign(const HeadModel& m) {
  const V3 chin_dir(0, -1, 1);
  return (rotation(m.jaw_axis, kJawOpenRadians) * chin_dir).y() < chin_dir.y() ? 1.0 : -1.0;
}

/// Landmarks and derived fields the shapes are built from.
struct FaceFrame {
  const HeadModel& m;
  V3 upper_lip, lower_lip, stomion, chin, menton, subnasale, jaw_angle_L;
  std::array<V3, 2> corner, cheek, brow_inner, brow_outer, nostril, upper_lid, lower_lid, eye;
  std::array<double, 2> aperture{}, psi_upper{}, psi_lower{};
  double mouth_half_width = 0, eye_radius = 0;
  double jaw_open_sign = 1;  ///< sign making a positive jawOpen rotation move the chin down
  Eigen::VectorXd jaw;       ///< harmonic jaw weight, #S

  explicit FaceFrame(const HeadModel& model) : m(model) {
    auto L = [&](const std::string& n) { return fields::landmark(m, n); };
    const char* sfx[2] = {"_L", "_R"};
    upper_lip = L("upper_lip");
    lower_lip = L("lower_lip");
    chin = L("chin");
    menton = L("menton");
    subnasale = L("subnasale");
    jaw_angle_L = L("jaw_angle_L");
    for (int s = 0; s < 2; ++s) {
      corner[s] = L(std::string("mouth_corner") + sfx[s]);
      cheek[s] = L(std::string("cheek") + sfx[s]);
      brow_inner[s] = L(std::string("brow_inner") + sfx[s]);
      brow_outer[s] = L(std::string("brow_outer") + sfx[s]);
      nostril[s] = L(std::string("nostril") + sfx[s]);
      upper_lid[s] = L(std::string("upper_lid") + sfx[s]);
      lower_lid[s] = L(std::string("lower_lid") + sfx[s]);
    }
    stomion = V3(0.0, 0.5 * (upper_lip.y() + lower_lip.y()), 0.5 * (upper_lip.z() + lower_lip.z()));
    mouth_half_width = 0.5 * std::abs(corner[0].x() - corner[1].x());
    eye = eyeball_centres(m);
    double r = 0;
    int n = 0;
    for (int v = 0; v < m.eyes.num_vertices(); ++v, ++n)
      r += (m.eyes.V.row(v).transpose() - eye[m.eyes.V(v, 0) > 0 ? 0 : 1]).norm();
    eye_radius = r / n;
    for (int s = 0; s < 2; ++s) lid_margins(s);
    jaw_open_sign = lhm::jaw_open_sign(m);
    jaw = jaw_weight();
  }

  /// Lid margins of eye s: angles psi = atan2(dy, dz) about the eyeball centre of the skin
  /// vertices in the pupil column (|dx| < 3 mm, in front, within 2.5 radii) that bound the
  /// opening: the smallest psi above 0 (upper margin) and the largest below 0 (lower margin).
  /// Falls back to the upper_lid/lower_lid landmarks when the column has no opening.
  void lid_margins(int s) {
    double up = 1e9, lo = -1e9;
    for (int v = 0; v < m.skin.num_vertices(); ++v) {
      const V3 r = m.skin.V.row(v).transpose() - eye[s];
      if (std::abs(r.x()) > 3.0 || r.z() <= 0 || r.norm() > 2.5 * eye_radius) continue;
      const double psi = std::atan2(r.y(), r.z());
      if (psi > 0) up = std::min(up, psi);
      else lo = std::max(lo, psi);
    }
    if (up > 1e8 || lo < -1e8 || up - lo < 2.0 * M_PI / 180.0) {
      const V3 u = upper_lid[s] - eye[s], l = lower_lid[s] - eye[s];
      up = std::atan2(u.y(), u.z());
      lo = std::atan2(l.y(), l.z());
    }
    psi_upper[s] = up;
    psi_lower[s] = lo;
    aperture[s] = up - lo;
    if (!(aperture[s] > 0)) throw std::invalid_argument("upper lid is not above the lower lid");
  }

  /// Harmonic jaw weight (see the file comment); constraints in mm around the landmarks.
  Eigen::VectorXd jaw_weight() const {
    const int n = m.skin.num_vertices();
    std::vector<char> fixed(n, 0);
    Eigen::VectorXd val = Eigen::VectorXd::Zero(n);
    const double y_st = stomion.y(), z_front = stomion.z();
    for (int v = 0; v < n; ++v) {
      const V3 x = m.skin.V.row(v).transpose();
      const bool central_lip = std::abs(x.x()) < 0.6 * mouth_half_width && x.z() > z_front - 12.0 &&
                               std::abs(x.y() - y_st) < 15.0;
      if ((central_lip && x.y() < y_st - 0.5) || (x - chin).norm() < 15.0 || (x - menton).norm() < 15.0) {
        fixed[v] = 1;
        val(v) = 1.0;
      } else if ((central_lip && x.y() > y_st + 0.5) || x.y() > subnasale.y() || x.z() < jaw_angle_L.z() - 10.0 ||
                 x.y() < menton.y() - 30.0) {
        fixed[v] = 1;
      }
    }
    return harmonic_field(m.skin, fixed, val);
  }

  /// Jaw weight for the side motions, continuous across the mouth slit:
  ///   w' = (1 - t) w + t / 2,   t = mouth plateau (1 within half its semi-axes).
  /// A closed mouth shifted sideways keeps its lips together (the lower lip drags the upper),
  /// so over the lips both take the weight 1/2; w's jump across the slit would shear the
  /// touching lips through each other. Outside the mouth region w' = w.
  double side_jaw_weight(const V3& x, int v) const {
    const double t = mouth(x, 10.0, 22.0, 25.0, 0.5);
    return (1.0 - t) * jaw(v) + 0.5 * t;
  }

  /// Mouth plateau around the stomion, semi-axes (half width + extra_x, ry, rz), 1 inside r0.
  double mouth(const V3& x, double extra_x = 10.0, double ry = 22.0, double rz = 25.0, double r0 = 0.45) const {
    return ellipsoid_plateau(x, stomion, V3(mouth_half_width + extra_x, ry, rz), r0);
  }

  /// Lid profile of eye s at x: `upper` (1 at the upper-lid margin) or lower; 0 outside the eye.
  double lid(const V3& x, int s, bool upper) const {
    const V3 r = x - eye[s];
    const double t = std::abs(r.x()) / (1.3 * eye_radius);
    if (t >= 1.0) return 0.0;
    const double lateral = (1 - t * t) * (1 - t * t);
    const double radial = 1.0 - smoothstep(1.5 * eye_radius, 2.8 * eye_radius, r.norm());
    const double psi = std::atan2(r.y(), r.z());
    const double pu = psi_upper[s], pl = psi_lower[s], deg = M_PI / 180.0;
    double a;
    if (upper) a = psi <= pu ? smoothstep(pl, pu, psi) : 1.0 - smoothstep(pu + 10 * deg, pu + 70 * deg, psi);
    else a = psi >= pl ? 1.0 - smoothstep(pl, pu, psi) : smoothstep(pl - 60 * deg, pl - 8 * deg, psi);
    return a * lateral * radial;
  }

  /// Displacement of x rotated about `axis` through eye s by `angle`.
  V3 eye_rotation(const V3& x, int s, const V3& axis, double angle) const {
    return rotation(axis, angle) * (x - eye[s]) + eye[s] - x;
  }
};

using Field = std::function<V3(const V3& x, int v)>;

}  // namespace

void build_template_blendshapes(HeadModel& model) {
  const FaceFrame f(model);
  const int n = model.skin.num_vertices();
  const V3 X = V3::UnitX(), Y = V3::UnitY();
  std::vector<Field> shape(52);
  auto set = [&](const char* name, Field fn) {
    const int i = arkit_index(name);
    if (i < 0) throw std::logic_error(std::string("unknown shape ") + name);
    shape[i] = std::move(fn);
  };
  const char* LR[2] = {"Left", "Right"};
  auto nm = [&](const char* base, int s) { return std::string(base) + LR[s]; };
  auto sgn = [](int s) { return s == 0 ? 1.0 : -1.0; };  // +X for Left

  for (int s = 0; s < 2; ++s) {
    const double sx = sgn(s);
    const V3 brow = 0.5 * (f.brow_inner[s] + f.brow_outer[s]);
    // Brows: corrugator/depressors pull down and in; frontalis lifts.
    set(nm("browDown", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return V3(-sx * 1.5, -4.0, 1.0) * ellipsoid_bump(x, brow, V3(24, 16, 20)) * side_weight(x.x(), s == 0 ? 1 : -1);
    });
    set(nm("browOuterUp", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return V3(0, 5.0, 0.5) * ellipsoid_bump(x, f.brow_outer[s], V3(18, 18, 18)) * side_weight(x.x(), s == 0 ? 1 : -1);
    });
    set(nm("cheekSquint", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return V3(0, 4.0, 1.0) * ellipsoid_bump(x, f.cheek[s], V3(20, 18, 20)) * side_weight(x.x(), s == 0 ? 1 : -1);
    });
    // Lids: rotations about the eyeball centre (see the file comment).
    const double A = f.aperture[s];
    set(nm("eyeBlink", s).c_str(), [=, &f](const V3& x, int) -> V3 { return f.eye_rotation(x, s, X, 0.9 * A * f.lid(x, s, true)); });
    set(nm("eyeWide", s).c_str(), [=, &f](const V3& x, int) -> V3 { return f.eye_rotation(x, s, X, -0.3 * A * f.lid(x, s, true)); });
    set(nm("eyeSquint", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return f.eye_rotation(x, s, X, -0.25 * A * f.lid(x, s, false)) +
             V3(0, 2.0, 0.5) * ellipsoid_bump(x, f.cheek[s], V3(18, 14, 18)) * side_weight(x.x(), s == 0 ? 1 : -1);
    });
    set(nm("eyeLookDown", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return f.eye_rotation(x, s, X, 0.3 * A * f.lid(x, s, true) + 0.15 * A * f.lid(x, s, false));
    });
    set(nm("eyeLookUp", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return f.eye_rotation(x, s, X, -0.2 * A * f.lid(x, s, true) - 0.1 * A * f.lid(x, s, false));
    });
    // In = toward the nose: -X for the left eye. A rotation by +b about +Y moves the front to +X.
    const double look = 5.0 * M_PI / 180.0;
    auto lids = [=, &f](const V3& x) { return std::min(1.0, f.lid(x, s, true) + f.lid(x, s, false)); };
    set(nm("eyeLookIn", s).c_str(), [=, &f](const V3& x, int) -> V3 { return f.eye_rotation(x, s, Y, -sx * look * lids(x)); });
    set(nm("eyeLookOut", s).c_str(), [=, &f](const V3& x, int) -> V3 { return f.eye_rotation(x, s, Y, sx * look * lids(x)); });

    // Mouth corners.
    const V3 c = f.corner[s];
    const int side = s == 0 ? 1 : -1;
    set(nm("mouthSmile", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return (V3(sx * 5.0, 6.0, -4.0) * ellipsoid_bump(x, c, V3(22, 24, 24)) +
              V3(0, 2.5, 1.0) * ellipsoid_bump(x, f.cheek[s], V3(18, 18, 18))) * side_weight(x.x(), side);
    });
    set(nm("mouthFrown", s).c_str(), [=](const V3& x, int) -> V3 {
      return V3(sx * 1.0, -6.0, -1.0) * ellipsoid_bump(x, c, V3(18, 20, 20)) * side_weight(x.x(), side);
    });
    set(nm("mouthDimple", s).c_str(), [=](const V3& x, int) -> V3 {
      return V3(sx * 2.5, 0.5, -3.0) * ellipsoid_bump(x, c, V3(15, 15, 15)) * side_weight(x.x(), side);
    });
    set(nm("mouthStretch", s).c_str(), [=](const V3& x, int) -> V3 {
      return V3(sx * 6.0, -3.0, -2.0) * ellipsoid_bump(x, c, V3(22, 22, 22)) * side_weight(x.x(), side);
    });
    set(nm("mouthPress", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return V3(sx * 0.5, 0, -2.5) * f.mouth(x, 2.0, 14.0, 16.0) * side_weight(x.x(), side);
    });
    set(nm("mouthLowerDown", s).c_str(), [=, &f](const V3& x, int v) -> V3 {
      return V3(0, -5.0, 1.0) * f.jaw(v) * f.mouth(x, 0.0, 20.0, 22.0) * side_weight(x.x(), side, 10.0);
    });
    set(nm("mouthUpperUp", s).c_str(), [=, &f](const V3& x, int v) -> V3 {
      return V3(0, 5.0, 1.0) * (1.0 - f.jaw(v)) * f.mouth(x, 0.0, 20.0, 22.0) * side_weight(x.x(), side, 10.0);
    });
    set(nm("noseSneer", s).c_str(), [=, &f](const V3& x, int) -> V3 {
      return V3(0, 3.0, 0.5) * ellipsoid_bump(x, f.nostril[s] + V3(sx * 4.0, 3.0, -3.0), V3(14, 16, 14)) *
             side_weight(x.x(), side, 3.0);
    });
  }

  set("browInnerUp", [&](const V3& x, int) -> V3 {
    const double b = std::min(1.0, ellipsoid_bump(x, f.brow_inner[0], V3(16, 18, 18)) +
                                       ellipsoid_bump(x, f.brow_inner[1], V3(16, 18, 18)));
    return V3(0, 5.0, 0.5) * b;
  });
  set("cheekPuff", [&](const V3& x, int) -> V3 {
    V3 d = V3::Zero();
    for (int s = 0; s < 2; ++s)
      d += V3(sgn(s) * 6.0, 0, 2.5) * ellipsoid_bump(x, 0.5 * (f.corner[s] + f.cheek[s]), V3(22, 24, 24));
    return d;
  });

  // Jaw: rigid mandible motion weighted by the jaw field.
  const V3 p = model.jaw_pivot;
  const Eigen::Matrix3d R_open = rotation(model.jaw_axis, f.jaw_open_sign * kJawOpenRadians);
  auto open = [&, R_open, p](const V3& x, int v) -> V3 { return f.jaw(v) * (R_open * (x - p) + p - x); };
  set("jawOpen", open);
  set("jawForward", [&](const V3&, int v) -> V3 { return V3(0, 0, kJawForwardMm) * f.jaw(v); });
  // Side motions would shear the touching lips along the slit (jump of the jaw weight across
  // it) through each other: over the lips they use side_jaw_weight, continuous in space.
  const Eigen::Matrix3d R_left = rotation(Y, kJawSideRadians), R_right = rotation(Y, -kJawSideRadians);
  set("jawLeft", [&, R_left, p](const V3& x, int v) -> V3 { return f.side_jaw_weight(x, v) * (R_left * (x - p) + p - x); });
  set("jawRight", [&, R_right, p](const V3& x, int v) -> V3 { return f.side_jaw_weight(x, v) * (R_right * (x - p) + p - x); });
  // mouthClose is ARKit's lip closure *relative to jawOpen*: it undoes jawOpen on the lips, so
  // jawOpen = mouthClose = 1 gives an open jaw with closed lips. Alone it presses the lower lip
  // into the upper one (as in ARKit): validate it together with jawOpen.
  set("mouthClose", [&, open](const V3& x, int v) -> V3 { return -open(x, v) * f.mouth(x, 8.0, 22.0, 25.0, 0.5); });

  set("mouthFunnel", [&](const V3& x, int v) -> V3 {
    const double w = f.jaw(v);
    return V3(-0.15 * x.x(), 1.5 * (1 - w) - 1.5 * w, 5.0) * f.mouth(x);
  });
  set("mouthPucker", [&](const V3& x, int) -> V3 { return V3(-0.3 * x.x(), 0, 8.0) * f.mouth(x); });
  set("mouthLeft", [&](const V3& x, int) -> V3 { return V3(6.0, 0, 0) * f.mouth(x, 15.0, 25.0, 25.0); });
  set("mouthRight", [&](const V3& x, int) -> V3 { return V3(-6.0, 0, 0) * f.mouth(x, 15.0, 25.0, 25.0); });
  set("mouthRollLower", [&](const V3& x, int v) -> V3 { return V3(0, -1.0, -4.0) * f.jaw(v) * f.mouth(x, 5.0, 12.0, 15.0); });
  set("mouthRollUpper", [&](const V3& x, int v) -> V3 { return V3(0, 1.0, -4.0) * (1 - f.jaw(v)) * f.mouth(x, 5.0, 12.0, 15.0); });
  set("mouthShrugLower", [&](const V3& x, int v) -> V3 {
    return V3(0, 3.0, 2.0) * ellipsoid_bump(x, f.chin, V3(22, 18, 20)) + V3(0, 0, 2.5) * f.jaw(v) * f.mouth(x, 5.0, 12.0, 15.0);
  });
  set("mouthShrugUpper", [&](const V3& x, int v) -> V3 { return V3(0, 2.5, 1.5) * (1 - f.jaw(v)) * f.mouth(x, 5.0, 12.0, 15.0); });
  // No tongue in the skin: tongueOut parts the lips (lower lip down and forward).
  set("tongueOut", [&](const V3& x, int v) -> V3 { return V3(0, -3.0, 1.0) * f.jaw(v) * f.mouth(x, 0.0, 14.0, 16.0); });

  Blendshapes& b = model.blendshapes;
  b.names.assign(arkit_names().begin(), arkit_names().end());
  b.deltas.assign(52, RowMatX3d::Zero(n, 3));
  for (int i = 0; i < 52; ++i) {
    if (!shape[i]) throw std::logic_error("blendshape " + arkit_names()[i] + " has no field");
    for (int v = 0; v < n; ++v) b.deltas[i].row(v) = shape[i](model.skin.V.row(v).transpose(), v).transpose();
  }
}

RowMatX3d linear_rig(const HeadModel& model, const std::array<double, 52>& weights) {
  const Blendshapes& b = model.blendshapes;
  if (b.deltas.size() != 52) throw std::invalid_argument("the model has no 52-shape rig");
  RowMatX3d out = model.skin.V;
  for (int i = 0; i < 52; ++i)
    if (weights[i] != 0.0) out += weights[i] * b.deltas[i];
  return out;
}

Eigen::Isometry3d mandible_transform(const HeadModel& model, const std::array<double, 52>& w) {
  const V3 p = model.jaw_pivot;
  const double sign = jaw_open_sign(model);  // same opening sense as the rig
  const double open = w[arkit_index("jawOpen")], fwd = w[arkit_index("jawForward")];
  const double side = w[arkit_index("jawLeft")] - w[arkit_index("jawRight")];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(V3(0, 0, kJawForwardMm * fwd));
  T.translate(p);
  T.rotate(Eigen::AngleAxisd(side * kJawSideRadians, V3::UnitY()));
  T.rotate(Eigen::AngleAxisd(sign * open * kJawOpenRadians, model.jaw_axis.normalized()));
  T.translate(-p);
  return T;
}

}  // namespace softdeca::lhm
