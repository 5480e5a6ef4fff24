// Muscle shape-targeting term: gradient and Hessian against finite differences at the 12-dof
// element level (random F, near-inverted and inverted ones), A = I gives the passive material,
// and the rest-shape equivalence (A Dm, det(A) V).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "fem/activation.hpp"
#include "fem/muscle_term.hpp"

using namespace softdeca::fem;

namespace {

// A smooth, inversion-safe test density with analytic derivatives (compressible Neo-Hookean in J,
// no log): psi = mu/2 (I_C - 3) - mu (J - 1) + lambda/2 (J - 1)^2.
// P = mu F + (lambda (J - 1) - mu) dJ/dF;  dP/dF = mu I + (lambda (J-1) - mu) d2J/dF2 + lambda g g^T.
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
PassiveDensity test_density(double mu, double lambda) {
  return [mu, lambda](const Eigen::Matrix3d& F, int order, DensityDerivs& out) {
    const double J = F.determinant();
    out.psi = 0.5 * mu * (F.squaredNorm() - 3.0) - mu * (J - 1.0) + 0.5 * lambda * (J - 1.0) * (J - 1.0);
    if (order < 1) return;
    const Eigen::Vector3d f0 = F.col(0), f1 = F.col(1), f2 = F.col(2);
    Eigen::Matrix3d dJ;
    dJ.col(0) = f1.cross(f2);
    dJ.col(1) = f2.cross(f0);
    dJ.col(2) = f0.cross(f1);
    const double c = lambda * (J - 1.0) - mu;
    out.P = mu * F + c * dJ;
    if (order < 2) return;
    Mat9 HJ = Mat9::Zero();
    HJ.block<3, 3>(0, 3) = -skew(f2);
    HJ.block<3, 3>(0, 6) = skew(f1);
    HJ.block<3, 3>(3, 0) = skew(f2);
    HJ.block<3, 3>(3, 6) = -skew(f0);
    HJ.block<3, 3>(6, 0) = -skew(f1);
    HJ.block<3, 3>(6, 3) = skew(f0);
    const Eigen::Map<const Eigen::Matrix<double, 9, 1>> g(dJ.data());
    out.dPdF = mu * Mat9::Identity() + c * HJ + lambda * g * g.transpose();
  };
}

Eigen::Matrix3d random_spd(std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Vec6 L;
  for (int i = 0; i < 6; ++i) L[i] = u(rng);
  return sym_exp(L);
}

struct Tet {
  Mat43 X;
  Eigen::Matrix3d Dm_inv;
  double volume;
};
Tet reference_tet() {
  Tet t;
  t.X << 0, 0, 0, 10, 1, 0, 2, 9, 1, 1, 2, 11;
  Eigen::Matrix3d Dm;
  for (int a = 0; a < 3; ++a) Dm.col(a) = (t.X.row(a + 1) - t.X.row(0)).transpose();
  t.Dm_inv = Dm.inverse();
  t.volume = Dm.determinant() / 6.0;
  return t;
}

/// Current positions realising deformation gradient F (x = F X + shift).
Mat43 deform(const Tet& t, const Eigen::Matrix3d& F) {
  Mat43 x;
  for (int a = 0; a < 4; ++a) x.row(a) = (F * t.X.row(a).transpose()).transpose() + Eigen::RowVector3d(1, -2, 3);
  return x;
}

void check_fd(const PassiveDensity& passive, const Tet& t, const Eigen::Matrix3d& F, const Activation& act) {
  const Mat43 x = deform(t, F);
  Vec12 g;
  Mat12 H;
  const double E = actuated_element(passive, x, t.Dm_inv, t.volume, act, 2, &g, &H);
  ASSERT_TRUE(std::isfinite(E));
  const double h = 1e-6;
  Vec12 g_fd;
  Mat12 H_fd;
  for (int k = 0; k < 12; ++k) {
    Mat43 xp = x, xm = x;
    xp(k / 3, k % 3) += h;
    xm(k / 3, k % 3) -= h;
    Vec12 gp, gm;
    const double Ep = actuated_element(passive, xp, t.Dm_inv, t.volume, act, 1, &gp, nullptr);
    const double Em = actuated_element(passive, xm, t.Dm_inv, t.volume, act, 1, &gm, nullptr);
    g_fd[k] = (Ep - Em) / (2 * h);
    H_fd.col(k) = (gp - gm) / (2 * h);
  }
  const double gscale = std::max(1.0, g.norm()), hscale = std::max(1.0, H.norm());
  EXPECT_LT((g - g_fd).norm() / gscale, 1e-6) << "F=\n" << F << "\ndet " << F.determinant();
  EXPECT_LT((H - H_fd).norm() / hscale, 1e-6) << "F=\n" << F << "\ndet " << F.determinant();
  EXPECT_LT((H - H.transpose()).norm() / hscale, 1e-12);
}

}  // namespace

