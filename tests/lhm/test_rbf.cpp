#include <gtest/gtest.h>

#include <random>

#include "lhm/icosphere.hpp"
#include "lhm/rbf.hpp"

using namespace softdeca;

namespace {
/// An ellipsoidal "head" (mm) from the level-3 icosphere, slightly bumpy so it is not symmetric.
RowMatX3d head_points() {
  RowMatX3d V = lhm::icosphere(3).V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double bump = 1.0 + 0.05 * std::sin(3 * V(i, 0)) * std::cos(2 * V(i, 1));
    V.row(i) = Eigen::RowVector3d(75 * V(i, 0), 110 * V(i, 1), 97 * V(i, 2)) * bump;
  }
  return V;
}
}  // namespace

TEST(Rbf, ReproducesCentres) {
  const RowMatX3d C = head_points();
  RowMatX3d T = C;
  for (Eigen::Index i = 0; i < C.rows(); ++i)
    T.row(i) += Eigen::RowVector3d(3 * std::sin(C(i, 1) / 20), 2 * std::cos(C(i, 0) / 15), 4 * std::sin(C(i, 2) / 30));
  lhm::RbfWarp warp(C, T);
  EXPECT_LT(warp.centre_residual(), 1e-6);
  EXPECT_LT((warp.apply(C) - T).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Rbf, IdenticalSkinsGiveTheIdentity) {
  const RowMatX3d C = head_points();
  lhm::RbfWarp warp(C, C);
  RowMatX3d P = 0.5 * C;  // interior points
  EXPECT_LT((warp.apply(P) - P).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((warp.jacobian(Eigen::Vector3d(1, 2, 3)) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(Rbf, ReproducesAffineMapsExactly) {
  const RowMatX3d C = head_points();
  Eigen::Matrix3d A;
  A << 1.1, 0.05, -0.02, 0.03, 0.95, 0.04, -0.01, 0.02, 1.07;
  const Eigen::RowVector3d b(4.0, -2.0, 7.5);
  const RowMatX3d T = (C * A.transpose()).rowwise() + b;
  lhm::RbfWarp warp(C, T);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-150, 150);
  RowMatX3d P(200, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << u(rng), u(rng), u(rng);
  const RowMatX3d expect = (P * A.transpose()).rowwise() + b;
  EXPECT_LT((warp.apply(P) - expect).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((warp.jacobian(Eigen::Vector3d(10, -20, 30)) - A).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Rbf, JacobianMatchesFiniteDifferences) {
  const RowMatX3d C = head_points();
  RowMatX3d T = C;
  for (Eigen::Index i = 0; i < C.rows(); ++i) T(i, 2) += 5 * std::exp(-C.row(i).squaredNorm() / 5000);
  lhm::RbfWarp warp(C, T);
  const Eigen::Vector3d p(12, 30, -40);
  const double h = 1e-4;
  Eigen::Matrix3d fd;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e(k) = h;
    fd.col(k) = (warp.apply(Eigen::Vector3d(p + e)) - warp.apply(Eigen::Vector3d(p - e))) / (2 * h);
  }
  EXPECT_LT((warp.jacobian(p) - fd).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Rbf, FarthestPointSampleIsDeterministicAndSpread) {
  const RowMatX3d V = head_points();
  const auto a = lhm::farthest_point_sample(V, 100, {5, 7});
  const auto b = lhm::farthest_point_sample(V, 100, {5, 7});
  ASSERT_EQ(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[0], 5);
  EXPECT_EQ(a[1], 7);
  double min_d = 1e30;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) min_d = std::min(min_d, (V.row(a[i]) - V.row(a[j])).norm());
  EXPECT_GT(min_d, 10.0);  // 100 points over a ~1.2e5 mm^2 surface are >= ~2 cm apart
}
