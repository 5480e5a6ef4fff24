// Activation data: the harmonic extension reproduces linear fields, zero weights give A = I,
// stretches of a known field, and the HDF5 cache round trip with its staleness check.
#include <gtest/gtest.h>
#include <mpi.h>

#include <Eigen/Dense>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "fem/activation.hpp"
#include "fem/jaw.hpp"
#include "lhm/head_model.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

/// A box [0, n h]^3 of Kuhn-split cubes as a stand-in head: bottom layer z = 0 is skull (cranium
/// for x < half, mandible for x >= half when `with_mandible`), every tet a muscle tet, the
/// "skin" = random points embedded by barycentric coordinates.
lhm::HeadModel box_model(int n, double h, bool with_mandible) {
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

}  // namespace

TEST(Activation, HarmonicExtensionReproducesLinearFields) {
  // Patch test of the P1 Laplacian: every boundary node prescribed with a linear field, the
  // interior reproduces it to round-off.
  lhm::HeadModel m = box_model(4, 5.0, false);
  const double top = 20.0;
  auto on_boundary = [&](Eigen::Index v) {
    const auto x = m.tets.mesh.V.row(v);
    return x.minCoeff() == 0.0 || x.maxCoeff() == top;
  };
  for (Eigen::Index v = 0; v < m.tets.mesh.V.rows(); ++v)
    m.tets.node_class[v] = on_boundary(v) ? lhm::kCraniumNode : lhm::kFreeNode;
  Eigen::Matrix3d G;
  G << 0.05, 0.02, -0.01, 0.0, -0.03, 0.04, 0.01, 0.0, 0.08;
  const RowMatX3d skin_disp = m.skin.V * G.transpose();
  const RowMatX3d node_disp = m.tets.mesh.V * G.transpose();
  const auto u = extend_skin_displacements(m, {skin_disp}, {node_disp});
  ASSERT_EQ(u.size(), 1u);
  EXPECT_LT((u[0] - node_disp).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Activation, SoftSkinConstraintConvergesWithItsWeight) {
  // Top face free, skin points in the upper tets: the skin term pulls the extension towards the
  // linear field the skin follows; the misfit falls like 1 / skin_weight.
  lhm::HeadModel m = box_model(4, 5.0, false);
  for (Eigen::Index v = 0; v < m.tets.mesh.V.rows(); ++v) {
    const auto x = m.tets.mesh.V.row(v);
    const bool side = x(0) == 0.0 || x(0) == 20.0 || x(1) == 0.0 || x(1) == 20.0 || x(2) == 0.0;
    m.tets.node_class[v] = side ? lhm::kCraniumNode : lhm::kFreeNode;
  }
  Eigen::Matrix3d G;
  G << 0.05, 0.02, -0.01, 0.0, -0.03, 0.04, 0.01, 0.0, 0.08;
  const RowMatX3d skin_disp = m.skin.V * G.transpose();
  const RowMatX3d node_disp = m.tets.mesh.V * G.transpose();
  double err[2];
  const double weights[2] = {1e2, 1e4};
  for (int k = 0; k < 2; ++k) {
    ActivationOptions o;
    o.skin_weight = weights[k];
    err[k] = (extend_skin_displacements(m, {skin_disp}, {node_disp}, o)[0] - node_disp).cwiseAbs().maxCoeff();
  }
  EXPECT_LT(err[1], 0.05 * err[0]);
  EXPECT_LT(err[1], 1e-3 * node_disp.cwiseAbs().maxCoeff());
}

TEST(Activation, ZeroWeightsGiveIdentityAndStretchesMatchTheField) {
  lhm::HeadModel m = box_model(3, 4.0, true);
  // One shape (index 43: mouthSmileLeft) moves the skin by a linear field; with the skull fixed
  // the extension is not linear, but its F must be non-trivial.
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G(0, 0) = 0.1;
  m.blendshapes.deltas[43] = m.skin.V * G.transpose();
  const ActivationData d = compute_activation(m);
  ASSERT_EQ(d.muscle_tets.size(), m.tets.mesh.T.rows());
  std::array<double, 52> zero{};
  for (Eigen::Index e = 0; e < d.muscle_tets.size(); ++e)
    EXPECT_EQ((d.blend(e, zero) - Eigen::Matrix3d::Identity()).norm(), 0.0);
  // Shapes with zero skin deltas and no jaw motion have log S = 0 exactly.
  EXPECT_EQ(d.log_stretch[0].norm(), 0.0);
  EXPECT_GT(d.log_stretch[43].norm(), 1e-3);
  // jawOpen moves the mandible half of the skull layer: non-zero stretch.
  EXPECT_GT(d.log_stretch[kJawOpenIndex].norm(), 1e-3);
  // Blending is exp of the weighted log: weight 2 squares the activation.
  std::array<double, 52> w1{}, w2{};
  w1[43] = 1.0;
  w2[43] = 2.0;
  const Eigen::Matrix3d A1 = d.blend(5, w1), A2 = d.blend(5, w2);
  EXPECT_LT((A1 * A1 - A2).norm(), 1e-12);
  EXPECT_LT((A1 - A1.transpose()).norm(), 1e-14);
  EXPECT_GT(A1.determinant(), 0.0);
}

TEST(Activation, CacheRoundTripAndStaleness) {
  lhm::HeadModel m = box_model(2, 4.0, false);
  m.blendshapes.deltas[10] = RowMatX3d::Constant(m.skin.V.rows(), 3, 0.3);
  const auto dir = std::filesystem::temp_directory_path() / ("softdeca_act_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "activation.h5";
  const ActivationData a = load_or_compute_activation(m, file);
  EXPECT_FALSE(a.from_cache);
  ASSERT_TRUE(std::filesystem::exists(file));
  const ActivationData b = load_or_compute_activation(m, file);
  EXPECT_TRUE(b.from_cache);
  for (int i = 0; i < 52; ++i) EXPECT_EQ((a.log_stretch[i] - b.log_stretch[i]).norm(), 0.0);
  EXPECT_EQ(a.muscle_tets, b.muscle_tets);
  // A changed model is stale: recomputed.
  m.blendshapes.deltas[10](0, 0) += 1.0;
  EXPECT_FALSE(load_activation(file, activation_model_hash(m)).has_value());
  const ActivationData c = load_or_compute_activation(m, file);
  EXPECT_FALSE(c.from_cache);
  std::filesystem::remove_all(dir);
}
