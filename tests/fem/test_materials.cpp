// Materials and P1 element kernels against central finite differences, at random F including
// near-inverted and (for the stable neo-Hookean) inverted ones.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <map>
#include <random>
#include <string>

#include "core/error.hpp"
#include "fem/elements.hpp"
#include "fem/materials/registry.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

// Random F = R diag(s) R' with singular values s in [lo, hi], times -1 for inverted ones.
Mat3 random_F(std::mt19937& rng, double lo, double hi, bool invert) {
  std::uniform_real_distribution<double> U(-1, 1), S(lo, hi);
  Mat3 A;
  for (int i = 0; i < 9; ++i) A.data()[i] = U(rng);
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 Uq = svd.matrixU(), Vq = svd.matrixV();
  if (Uq.determinant() < 0) Uq.col(0) *= -1;
  if (Vq.determinant() < 0) Vq.col(0) *= -1;
  Eigen::Vector3d s(S(rng), S(rng), S(rng));
  if (invert) s[2] = -s[2];
  return Uq * s.asDiagonal() * Vq.transpose();
}

double rel(double err, double scale) { return err / std::max(scale, 1.0); }

struct Case {
  double lo, hi;
  bool invert;
};

// Checks P and dP/dF at F; false (and a test failure) when the material refused F.
bool check_material(const Material& m, const Mat3& F) {
  const double h = 1e-6;
  MaterialEval e;
  if (!m.evaluate(F, kAll, e)) {
    ADD_FAILURE() << "evaluate refused F =\n" << F;
    return false;
  }
  Mat3 P_fd;
  Mat9 T_fd;
  for (int d = 0; d < 9; ++d) {
    Mat3 Fp = F, Fm = F;
    Fp.data()[d] += h;
    Fm.data()[d] -= h;
    P_fd.data()[d] = (m.energy(Fp) - m.energy(Fm)) / (2 * h);
    T_fd.col(d) = vec(m.stress(Fp) - m.stress(Fm)) / (2 * h);
  }
  EXPECT_LT(rel((e.P - P_fd).norm(), e.P.norm()), 1e-6) << "F =\n" << F;
  EXPECT_LT(rel((e.dPdF - T_fd).norm(), e.dPdF.norm()), 1e-6) << "F =\n" << F;
  EXPECT_LT((e.dPdF - e.dPdF.transpose()).norm(), 1e-10 * std::max(1.0, e.dPdF.norm()));
  return true;
}

}  // namespace

TEST(Materials, RegistryHasBoth) {
  const auto names = material_names();
  EXPECT_EQ(names.at(0), "stable-neo-hookean");
  EXPECT_NE(std::find(names.begin(), names.end(), "neo-hookean"), names.end());
}

TEST(Materials, RestStateIsStressFree) {
  for (const auto& name : material_names()) {
    auto m = test::material(name, 10.0, 0.45);
    MaterialEval e;
    ASSERT_TRUE(m->evaluate(Mat3::Identity(), kAll, e));
    EXPECT_NEAR(e.psi, 0.0, 1e-15) << name;
    EXPECT_LT(e.P.norm(), 1e-15) << name;
  }
}

TEST(Materials, StableNeoHookeanMatchesLinearElasticityAtRest) {
  // Tangent at F = I must equal the linear-elastic one of (E, nu): mu (dF + dF^T) + lambda tr(dF) I.
  const double E = 1.0, nu = 0.3;  // MPa
  auto m = test::material("stable-neo-hookean", 1000.0 * E, nu);
  const Lame l = lame_from_young_poisson(E, nu);
  const Mat9 T = m->tangent(Mat3::Identity());
  for (int d = 0; d < 9; ++d) {
    Mat3 dF = Mat3::Zero();
    dF.data()[d] = 1.0;
    const Mat3 lin = l.mu * (dF + dF.transpose()) + l.lambda * dF.trace() * Mat3::Identity();
    EXPECT_LT((Eigen::Map<const Mat3>(T.col(d).data()) - lin).norm(), 1e-12);
  }
}

