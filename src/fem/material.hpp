#pragma once
// Hyperelastic materials: strain energy density Psi(F) per unit reference volume, its first
// Piola-Kirchhoff stress P = dPsi/dF and the tangent dP/dF.
//
// Conventions: F is 3x3; vec(F) is column-major (vec(F)[i + 3j] = F(i,j)); the tangent is the
// 9x9 matrix T with T[i+3j, k+3l] = d^2 Psi / dF_ij dF_kl (symmetric). Units: MPa for Psi and P.
//
// Adding a material = one file in src/fem/materials/ defining a value type (Lame parameters +
// kernels) and a factory, plus one line in the list in materials/registry.cpp.
#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "fem/sample_api.hpp"

namespace softdeca::fem {

using Mat3 = Eigen::Matrix3d;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

/// Lame parameters (MPa).
struct Lame {
  double mu = 0.0;
  double lambda = 0.0;
};

/// Classic Lame parameters from Young's modulus E (MPa) and Poisson's ratio nu:
/// mu = E / (2 (1 + nu)), lambda = E nu / ((1 + nu)(1 - 2 nu)).
Lame lame_from_young_poisson(double youngs_mpa, double poisson);

/// What one evaluation computes. Kernels fill only what is asked for.
struct MaterialEval {
  double psi = 0.0;  ///< energy density (MPa); +inf / NaN outside the material's domain
  Mat3 P;            ///< dPsi/dF
  Mat9 dPdF;         ///< d^2 Psi / dvec(F)^2
};
enum EvalNeeds : int { kEnergy = 1, kStress = 2, kTangent = 4, kAll = 7 };

/// A hyperelastic material with fixed parameters. Implementations are immutable and thread safe.
class Material {
 public:
  virtual ~Material() = default;
  /// Registered name (e.g. "stable-neo-hookean").
  virtual const std::string& name() const = 0;
  /// Evaluates Psi / P / dP/dF at F, as `needs` (EvalNeeds bits) asks. Returns false (and
  /// psi = +inf) when F is outside the domain of the energy (e.g. det F <= 0 for neo-hookean).
  virtual bool evaluate(const Mat3& F, int needs, MaterialEval& out) const = 0;
  /// True if Psi is finite for every F (also inverted ones).
  virtual bool defined_for_inverted() const = 0;
  /// Lame parameters the energy is written in (after any reparametrisation).
  virtual Lame lame() const = 0;
  /// Mass density (tonne/mm^3).
  virtual double density() const = 0;

  double energy(const Mat3& F) const;
  Mat3 stress(const Mat3& F) const;
  Mat9 tangent(const Mat3& F) const;
};

using MaterialPtr = std::shared_ptr<const Material>;

/// Validates user parameters (E > 0 kPa, -1 < nu < 0.5, density > 0 kg/m^3, all finite, model
/// registered). Throws InputError(source, field_prefix + ".youngs_kpa", "... (expected ...)").
void validate_material_params(const MaterialParams& params, const std::string& source,
                              const std::string& field_prefix = "material");

/// Builds the registered material `params.model` (validated first, see above) with E converted
/// to MPa and density to tonne/mm^3. `source` and `field_prefix` name the input for errors.
MaterialPtr make_material(const MaterialParams& params, const std::string& source = "",
                          const std::string& field_prefix = "material");

/// Names of all registered materials, in registry order.
std::vector<std::string> material_names();

// ---- building blocks shared by the material kernels (materials/invariants.cpp) ----

/// Cofactor matrix cof F = det(F) F^-T = [f1 x f2, f2 x f0, f0 x f1] (columns f_i of F).
Mat3 cofactor(const Mat3& F);
/// Hessian of J = det F w.r.t. vec(F): blocks [[0, -[f2]x, [f1]x], [[f2]x, 0, -[f0]x],
/// [-[f1]x, [f0]x, 0]], [a]x the cross-product matrix.
Mat9 det_hessian(const Mat3& F);
/// Column-major vec of a 3x3 matrix.
inline Vec9 vec(const Mat3& M) { return Eigen::Map<const Vec9>(M.data()); }

/// Replaces a symmetric matrix by its nearest positive semi-definite one (eigenvalues clamped at 0).
void project_psd(Mat9& H);

}  // namespace softdeca::fem
