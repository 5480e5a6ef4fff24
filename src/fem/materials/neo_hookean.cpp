// Classic compressible neo-Hookean (e.g. Bonet & Wood; the form most FEM codes ship):
//
//   Psi(F) = mu/2 (I_C - 3) - mu ln J + lambda/2 (ln J)^2,   J = det F > 0
//
// with the classic Lame parameters of (E, nu). Not defined for J <= 0: evaluate() returns false
// and psi = +inf there (the solver turns that into a PETSc domain error and cuts the step).
//
//   P     = mu F + g(J) cof F,            g(J)  = (lambda ln J - mu) / J   (cof F = J F^-T)
//   dP/dF = mu Id + g'(J) vec(cof F) vec(cof F)^T + g(J) d^2J/dF^2,
//           g'(J) = (lambda + mu - lambda ln J) / J^2
#include <cmath>
#include <limits>

#include "fem/materials/registry.hpp"

namespace softdeca::fem {
namespace {

class NeoHookean final : public Material {
 public:
  NeoHookean(const Lame& classic, double density) : mu_(classic.mu), lambda_(classic.lambda), density_(density) {}

  const std::string& name() const override {
    static const std::string n = "neo-hookean";
    return n;
  }
  bool defined_for_inverted() const override { return false; }
  Lame lame() const override { return {mu_, lambda_}; }
  double density() const override { return density_; }

  bool evaluate(const Mat3& F, int needs, MaterialEval& out) const override {
    const double J = F.determinant();
    if (!(J > 0.0)) {
      const double inf = std::numeric_limits<double>::infinity();
      out.psi = inf;
      if (needs & kStress) out.P.setConstant(std::numeric_limits<double>::quiet_NaN());
      if (needs & kTangent) out.dPdF.setConstant(std::numeric_limits<double>::quiet_NaN());
      return false;
    }
    const double lnJ = std::log(J);
    if (needs & kEnergy) out.psi = 0.5 * mu_ * (F.squaredNorm() - 3.0) - mu_ * lnJ + 0.5 * lambda_ * lnJ * lnJ;
    if (!(needs & (kStress | kTangent))) return true;
    const Mat3 cof = cofactor(F);
    const double g = (lambda_ * lnJ - mu_) / J;
    if (needs & kStress) out.P = mu_ * F + g * cof;
    if (needs & kTangent) {
      const Vec9 c = vec(cof);
      out.dPdF = g * det_hessian(F);
      out.dPdF.diagonal().array() += mu_;
      out.dPdF.noalias() += ((lambda_ + mu_ - lambda_ * lnJ) / (J * J)) * c * c.transpose();
    }
    return true;
  }

 private:
  double mu_, lambda_, density_;
};

}  // namespace

MaterialPtr make_neo_hookean(const Lame& classic, double density) {
  return std::make_shared<NeoHookean>(classic, density);
}

}  // namespace softdeca::fem