TEST(Materials, GradientAndTangentMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::map<std::string, int> checked;  // F the material evaluated and that were checked
  const std::vector<Case> regular = {{0.8, 1.25, false}, {0.3, 3.0, false}, {0.02, 0.2, false}};  // incl. near-inverted
  for (const auto& name : material_names()) {
    for (double nu : {0.3, 0.45, -0.2}) {
      auto m = test::material(name, 1000.0, nu);
      std::vector<Case> cases = regular;
      if (m->defined_for_inverted()) cases.push_back({0.2, 1.5, true}), cases.push_back({0.01, 0.1, true});
      for (const auto& c : cases)
        for (int i = 0; i < 20; ++i) {
          SCOPED_TRACE(name + " nu=" + std::to_string(nu));
          if (check_material(*m, random_F(rng, c.lo, c.hi, c.invert))) ++checked[name];
        }
    }
  }
  // Every material evaluated every F of its cases (3 regular ones, +2 inverted ones where defined).
  for (const auto& name : material_names()) {
    const bool inverted = test::material(name)->defined_for_inverted();
    EXPECT_EQ(checked[name], 3 * 20 * (inverted ? 5 : 3)) << name;
  }
}

TEST(Materials, NeoHookeanReportsDomainErrorWhenInverted) {
  auto m = test::material("neo-hookean");
  std::mt19937 rng(3);
  MaterialEval e;
  EXPECT_FALSE(m->evaluate(random_F(rng, 0.5, 1.5, true), kAll, e));
  EXPECT_FALSE(std::isfinite(e.psi));
  auto s = test::material("stable-neo-hookean");
  EXPECT_TRUE(s->evaluate(random_F(rng, 0.5, 1.5, true), kAll, e));
  EXPECT_TRUE(std::isfinite(e.psi));
}

TEST(Materials, InvalidParametersThrowInputError) {
  MaterialParams p;
  auto expect_field = [&](const MaterialParams& q, const std::string& field) {
    try {
      make_material(q, "scene.toml", "material");
      ADD_FAILURE() << "no error for " << field;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "material." + field);
      EXPECT_EQ(e.file(), "scene.toml");
    }
  };
  auto q = p; q.youngs_kpa = 0; expect_field(q, "youngs_kpa");
  q = p; q.youngs_kpa = std::nan(""); expect_field(q, "youngs_kpa");
  q = p; q.poisson = 0.5; expect_field(q, "poisson");
  q = p; q.poisson = -1.0; expect_field(q, "poisson");
  q = p; q.density = -1; expect_field(q, "density");
  q = p; q.model = "rubber"; expect_field(q, "model");
}

TEST(Elements, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  constexpr int kTrials = 30;
  for (const auto& name : material_names()) {
    SCOPED_TRACE(name);
    auto m = test::material(name, 1000.0, 0.4);
    int ran = 0;  // trials whose element was inside the material's domain and got checked
    for (int trial = 0; trial < kTrials; ++trial) {
      Mat34 X;
      X << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
      X += 0.2 * Mat34::NullaryExpr([&] { return U(rng); });
      TetShape shape = p1_shape(X);
      if (shape.volume < 0) X.col(2).swap(X.col(3)), shape = p1_shape(X);
      // Current positions: X deformed by a random F (inverted in some trials for stable NH) + noise.
      const bool invert = m->defined_for_inverted() && trial % 3 == 0;
      const Mat3 F = random_F(rng, 0.3, 2.0, invert);
      Mat34 x = F * X;
      x += 0.05 * Mat34::NullaryExpr([&] { return U(rng); });
      ElementEval ev;
      if (!p1_element_eval(*m, shape, x, kAll, false, ev)) {
        // Only a material undefined for inverted F may refuse, and only an element the noise
        // inverted; anything else is a failed evaluation.
        EXPECT_FALSE(m->defined_for_inverted()) << "trial " << trial;
        EXPECT_LE(p1_deformation_gradient(shape, x).determinant(), 0.0) << "trial " << trial;
        continue;
      }
      ++ran;
      const double h = 1e-6;
      Vec12 g_fd;
      Mat12 H_fd;
      for (int d = 0; d < 12; ++d) {
        Mat34 xp = x, xm = x;
        xp.data()[d] += h;
        xm.data()[d] -= h;
        ElementEval ep, em;
        ASSERT_TRUE(p1_element_eval(*m, shape, xp, kEnergy | kStress, false, ep)) << "trial " << trial;
        ASSERT_TRUE(p1_element_eval(*m, shape, xm, kEnergy | kStress, false, em)) << "trial " << trial;
        g_fd[d] = (ep.energy - em.energy) / (2 * h);
        H_fd.col(d) = (ep.gradient - em.gradient) / (2 * h);
      }
      EXPECT_LT(rel((ev.gradient - g_fd).norm(), ev.gradient.norm()), 1e-6) << name;
      EXPECT_LT(rel((ev.hessian - H_fd).norm(), ev.hessian.norm()), 1e-6) << name;
      // Translation invariance: gradient sums to zero per axis.
      EXPECT_LT((ev.gradient.segment<3>(0) + ev.gradient.segment<3>(3) + ev.gradient.segment<3>(6) +
                 ev.gradient.segment<3>(9)).norm(), 1e-10 * std::max(1.0, ev.gradient.norm()));
      // PSD projection gives a PSD Hessian.
      ElementEval pp;
      ASSERT_TRUE(p1_element_eval(*m, shape, x, kTangent, true, pp)) << "trial " << trial;
      Eigen::SelfAdjointEigenSolver<Mat12> eig(pp.hessian);
      EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-9 * std::max(1.0, pp.hessian.norm()));
    }
    // A material defined for inverted F never refuses; the other may lose only the few trials
    // the noise inverted (none with this seed: 30 of 30 ran).
    if (m->defined_for_inverted()) EXPECT_EQ(ran, kTrials);
    else EXPECT_GE(ran, kTrials - 3);
  }
}

