#pragma once
// A synthetic layered head for testing the tet stages without the procedural anatomy:
// wraps = concentric, anisotropically scaled and smoothly perturbed icospheres (one shared
// triangulation), skull = a sphere inside the skull wrap, muscles = small spheres and one torus
// ("orbicularis_oris", a ring muscle) between skull wrap and muscle wrap, skin = a finer
// perturbed sphere between muscle wrap and skin wrap, optionally with a dent that reaches
// inside the skull wrap (vertices outside every tet).
#include <cmath>

#include "lhm/head_model.hpp"
#include "lhm/icosphere.hpp"

namespace softdeca::test {

/// Radius (before scaling) of wrap `k` (0 skull, 1 muscle, 2 skin) in unit direction u.
inline double wrap_radius(int k, const Eigen::Vector3d& u) {
  const double base[3] = {70.0, 80.0, 92.0};
  const double amp[3] = {0.06, 0.05, 0.07};
  const double f = std::sin(3.0 * u.x() + 1.0) * std::cos(2.0 * u.y()) + 0.5 * u.z() * u.z();
  return base[k] * (1.0 + amp[k] * f);
}
inline Eigen::Vector3d head_scale() { return {0.8, 1.1, 1.0}; }

inline Eigen::Vector3d on_shell(double radius, const Eigen::Vector3d& u) {
  return radius * u.cwiseProduct(head_scale());
}

inline TriMesh scaled_sphere(const Eigen::Vector3d& c, double r, int level) {
  TriMesh m = lhm::icosphere(level);
  for (int v = 0; v < m.num_vertices(); ++v) m.V.row(v) = (c + r * Eigen::Vector3d(m.V.row(v))).transpose();
  return m;
}

/// Closed torus, outward: ring radius R around `axis` through c, tube radius a.
inline TriMesh torus(const Eigen::Vector3d& c, const Eigen::Vector3d& axis, double R, double a, int nu, int nv) {
  const Eigen::Vector3d n = axis.normalized();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  TriMesh m;
  m.V.resize(nu * nv, 3);
  m.F.resize(2 * nu * nv, 3);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      const Eigen::Vector3d radial = std::cos(u) * e1 + std::sin(u) * e2;
      m.V.row(i * nv + j) = (c + (R + a * std::cos(v)) * radial + a * std::sin(v) * n).transpose();
    }
  int f = 0;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a0 = i * nv + j, a1 = ((i + 1) % nu) * nv + j, b0 = i * nv + (j + 1) % nv,
                b1 = ((i + 1) % nu) * nv + (j + 1) % nv;
      m.F.row(f++) << a0, a1, b1;
      m.F.row(f++) << a0, b1, b0;
    }
  return m;
}

inline void append(TriMesh& all, const TriMesh& part) {
  const int nv = all.num_vertices(), nf = all.num_faces();
  all.V.conservativeResize(nv + part.num_vertices(), 3);
  all.V.bottomRows(part.num_vertices()) = part.V;
  all.F.conservativeResize(nf + part.num_faces(), 3);
  all.F.bottomRows(part.num_faces()) = part.F.array() + nv;
}

/// The synthetic model; `dent` pulls the skin around -Z+Y (the "mouth") inside the skull wrap.
inline lhm::HeadModel synthetic_head(int level, bool dent = false) {
  lhm::HeadModel m;
  m.identity = "synthetic";
  m.level = level;
  const TriMesh ico = lhm::icosphere(level);
  TriMesh* wraps[3] = {&m.skull_wrap, &m.muscle_wrap, &m.skin_wrap};
  for (int k = 0; k < 3; ++k) {
    *wraps[k] = ico;
    for (int v = 0; v < ico.num_vertices(); ++v) {
      const Eigen::Vector3d u = ico.V.row(v);
      wraps[k]->V.row(v) = on_shell(wrap_radius(k, u), u).transpose();
    }
  }
  m.skull_wrap_part.resize(ico.num_vertices());
  for (int v = 0; v < ico.num_vertices(); ++v)
    m.skull_wrap_part[v] = ico.V(v, 1) < -0.5 && ico.V(v, 2) > 0 ? lhm::kMandible : lhm::kCranium;

  // Skull: a sphere well inside the skull wrap (min radius 70 * 0.94 * 0.8).
  m.skull = scaled_sphere(Eigen::Vector3d::Zero(), 45.0, 3);
  m.skull_part = Eigen::VectorXi::Zero(m.skull.num_vertices());
  for (int v = 0; v < m.skull.num_vertices(); ++v)
    if (m.skull.V(v, 1) < -20) m.skull_part[v] = lhm::kMandible;

  // Skin: finer sphere halfway between muscle and skin wrap (level+1 so it is not the wrap's
  // triangulation); optional dent deep inside the skull wrap.
  m.skin = lhm::icosphere(std::min(level + 1, 5));
  for (int v = 0; v < m.skin.num_vertices(); ++v) {
    const Eigen::Vector3d u = m.skin.V.row(v);
    double r = 0.5 * (wrap_radius(1, u) + wrap_radius(2, u));
    if (dent) {
      const double c = u.dot(Eigen::Vector3d(0, -0.3, 1).normalized());
      if (c > 0.97) r = 50.0;  // a small cap, pulled inside the skull wrap
    }
    m.skin.V.row(v) = on_shell(r, u).transpose();
  }

  // Muscles between skull wrap and muscle wrap: spheres along a few directions, one torus.
  auto mid = [](const Eigen::Vector3d& dir) {
    const Eigen::Vector3d u = dir.normalized();
    return on_shell(0.5 * (wrap_radius(0, u) + wrap_radius(1, u)), u);
  };
  const Eigen::Vector3d dirs[] = {{1, 0.3, 0.5}, {-1, 0.3, 0.5}, {0, 1, 0.2}, {0.2, -0.2, 1}};
  const char* names[] = {"zygomaticus_major_L", "zygomaticus_major_R", "frontalis_L", "risorius_L"};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d c = mid(dirs[i]);
    lhm::Muscle mu;
    mu.name = names[i];
    mu.group = std::string(names[i]).substr(0, std::string(names[i]).size() - 2);
    mu.side = i == 1 ? -1 : 1;
    const Eigen::Vector3d along = dirs[i].normalized().cross(Eigen::Vector3d::UnitY()).normalized();
    mu.origin = c - 3.0 * along;
    mu.insertion = c + 3.0 * along;
    mu.first_face = m.muscles.num_faces();
    const TriMesh s = scaled_sphere(c, 3.0, 2);
    mu.num_faces = s.num_faces();
    append(m.muscles, s);
    m.muscle_table.push_back(mu);
  }
  {
    // The ring around the "mouth" direction, tube inside the muscle layer.
    const Eigen::Vector3d n = Eigen::Vector3d(0, -0.3, 1).normalized();
    const Eigen::Vector3d c = mid(n);
    const TriMesh t = torus(c, n, 8.0, 1.5, 48, 12);
    lhm::Muscle mu;
    mu.name = "orbicularis_oris";
    mu.group = "orbicularis_oris";
    mu.origin = c + 8.0 * n.unitOrthogonal();
    mu.insertion = c - 8.0 * n.unitOrthogonal();
    mu.first_face = m.muscles.num_faces();
    mu.num_faces = t.num_faces();
    append(m.muscles, t);
    m.muscle_table.push_back(mu);
  }
  return m;
}

}  // namespace softdeca::test
