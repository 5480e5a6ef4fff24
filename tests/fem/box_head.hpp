#pragma once
// A box-shaped stand-in head for FEM unit tests (no CGAL, no template build).
#include <Eigen/Core>
#include <random>
#include <vector>

#include "core/mesh.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::test {

/// A box [0, n h]^3 of Kuhn-split cubes as a stand-in head: bottom layer z = 0 is skull (cranium
/// for x < half, mandible for x >= half when `with_mandible`), every tet a muscle tet, the
/// "skin" = random points embedded by barycentric coordinates.
inline lhm::HeadModel box_model(int n, double h, bool with_mandible) {
  lhm::HeadModel m;
  const int nn = n + 1;
  auto id = [nn](int i, int j, int k) { return i + nn * (j + nn * k); };
  m.tets.mesh.V.resize(nn * nn * nn, 3);
  for (int k = 0; k < nn; ++k)
    for (int j = 0; j < nn; ++j)
      for (int i = 0; i < nn; ++i) m.tets.mesh.V.row(id(i, j, k)) << i * h, j * h, k * h;
  std::vector<Eigen::RowVector4i> tets;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          Eigen::RowVector4i t;
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            c[p[s]] += 1;
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          const auto& V = m.tets.mesh.V;
          if (tet_signed_volume(V.row(t[0]), V.row(t[1]), V.row(t[2]), V.row(t[3])) < 0) std::swap(t[2], t[3]);
          tets.push_back(t);
        }
  m.tets.mesh.T.resize(static_cast<Eigen::Index>(tets.size()), 4);
  for (std::size_t e = 0; e < tets.size(); ++e) m.tets.mesh.T.row(static_cast<Eigen::Index>(e)) = tets[e];
  const Eigen::Index T = m.tets.mesh.T.rows();
  m.tets.region = Eigen::VectorXi::Constant(T, lhm::kMuscleLayer);
  m.tets.muscle = Eigen::VectorXi::Zero(T);
  m.tets.fibre = RowMatX3d::Zero(T, 3);
  m.tets.layer = Eigen::VectorXi::Zero(T);
  m.tets.node_class = Eigen::VectorXi::Zero(m.tets.mesh.V.rows());
  for (Eigen::Index v = 0; v < m.tets.mesh.V.rows(); ++v)
    if (m.tets.mesh.V(v, 2) == 0.0)
      m.tets.node_class[v] = (with_mandible && m.tets.mesh.V(v, 0) >= 0.5 * n * h) ? lhm::kMandibleNode
                                                                                   : lhm::kCraniumNode;
  // Skin: random points in the upper half, embedded in their tets.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int S = 200;
  m.skin.V.resize(S, 3);
  m.embedding.tet.resize(S);
  m.embedding.bary.resize(S, 4);
  m.embedding.dist = Eigen::VectorXd::Zero(S);
  for (int s = 0; s < S; ++s) {
    const int e = static_cast<int>(u(rng) * (T / 2)) + static_cast<int>(T / 2);
    Eigen::Vector4d b(u(rng), u(rng), u(rng), u(rng));
    b /= b.sum();
    m.embedding.tet[s] = e;
    m.embedding.bary.row(s) = b.transpose();
    m.skin.V.row(s).setZero();
    for (int a = 0; a < 4; ++a) m.skin.V.row(s) += b[a] * m.tets.mesh.V.row(m.tets.mesh.T(e, a));
  }
  m.blendshapes.deltas.assign(52, RowMatX3d::Zero(S, 3));
  m.blendshapes.names.resize(52);
  m.jaw_pivot = Eigen::Vector3d(0.5 * n * h, 0.0, -5.0);
  m.jaw_axis = Eigen::Vector3d::UnitX();
  return m;
}

}  // namespace softdeca::test
