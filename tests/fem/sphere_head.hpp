#pragma once
// A spherical stand-in head built with the real LHM stages (prism split, muscle labels,
// embedding) from concentric icosphere wraps: skull wrap r = 60, muscle wrap r = 70, skin wrap
// r = 80 mm, skin r = 78; one ellipsoidal "zygomaticus" on the front left; the skull wrap's
// lower front is mandible. mouthSmileLeft (43) lifts the skin over the muscle; jawOpen (24)
// follows the rig's mandible motion on the lower front.
#include <cmath>

#include "lhm/icosphere.hpp"
#include "lhm/pipeline.hpp"
#include "lhm/rig.hpp"

namespace softdeca::test {

inline lhm::HeadModel sphere_head(int level, int layers) {
  lhm::HeadModel m;
  const TriMesh unit = lhm::icosphere(level);
  auto scaled = [&](double r) {
    TriMesh t = unit;
    t.V *= r;
    return t;
  };
  m.skull_wrap = scaled(60.0);
  m.muscle_wrap = scaled(70.0);
  m.skin_wrap = scaled(80.0);
  m.skull_wrap_part = Eigen::VectorXi::Constant(unit.num_vertices(), lhm::kCranium);
  for (int v = 0; v < unit.num_vertices(); ++v)
    if (unit.V(v, 1) < -0.3 && unit.V(v, 2) > 0.2) m.skull_wrap_part[v] = lhm::kMandible;
  // One muscle: an ellipsoid in the muscle layer on the front left cheek.
  const Eigen::Vector3d c = 65.0 * Eigen::Vector3d(0.35, -0.1, 0.93).normalized();
  TriMesh mu = lhm::icosphere(2);
  const Eigen::Vector3d radii(18.0, 14.0, 7.0);
  for (int v = 0; v < mu.num_vertices(); ++v)
    mu.V.row(v) = (c + radii.cwiseProduct(mu.V.row(v).transpose())).transpose();
  m.muscles = mu;
  lhm::Muscle muscle;
  muscle.name = "zygomaticus_major_L";
  muscle.group = "zygomaticus_major";
  muscle.side = 1;
  muscle.origin = c + Eigen::Vector3d(12, 8, -3);
  muscle.insertion = c - Eigen::Vector3d(12, 8, -3);
  muscle.first_face = 0;
  muscle.num_faces = mu.num_faces();
  m.muscle_table = {muscle};
  lhm::build_tet_layers(m, layers);
  m.skin = lhm::icosphere(level + 1);
  m.skin.V *= 78.0;
  lhm::embed_skin(m);
  m.level = level;
  // Rig: the smile lifts and pulls back the skin over the muscle; the jaw shapes follow the
  // mandible motion on the lower front of the skin (smoothly faded).
  m.jaw_pivot = Eigen::Vector3d(0.0, 0.0, -10.0);
  m.jaw_axis = Eigen::Vector3d::UnitX();
  const int S = m.skin.num_vertices();
  m.blendshapes.names.assign(lhm::arkit_names().begin(), lhm::arkit_names().end());
  m.blendshapes.deltas.assign(52, RowMatX3d::Zero(S, 3));
  const Eigen::Vector3d cs = 78.0 * c.normalized();
  std::array<double, 52> open{};
  open[lhm::arkit_index("jawOpen")] = 1.0;
  const Eigen::Isometry3d T = lhm::mandible_transform(m, open);
  for (int s = 0; s < S; ++s) {
    const Eigen::Vector3d x = m.skin.V.row(s).transpose();
    const double g = std::exp(-(x - cs).squaredNorm() / (2.0 * 15.0 * 15.0));
    m.blendshapes.deltas[43].row(s) = (g * Eigen::Vector3d(2.0, 4.0, -1.0)).transpose();
    const Eigen::Vector3d u = x.normalized();
    const double jaw = std::clamp((-u.y() - 0.2) / 0.2, 0.0, 1.0) * std::clamp((u.z() - 0.1) / 0.2, 0.0, 1.0);
    m.blendshapes.deltas[24].row(s) = (jaw * (T * x - x)).transpose();
  }
  return m;
}

}  // namespace softdeca::test
