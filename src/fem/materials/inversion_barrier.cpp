// Inversion barrier (opt-in, -softdeca_inversion_barrier J0 > 0): every material made by
// make_material gets the term
//
//   b(J) = -c (J - J0)^2 log(J / J0)    for J1 <= J < J0,   0 for J >= J0,
//          its second-order Taylor polynomial at J1 for J < J1 (J1 = J0 / 100)
//   c = k mu                              (mu: the material's own shear modulus, k =
//                                          -softdeca_inversion_barrier_stiffness, default 100)
//
// added to its energy density (J = det F of the material's argument, i.e. of F A^-1 in an
// actuated tet: det A > 0, so the sign is det F's). b, b' and b'' vanish at J0 (C2 there), so
// states with every J >= J0 are unchanged. Why: the stable neo-Hookean energy of an inverted tet
// is finite, and a soft layer squeezed between a prescribed wrap and a much stiffer shell
// (fat_1000x_stiffer) has its minimum with inverted tets (docs/stability.md). Below J1 the
// barrier is finite, with a restoring slope of about c J0^2 / J1 = 100 c J0 and curvature
// c (J0 / J1)^2 = 10^4 c, not infinite: a load step moves the prescribed skull wrap before the free nodes
// follow, and an infinite barrier made every such step that crosses a flat tet a domain error
// (the imported rig at L5-K1 with a pure log barrier: the continuation failed at s = 0.71 after
// 9 cutbacks).
//
//   P     = b'(J) cof F
//   dP/dF = b''(J) vec(cof F) vec(cof F)^T + b'(J) d^2J/dF^2
//   b'(J)  = -c (2 (J - J0) log(J/J0) + (J - J0)^2 / J)                          (< 0 below J0)
//   b''(J) = -c (2 log(J/J0) + 4 (J - J0) / J - (J - J0)^2 / J^2)                (> 0 below J0)
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "fem/materials/registry.hpp"
#include "fem/petsc_util.hpp"

namespace softdeca::fem {
namespace {

class WithInversionBarrier final : public Material {
 public:
  WithInversionBarrier(MaterialPtr inner, const InversionBarrier& b)
      : inner_(std::move(inner)),
        name_(inner_->name()),
        J0_(b.threshold),
        J1_(kFloor * b.threshold),
        c_(b.stiffness * inner_->lame().mu) {}

  const std::string& name() const override { return name_; }
  const MaterialPtr& inner() const { return inner_; }
  bool defined_for_inverted() const override { return inner_->defined_for_inverted(); }
  Lame lame() const override { return inner_->lame(); }
  double density() const override { return inner_->density(); }

  bool evaluate(const Mat3& F, int needs, MaterialEval& out) const override {
    if (!inner_->evaluate(F, needs, out)) return false;
    const double J = F.determinant();
    if (!(J < J0_)) return true;
    // b and its J-derivatives; below J1 = kFloor J0 their second-order Taylor polynomial at J1.
    const double Jb = std::max(J, J1_), d = Jb - J0_, lr = std::log(Jb / J0_);
    double b = -c_ * d * d * lr, b1 = -c_ * (2.0 * d * lr + d * d / Jb);
    const double b2 = -c_ * (2.0 * lr + 4.0 * d / Jb - d * d / (Jb * Jb));
    if (J < J1_) {
      const double t = J - J1_;
      b += b1 * t + 0.5 * b2 * t * t;
      b1 += b2 * t;
    }
    if (needs & kEnergy) out.psi += b;
    if (!(needs & (kStress | kTangent))) return true;
    const Mat3 cof = cofactor(F);
    if (needs & kStress) out.P += b1 * cof;
    if (needs & kTangent) {
      const Vec9 g = vec(cof);
      out.dPdF.noalias() += b2 * g * g.transpose();
      out.dPdF += b1 * det_hessian(F);
    }
    return true;
  }

 private:
  MaterialPtr inner_;
  std::string name_;
  static constexpr double kFloor = 0.01;  ///< J1 / J0: where the log turns into its quadratic
  double J0_, J1_, c_;
};

double real_option(const char* name, double fallback, bool* set_out) {
  PetscReal v = fallback;
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsGetReal(nullptr, nullptr, name, &v, &set));
  if (set_out) *set_out = set;
  return static_cast<double>(v);
}

}  // namespace

InversionBarrier inversion_barrier_from_options() {
  InversionBarrier b;
  PetscBool initialized = PETSC_FALSE;
  SOFTDECA_PETSC(PetscInitialized(&initialized));
  if (!initialized) return b;
  b.threshold = real_option("-softdeca_inversion_barrier", 0.0, nullptr);
  b.stiffness = real_option("-softdeca_inversion_barrier_stiffness", b.stiffness, nullptr);
  if (!(b.threshold >= 0.0 && b.threshold < 1.0))
    throw InputError("options", "-softdeca_inversion_barrier",
                     "expected 0 <= J0 < 1 (0: off), got " + std::to_string(b.threshold));
  if (!(b.stiffness > 0.0) || !std::isfinite(b.stiffness))
    throw InputError("options", "-softdeca_inversion_barrier_stiffness",
                     "expected a finite k > 0, got " + std::to_string(b.stiffness));
  return b;
}

MaterialPtr with_inversion_barrier(MaterialPtr inner, const InversionBarrier& b) {
  if (!(b.threshold > 0.0)) return inner;
  return std::make_shared<WithInversionBarrier>(std::move(inner), b);
}

MaterialPtr without_inversion_barrier(const MaterialPtr& m) {
  const auto* barred = dynamic_cast<const WithInversionBarrier*>(m.get());
  return barred ? barred->inner() : m;
}

}  // namespace softdeca::fem