TEST(Elements, RestTransformIsRestShapeChange) {
  // det(A) V Psi(F A^-1) with x = A X must be the rest energy 0 (the tet sits in its new rest shape).
  auto m = test::material("stable-neo-hookean");
  Mat34 X;
  X << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  Mat3 A;
  A << 1.2, 0.1, 0, 0.1, 0.9, 0.05, 0, 0.05, 1.1;
  const TetShape s = p1_shape_transformed(p1_shape(X), A);
  ElementEval ev;
  ASSERT_TRUE(p1_element_eval(*m, s, A * X, kAll, false, ev));
  EXPECT_NEAR(ev.energy, 0.0, 1e-14);
  EXPECT_LT(ev.gradient.norm(), 1e-13);
  EXPECT_NEAR(s.volume, p1_shape(X).volume * A.determinant(), 1e-15);
}

// The opt-in inversion barrier (materials/inversion_barrier.cpp): FD-checked below its threshold
// (the log part and, below J0 / 100, its quadratic continuation, inverted F included), the
// wrapped material unchanged above it, and a barrier energy that keeps growing as det F falls
// through 0.
TEST(Materials, InversionBarrierMatchesFiniteDifferencesAndGrowsAsTetsFlatten) {
  const double J0 = 0.2;
  auto plain = test::material("stable-neo-hookean", 15.0, 0.45);
  auto barred = with_inversion_barrier(plain, {J0, 1.0});
  EXPECT_EQ(with_inversion_barrier(plain, {0.0, 1.0}), plain);  // J0 = 0: off, the same object
  EXPECT_TRUE(barred->defined_for_inverted());
  std::mt19937 rng(11);
  int below = 0, floor = 0, above = 0;
  for (int i = 0; i < 400; ++i) {
    const Mat3 F = random_F(rng, 0.03, 1.3, i % 4 == 3);
    const double J = F.determinant();
    const double d = std::abs(J - J0 / 100.0);  // FD across the switch to the quadratic is C2 only
    if (J < J0 * 0.98 && d > 1e-4) {
      ++(J < J0 / 100.0 ? floor : below);
      check_material(*barred, F);
      EXPECT_GT(barred->energy(F), plain->energy(F));
    } else if (J > J0) {
      ++above;
      MaterialEval a, b;
      ASSERT_TRUE(barred->evaluate(F, kAll, a));
      ASSERT_TRUE(plain->evaluate(F, kAll, b));
      EXPECT_EQ(a.psi, b.psi);
      EXPECT_EQ((a.P - b.P).norm(), 0.0);
      EXPECT_EQ((a.dPdF - b.dPdF).norm(), 0.0);
    }
  }
  EXPECT_GT(below, 20);
  EXPECT_GT(floor, 20);
  EXPECT_GT(above, 20);
  // C1 at J0: the stress just below the threshold is the wrapped material's to O((J - J0)^2).
  const Mat3 at = std::cbrt(J0 * (1.0 - 1e-6)) * Mat3::Identity();
  EXPECT_LT((barred->stress(at) - plain->stress(at)).norm(), 1e-9);
  // Along F = cbrt(J) I the barrier's energy grows as J falls, through 0 and beyond.
  double last = 0.0;
  for (double J : {1e-1, 1e-2, 1e-3, 1e-6, -1e-2, -0.5}) {
    const Mat3 F = std::cbrt(J) * Mat3::Identity();
    const double e = barred->energy(F) - plain->energy(F);
    EXPECT_GT(e, last) << J;
    last = e;
  }
  // At J = -0.5 the quadratic continuation's curvature ~ 10^4 c dominates: 1/2 b'' 0.502^2.
  EXPECT_GT(last, 1000.0 * barred->lame().mu);
}
