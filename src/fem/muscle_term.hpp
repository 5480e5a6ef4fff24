#pragma once
// The actuated energy density of shape targeting, written out as its own kernel: the activation
// A (symmetric positive definite, from activation.hpp) changes a tet's rest shape, the
// multiplicative split
//
//     Psi_act(F; A) = det(A) * Psi(F A^-1)
//
// so an actuated tet is at rest (zero stress) exactly when F = R A for a rotation R. With
// G = F A^-1 and vec() column-major (vec(F)[i + 3 j] = F(i, j)):
//     vec(G)        = M vec(F),                  M = A^-T (x) I3   (Kronecker product)
//     dPsi_act/dF   = det(A) P(G) A^-T           (first Piola-Kirchhoff stress of the split)
//     d2Psi_act/dF2 = det(A) M^T dP/dG(G) M
// Equivalently the tet is a passive tet with rest edge matrix A Dm and volume det(A) V. The
// assembler uses that form (ElasticModel::rest_transform, p1_shape_transformed in elements.hpp);
// this kernel states the split explicitly (tests/fem/test_muscle_term.cpp checks it against a
// passive tet with rest edges A Dm and volume det(A) V).
//
// Which tets get which A and Psi (effects/muscles.cpp, effects/elasticity.cpp): every tet is
// targeted. Muscle-layer tets get A_e(w) = exp(sum_i w_i log S_ie) with the muscle material at
// Young's modulus k_m E (muscle strength; both Lame parameters scale by k_m, nu unchanged); fat
// tets get A_e(w)^f = exp(f sum_i w_i log S_ie), f = materials.fat_targeting in [0, 1], with
// their own passive fat material. k_m sets how hard the muscle layer pulls against the fat; A
// alone sets the target shape.
#include <Eigen/Core>
#include <functional>

#include "fem/elements.hpp"
#include "fem/material.hpp"

namespace softdeca::fem {

using Mat43 = Eigen::Matrix<double, 4, 3, Eigen::RowMajor>;

/// An energy density and its derivatives at one deformation gradient.
///   psi   energy per unit rest volume
///   P     dpsi/dF (3 by 3)                 (order >= 1)
///   dPdF  d vec(P) / d vec(F) (9 by 9)      (order >= 2), column-major vec
struct DensityDerivs {
  double psi = 0.0;
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  Mat9 dPdF = Mat9::Zero();
};

/// A passive hyperelastic density: fills `out` up to derivative `order` (0, 1 or 2) at `F`.
using PassiveDensity = std::function<void(const Eigen::Matrix3d& F, int order, DensityDerivs& out)>;

/// A registered material as a PassiveDensity (the material must outlive the function).
PassiveDensity passive_density(const Material& material);

/// The activation of one tet: A, its inverse and determinant (kept together: computed once).
struct Activation {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d A_inv = Eigen::Matrix3d::Identity();
  double det_A = 1.0;
  static Activation from(const Eigen::Matrix3d& A);
};

/// Psi_act and derivatives at F (formulas above).
void actuated_density(const PassiveDensity& passive, const Eigen::Matrix3d& F,
                      const Activation& act, int order, DensityDerivs& out);

/// Element kernel of one P1 tet with an actuated density.
///   x       4 by 3  current node positions
///   Dm_inv  3 by 3  inverse rest edge matrix [X1-X0, X2-X0, X3-X0]^-1
///   volume  rest volume
///   F = [x1-x0, x2-x0, x3-x0] Dm_inv;  E = V Psi_act(F);  g = V D^T vec(P);  H = V D^T dPdF D
///   with D = d vec(F) / d x (9 by 12, dofs ordered 3 a + i for node a, axis i).
/// Returns E; fills grad (order >= 1) and hess (order >= 2) when non-null.
double actuated_element(const PassiveDensity& passive, const Mat43& x, const Eigen::Matrix3d& Dm_inv,
                        double volume, const Activation& act, int order, Vec12* grad, Mat12* hess);

/// d vec(F) / d x for a P1 tet (9 by 12), from Dm_inv.
Eigen::Matrix<double, 9, 12> deformation_gradient_jacobian(const Eigen::Matrix3d& Dm_inv);

}  // namespace softdeca::fem
