// Stable neo-Hookean (Smith, de Goes, Kim: "Stable Neo-Hookean Flesh Simulation", ACM TOG 2018,
// eq. 14 with the Lame remapping of its section 3.4):
//
//   Psi(F) = mu/2 (I_C - 3) + lambda/2 (J - alpha)^2 - mu/2 log(I_C + 1) - Psi(I)
//   I_C = tr(F^T F),  J = det F,  alpha = 1 + 3 mu / (4 lambda)   (so that P(I) = 0)
//   mu = 4/3 mu_E,  lambda = lambda_E + 5/6 mu_E                   (matches linear elasticity at rest)
//
// with (mu_E, lambda_E) the classic Lame parameters of (E, nu). Finite for every F (I_C + 1 >= 1),
// inverted ones included. We subtract the constant Psi(I) so the rest state has zero energy.
//
//   P     = mu (1 - 1/(I_C + 1)) F + lambda (J - alpha) cof F
//   dP/dF = mu (1 - 1/(I_C + 1)) Id + 2 mu/(I_C + 1)^2 vec F vec F^T
//           + lambda vec(cof F) vec(cof F)^T + lambda (J - alpha) d^2J/dF^2
#include <cmath>

#include "fem/materials/registry.hpp"

namespace softdeca::fem {
namespace {

class StableNeoHookean final : public Material {
 public:
  StableNeoHookean(const Lame& classic, double density)
      : mu_(4.0 / 3.0 * classic.mu),
        lambda_(classic.lambda + 5.0 / 6.0 * classic.mu),
        alpha_(1.0 + 0.75 * mu_ / lambda_),
        psi_rest_(0.5 * lambda_ * (1.0 - alpha_) * (1.0 - alpha_) - 0.5 * mu_ * std::log(4.0)),
        density_(density) {}

  const std::string& name() const override {
    static const std::string n = "stable-neo-hookean";
    return n;
  }
  bool defined_for_inverted() const override { return true; }
  Lame lame() const override { return {mu_, lambda_}; }
  double density() const override { return density_; }

  bool evaluate(const Mat3& F, int needs, MaterialEval& out) const override {
    const double Ic = F.squaredNorm();
    const double J = F.determinant();
    const double Jm = J - alpha_;
    if (needs & kEnergy)
      out.psi = 0.5 * mu_ * (Ic - 3.0) + 0.5 * lambda_ * Jm * Jm - 0.5 * mu_ * std::log(Ic + 1.0) - psi_rest_;
    if (!(needs & (kStress | kTangent))) return true;
    const Mat3 cof = cofactor(F);
    const double a = mu_ * (1.0 - 1.0 / (Ic + 1.0));
    if (needs & kStress) out.P = a * F + lambda_ * Jm * cof;
    if (needs & kTangent) {
      const Vec9 f = vec(F), g = vec(cof);
      out.dPdF = (lambda_ * Jm) * det_hessian(F);
      out.dPdF.diagonal().array() += a;
      out.dPdF.noalias() += (2.0 * mu_ / ((Ic + 1.0) * (Ic + 1.0))) * f * f.transpose();
      out.dPdF.noalias() += lambda_ * g * g.transpose();
    }
    return true;
  }

 private:
  double mu_, lambda_, alpha_, psi_rest_, density_;
};

}  // namespace

MaterialPtr make_stable_neo_hookean(const Lame& classic, double density) {
  return std::make_shared<StableNeoHookean>(classic, density);
}

}  // namespace softdeca::fem
