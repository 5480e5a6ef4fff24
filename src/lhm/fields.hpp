#pragma once
// Smooth scalar weights for procedural displacement fields (blendshapes, identity modes).
// Internal to src/lhm. All distances in mm.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "lhm/head_model.hpp"

namespace softdeca::lhm::fields {

/// Wendland C2 bump: (1 - t)^4 (4 t + 1) for t = r / R < 1, else 0. Value 1 at r = 0, C2, compact.
inline double wendland(double r, double R) {
  const double t = r / R;
  if (t >= 1.0) return 0.0;
  const double s = 1.0 - t;
  return s * s * s * s * (4.0 * t + 1.0);
}

/// Hermite smoothstep: 0 for x <= a, 1 for x >= b, 3u^2 - 2u^3 between (a < b), or mirrored (a > b).
inline double smoothstep(double a, double b, double x) {
  const double u = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

/// Ellipsoidal Wendland bump around c with semi-axes (rx, ry, rz).
inline double ellipsoid_bump(const Eigen::Vector3d& x, const Eigen::Vector3d& c, const Eigen::Vector3d& radii) {
  return wendland((x - c).cwiseQuotient(radii).norm(), 1.0);
}

/// Plateau: 1 within distance r0 of c (ellipsoidal metric with semi-axes `radii`, unit = 1),
/// falling smoothly to 0 at normalised distance 1; r0 in (0, 1).
inline double ellipsoid_plateau(const Eigen::Vector3d& x, const Eigen::Vector3d& c, const Eigen::Vector3d& radii,
                                double r0) {
  return 1.0 - smoothstep(r0, 1.0, (x - c).cwiseQuotient(radii).norm());
}

/// Side weight: `side` = +1 (subject's left, +X), -1 (right), 0 (both: 1). Smooth across the
/// midline over +-`width` mm so that one-sided shapes leave no crease at x = 0.
inline double side_weight(double x, int side, double width = 6.0) {
  if (side == 0) return 1.0;
  return smoothstep(-width, width, side * x);
}

/// Skin position of the named landmark; throws std::invalid_argument if missing.
inline Eigen::Vector3d landmark(const HeadModel& m, const std::string& name) {
  for (const Landmark& l : m.landmarks)
    if (l.name == name) {
      if (l.skin_vertex < 0 || l.skin_vertex >= m.skin.num_vertices())
        throw std::invalid_argument("landmark " + name + " has no valid skin vertex");
      return m.skin.V.row(l.skin_vertex).transpose();
    }
  throw std::invalid_argument("the model has no landmark '" + name + "'");
}

}  // namespace softdeca::lhm::fields