TEST(MuscleTerm, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  const PassiveDensity passive = test_density(1.7, 8.3);
  const Tet t = reference_tet();
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 9; ++i) F(i / 3, i % 3) += u(rng);
    if (trial % 4 == 1) {  // near-inverted: squash one direction to det ~ 1e-3
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Vector3d s = svd.singularValues();
      s[2] = 1e-3;
      F = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
    } else if (trial % 4 == 2) {  // inverted: reflect one column
      F.col(0) = -F.col(0);
    }
    check_fd(passive, t, F, Activation::from(random_spd(rng, 0.3)));
  }
}

TEST(MuscleTerm, IdentityActivationIsThePassiveMaterial) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const PassiveDensity passive = test_density(2.0, 5.0);
  const Activation I = Activation::from(Eigen::Matrix3d::Identity());
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 9; ++i) F(i / 3, i % 3) += u(rng);
    DensityDerivs a, p;
    actuated_density(passive, F, I, 2, a);
    passive(F, 2, p);
    EXPECT_NEAR(a.psi, p.psi, 1e-13 * std::max(1.0, std::abs(p.psi)));
    EXPECT_LT((a.P - p.P).norm(), 1e-12 * std::max(1.0, p.P.norm()));
    EXPECT_LT((a.dPdF - p.dPdF).norm(), 1e-12 * std::max(1.0, p.dPdF.norm()));
  }
}

TEST(MuscleTerm, TargetShapeIsStressFreeAndEqualsRestShapeChange) {
  std::mt19937 rng(11);
  const PassiveDensity passive = test_density(1.0, 10.0);
  const Tet t = reference_tet();
  const Activation act = Activation::from(random_spd(rng, 0.3));
  // F = R A is a zero of the stress and of the energy.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  DensityDerivs d;
  actuated_density(passive, R * act.A, act, 1, d);
  EXPECT_NEAR(d.psi, 0.0, 1e-12);
  EXPECT_LT(d.P.norm(), 1e-12);
  // Same energy as a passive tet with rest edges A Dm and volume det(A) V.
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 1) = 0.2;
  F(2, 2) = 1.3;
  const Mat43 x = deform(t, F);
  const double E = actuated_element(passive, x, t.Dm_inv, t.volume, act, 0, nullptr, nullptr);
  const Eigen::Matrix3d Dm2 = act.A * t.Dm_inv.inverse();
  const double E2 = actuated_element(passive, x, Dm2.inverse(), t.volume * act.det_A,
                                     Activation::from(Eigen::Matrix3d::Identity()), 0, nullptr, nullptr);
  EXPECT_NEAR(E, E2, 1e-10 * std::abs(E));
}

TEST(SymmetricLogExp, RoundTripAndBlendAtZeroIsIdentity) {
  std::mt19937 rng(5);
  for (int k = 0; k < 10; ++k) {
    const Eigen::Matrix3d S = random_spd(rng, 0.5);
    EXPECT_LT((sym_exp(sym_log(S)) - S).norm(), 1e-12);
  }
  const Eigen::Matrix3d F = (Eigen::Matrix3d() << 1.2, 0.3, 0, -0.1, 0.9, 0.2, 0, 0.1, 1.1).finished();
  const Eigen::Matrix3d S = polar_stretch(F, 1e-3, 1e3);
  EXPECT_LT((S * S - F.transpose() * F).norm(), 1e-12);
  const Eigen::Matrix3d Rm = F * S.inverse();
  EXPECT_LT((Rm.transpose() * Rm - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}
