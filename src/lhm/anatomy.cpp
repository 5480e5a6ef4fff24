// Procedural anatomy fields (see anatomy.hpp). Plain Eigen, no CGAL.
#include "lhm/anatomy.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

namespace softdeca::lhm::anatomy {

namespace {

V3 mirror(const V3& p) { return {std::abs(p.x()), p.y(), p.z()}; }

double sd_sphere(const V3& p, const V3& c, double r) { return (p - c).norm() - r; }

// Approximate ellipsoid distance k0 (k0 - 1) / k1 with k0 = |q/r|, k1 = |q/r^2| (exact on the
// surface, first-order accurate near it).
double sd_ellipsoid(const V3& p, const V3& c, const V3& r) {
  const V3 q = p - c;
  const double k0 = q.cwiseQuotient(r).norm();
  const double k1 = q.cwiseQuotient(r.cwiseProduct(r)).norm();
  if (k1 < 1e-12) return -r.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}

double sd_capsule(const V3& p, const V3& a, const V3& b, double r) {
  const V3 ba = b - a;
  const double h = std::clamp((p - a).dot(ba) / ba.squaredNorm(), 0.0, 1.0);
  return (p - a - h * ba).norm() - r;
}

// Polynomial smooth minimum: min(a,b) - h^2 k / 4, h = max(k - |a-b|, 0) / k. smin <= min, so a
// smooth union only adds volume and a smooth difference (smax) only removes more.
double smin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
double smax(double a, double b, double k) { return -smin(-a, -b, k); }

// Early-outs (exact, not approximations): smin(a, b, k) = a whenever b >= a + k (then h = 0),
// so a primitive whose lower bound lb already satisfies lb >= a + k need not be evaluated.
// Likewise smax(a, b, k) = a whenever b <= a - k. The fields stay bit-identical.
template <class F>
double smin_lazy(double a, double lb, double k, F b) {
  return lb >= a + k ? a : smin(a, b(), k);
}

// Lower bounds on the primitives. Capsule: |p - mid| - (|b - a| / 2 + r) (triangle inequality).
double capsule_bound(const V3& p, const V3& a, const V3& b, double r) {
  return (p - 0.5 * (a + b)).norm() - 0.5 * (b - a).norm() - r;
}
// Ellipsoid (the k0 (k0 - 1) / k1 approximation): with k0 > 1, k0 / k1 >= min r and
// k0 >= |q| / max r, so the value is >= (|q| / max r - 1) min r; no bound (-inf) inside.
double ellipsoid_bound(const V3& p, const V3& c, const V3& r) {
  const double k0 = (p - c).norm() / r.maxCoeff();
  return k0 > 1.0 ? (k0 - 1.0) * r.minCoeff() : -1e300;
}

struct DepthSite {
  V3 c;          // bone-side position (mm)
  double sigma;  // Gaussian radius (mm)
  double depth;  // soft-tissue depth there (mm)
  bool paired;   // evaluated on |x|
};

// Adult mean soft-tissue depths (mm) at craniometric landmarks, after Stephan & Simpson 2008
// and De Greef et al. 2006 (rounded; the mid-cheek value sits in the 10-25 mm band).
const DepthSite kSites[] = {
    {{0, 50, 84}, 20, 5.0, false},    // forehead (metopion)
    {{0, 14, 88}, 9, 5.5, false},     // glabella
    {{0, 2, 87}, 7, 6.5, false},      // nasion
    {{0, -20, 100}, 6, 2.5, false},   // rhinion
    {{40, -32, 60}, 15, 17.0, true},  // mid-cheek
    {{66, -8, 20}, 12, 8.0, true},    // zygion
    {{0, -52, 84}, 9, 10.5, false},   // upper lip (supradentale)
    {{0, -72, 84}, 9, 11.0, false},   // lower lip (infradentale)
    {{0, -92, 82}, 10, 11.0, false},  // chin (pogonion)
    {{0, -106, 62}, 12, 7.5, false},  // menton
    {{50, -84, -4}, 14, 15.0, true},  // jaw angle (gonion)
    {{62, 28, 36}, 14, 10.0, true},   // temple
    {{32, 8, 84}, 9, 6.0, true},      // orbital rim
    {{0, -125, -30}, 35, 9.0, false}, // neck
};
constexpr double kDefaultDepth = 6.0;  // neurocranium (vertex, parietal, occiput)
constexpr double kDefaultWeight = 0.05;

// Jaw region for carving the cranium: below the occlusal plane in front of z = -8, plus the
// rami (|x| > 36, y below the condyles, -14 < z < 12). Negative inside (max/min of planes).
double jaw_region(const V3& p) {
  // Smooth max/min (k = 3 mm): Mesh_3 needs smooth creases (no feature protection here).
  const double body = smax(p.y() - kOcclusalY, -8.0 - p.z(), 3);
  const double rami = smax(smax(36.0 - std::abs(p.x()), p.y() - kCondyleY, 3),
                           smax(-14.0 - p.z(), p.z() - 12.0, 3), 3);
  return smin(body, rami, 3);
}

// Above the mandible's lower border (the plane through menton (y -106, z 75) and gonion
// (y -88, z -5)); negative above.
double below_lower_border(const V3& p) {
  const Eigen::Vector2d n = Eigen::Vector2d(80.0, 18.0).normalized();  // (y, z) normal, upward
  return -((p.y() + 106.0) * n.x() + (p.z() - 75.0) * n.y());
}

std::vector<V3> make_arch(double y) {
  // Parabolic-ish arch x = 26 sin(phi), z = front - 45 (1 - cos(phi)), then pulled inward along
  // the arch normal until the tooth (radius kToothRadius) lies 1.5 mm inside g.
  const double front = 86.0;
  std::vector<V3> arch;
  const int n = 17;
  for (int i = 0; i < n; ++i) {
    const double phi = -1.25 + 2.5 * i / (n - 1);
    V3 p(26.0 * std::sin(phi), y, front - 45.0 * (1.0 - std::cos(phi)));
    const V3 inward = (V3(0, y, 20) - p).normalized();
    for (int it = 0; it < 200 && bony_head(p) > -(kToothRadius + 1.5); ++it) p += 0.25 * inward;
    arch.push_back(p);
  }
  return arch;
}

}  // namespace

double bony_head(const V3& p) {
  const V3 m = mirror(p);
  // Smooth union of the primitives; each term is skipped (exactly) when its bound is too far.
  auto ell = [&](double d, const V3& q, const V3& c, const V3& r, double k) {
    return smin_lazy(d, ellipsoid_bound(q, c, r), k, [&] { return sd_ellipsoid(q, c, r); });
  };
  auto cap = [&](double d, const V3& q, const V3& a, const V3& b, double r, double k) {
    return smin_lazy(d, capsule_bound(q, a, b, r), k, [&] { return sd_capsule(q, a, b, r); });
  };
  double d = sd_ellipsoid(p, {0, 16, -6}, {70, 84, 91});  // neurocranium (vertex y = 100)
  d = cap(d, p, {-40, 14, 80}, {40, 14, 80}, 7, 10);       // brow ridge
  d = ell(d, p, {0, -35, 40}, {42, 32, 46}, 14);           // maxilla
  d = ell(d, m, {45, -12, 48}, {20, 13, 24}, 10);          // zygomatic bodies
  d = cap(d, m, {55, -10, 40}, {62, -8, 0}, 6, 8);         // zygomatic arches
  d = ell(d, p, {0, -72, 30}, {50, 32, 56}, 14);           // mandible hull
  d = cap(d, m, kCondyleL, kGonionL, kRamusRadius, 8);     // rami, condyle to angle
  d = ell(d, p, {0, -92, 70}, {18, 14, 14}, 8);            // chin
  d = cap(d, p, {0, 5, 84}, {0, -24, 99}, 4, 6);           // nasal bones (rhinion over their tip)
  d = cap(d, p, {0, -50, -28}, {0, -112, -32}, 46, 25);    // neck
  return d;
}

// Shepard interpolation t(p) = (w0 t0 + sum_i w_i t_i) / (w0 + sum_i w_i) with Gaussian weights
// w_i = exp(-|p - c_i|^2 / (2 sigma_i^2)): smooth and bounded by the site depths.
double depth_field(const V3& p) {
  const V3 m = mirror(p);
  double num = kDefaultWeight * kDefaultDepth, den = kDefaultWeight;
  for (const DepthSite& s : kSites) {
    const double r2 = ((s.paired ? m : p) - s.c).squaredNorm() / (2 * s.sigma * s.sigma);
    if (r2 > 18.0) continue;  // weight below 1.5e-8: skip the exp
    const double w = std::exp(-r2);
    num += w * s.depth;
    den += w;
  }
  return num / den;
}

double skin_base(const V3& p) {
  const V3 m = mirror(p);
  double d = bony_head(p) - depth_field(p);
  // Nose: a smooth union of five primitives; smin(a, b, k) >= min(a, b) - k / 4, so the union
  // is >= (min of the primitive bounds) - (3 + 6 + 6 + 4) / 4.
  const double nose_bound =
      std::min({capsule_bound(p, {0, -21, 100}, {0, -27, 106}, 3.2),
                capsule_bound(p, {0, -27, 106}, {0, -33, 113}, 5),
                sd_sphere(p, {0, -36, 113}, 8), ellipsoid_bound(m, {13, -42, 100}, {8, 7, 8}),
                capsule_bound(p, {0, -38, 110}, {0, -46, 99}, 4.5)}) - 4.75;
  d = smin_lazy(d, nose_bound, 6, [&] {
    double nose = smin(sd_capsule(p, {0, -21, 100}, {0, -27, 106}, 3.2),   // dorsum
                       sd_capsule(p, {0, -27, 106}, {0, -33, 113}, 5), 3);
    nose = smin(nose, sd_sphere(p, {0, -36, 113}, 8), 6);                  // tip
    nose = smin(nose, sd_ellipsoid(m, {13, -42, 100}, {8, 7, 8}), 6);      // alae
    return smin(nose, sd_capsule(p, {0, -38, 110}, {0, -46, 99}, 4.5), 4); // columella
  });
  const double lips_bound = std::min(ellipsoid_bound(p, {0, -56.5, 90}, {22, 6, 6}),
                                     ellipsoid_bound(p, {0, -67.5, 89}, {20, 6, 6}));
  d = smin_lazy(d, lips_bound, 5, [&] {
    return std::min(sd_ellipsoid(p, {0, -56.5, 90}, {22, 6, 6}),
                    sd_ellipsoid(p, {0, -67.5, 89}, {20, 6, 6}));
  });
  d = smin_lazy(d, ellipsoid_bound(m, {74, -2, -14}, {7, 28, 15}), 6,  // ears
                [&] { return sd_ellipsoid(m, {74, -2, -14}, {7, 28, 15}); });
  return d;
}

double skin(const V3& p) {
  const V3 m = mirror(p);
  const double base = skin_base(p);
  double d = base;
  // Eye socket: the eyeball's sphere plus 1.5 mm, joined with an almond fissure in front.
  // smax(d, -eye, 1.5) = d when -eye <= d - 1.5; eye >= min(sphere, almond bound) - 3 / 4.
  const double eye_bound = std::min(sd_sphere(m, kEyeCentreL, kEyeRadius + 1.5),
                                    ellipsoid_bound(m, kEyeCentreL + V3(0, 0, 14), {14, 5.5, 7})) -
                           0.75;
  if (-eye_bound > d - 1.5) {
    const double eye = smin(sd_sphere(m, kEyeCentreL, kEyeRadius + 1.5),
                            sd_ellipsoid(m, kEyeCentreL + V3(0, 0, 14), {14, 5.5, 7}), 3);
    d = smax(d, -eye, 1.5);
  }
  // Mouth: a slit between the lips (half-opening 1.8 mm at the centre, closing at the corners)
  // down to 7 mm below the skin, into a pocket 4.5-8 mm below the skin (in front of the
  // teeth, which sit at >= 11 mm). Depth below the skin = -skin_base.
  const double depth = -base;
  const double dy = p.y() - kMouthY;
  const double ellipse = (std::sqrt(std::pow(p.x() / 20.0, 2) + std::pow(dy / 7.0, 2)) - 1.0) * 7.0;
  // The carved region X >= max(60 - z, min(|x| - 24, ellipse) - 1.5 / 4) (slit >= |x| - 24,
  // pocket >= ellipse); smax(d, -X, 1) = d when -X <= d - 1.
  const double mouth_bound =
      std::max(60.0 - p.z(), std::min(std::abs(p.x()) - kMouthHalfWidth, ellipse) - 0.375);
  if (-mouth_bound <= d - 1.0) return d;
  const double xr = p.x() / kMouthHalfWidth;
  const double half_open = 1.8 * (1.0 - xr * xr);
  const double slit = smax(smax(std::abs(dy) - half_open, depth - 7.0, 1.0),
                           std::abs(p.x()) - kMouthHalfWidth, 1.0);
  const double pocket = smax(std::abs(depth - 6.25) - 1.75, ellipse, 1.0);
  // Only in front of the face (z > 60), or the slit would also cut the nape.
  d = smax(d, -smax(smin(slit, pocket, 1.5), 60.0 - p.z(), 1.0), 1.0);
  return d;
}

const std::vector<V3>& dental_arch(bool upper) {
  static const std::vector<V3> up = make_arch(kUpperToothY);
  static const std::vector<V3> lo = make_arch(kLowerToothY);
  return upper ? up : lo;
}

// Lower bound on teeth(p): distance to the arch's bounding box minus the tooth radius.
static double teeth_bound(const V3& p, bool upper) {
  static const auto box = [] {
    std::array<Eigen::AlignedBox3d, 2> b;
    for (int u = 0; u < 2; ++u)
      for (const V3& q : dental_arch(u == 1)) b[u].extend(q);
    return b;
  }();
  return box[upper ? 1 : 0].exteriorDistance(p) - kToothRadius;
}

// smax(d, c - teeth(p), k), skipping the capsule chain when c - teeth_bound <= d - k (exact).
static double carve_teeth(double d, const V3& p, bool upper, double c, double k) {
  if (c - teeth_bound(p, upper) <= d - k) return d;
  return smax(d, c - teeth(p, upper), k);
}

double teeth(const V3& p, bool upper) {
  const std::vector<V3>& a = dental_arch(upper);
  double d = 1e9;
  for (std::size_t i = 0; i + 1 < a.size(); ++i)
    d = std::min(d, sd_capsule(p, a[i], a[i + 1], kToothRadius));
  return d;
}

// The region of the spine: below the skull base and behind the jaw. Negative inside.
static double below_skull_base(const V3& p) { return smax(p.y() - kSkullBaseY, p.z() - kSpineFrontZ, 3); }

// The anterior nasal spine (cranium only, not in g: it gives the subnasale its bone without
// moving the skin).
static double nasal_spine(const V3& p) { return sd_capsule(p, {0, -46, 78}, {0, -46, 88}, 2.5); }

double cranium(const V3& p) {
  const V3 m = mirror(p);
  double d = bony_head(p);
  const double orbit = smin(sd_sphere(m, kEyeCentreL - V3(0, 0, 1), 17.5),
                            sd_ellipsoid(m, kEyeCentreL + V3(0, 0, 14), {17.5, 9, 10.5}), 3);
  d = smax(d, -orbit, 2);
  d = smax(d, -sd_ellipsoid(p, {0, -30, 88}, {11, 16, 10}), 2);  // nasal aperture
  d = smin(d, nasal_spine(p), 2);
  d = smax(d, 2.0 - jaw_region(p), 2);                            // jaw gap 2 mm
  d = smax(d, 2.0 - below_skull_base(p), 2);                      // spine gap 2 mm
  d = carve_teeth(d, p, true, 1.2, 1);
  d = carve_teeth(d, p, false, 1.2, 1);
  return d;
}

double mandible(const V3& p) {
  const double g = bony_head(p);
  double d = smax(g, -(g + 11.0), 3);                // 11 mm shell under g
  d = smax(d, jaw_region(p + V3(0, 1.5, 0)), 2);      // 1.5 mm below the occlusal plane / condyles
  d = smax(d, below_lower_border(p), 3);
  d = carve_teeth(d, p, true, 1.2, 1);
  d = carve_teeth(d, p, false, 1.2, 1);
  return d;
}

double spine(const V3& p) {
  double d = smax(bony_head(p), below_skull_base(p), 2);
  return smax(d, 2.0 - jaw_region(p), 2);  // clear of the mandible by the jaw gap
}

double bone(const V3& p) {
  double d = std::min({cranium(p), mandible(p), spine(p)});
  for (bool upper : {true, false})
    if (teeth_bound(p, upper) < d) d = std::min(d, teeth(p, upper));
  return d;
}

V3 gradient(double (*f)(const V3&), const V3& p, double h) {
  V3 g;
  for (int k = 0; k < 3; ++k) {
    V3 a = p, b = p;
    a[k] += h;
    b[k] -= h;
    g[k] = (f(a) - f(b)) / (2 * h);
  }
  const double n = g.norm();
  return n > 0 ? V3(g / n) : V3(0, 0, 1);
}

}  // namespace softdeca::lhm::anatomy
