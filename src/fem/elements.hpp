#pragma once
// Element kernels: P1 (linear, 4-node) tetrahedra, the only element type.
//
// P1 tet with reference nodes X0..X3 and current nodes x0..x3:
//   Dm = [X1-X0, X2-X0, X3-X0],  Ds = [x1-x0, x2-x0, x3-x0],  F = Ds Dm^-1,  V = det(Dm)/6
//   F = sum_a x_a g_a^T with g_a = row (a-1) of Dm^-1 for a = 1..3 and g_0 = -(g_1 + g_2 + g_3)
// Element energy  W = V Psi(F)
// gradient        dW/dx_a        = V P g_a                                  (3-vector per node)
// Hessian         d2W/dx_ai dx_bk = V sum_jl dP_ij/dF_kl g_aj g_bl           (12 x 12)
// Element DOFs are node-major: [x0 y0 z0 x1 y1 z1 ...], matching block size 3.
//
// Rest-shape change (growth, shape targeting): with a per-tet SPD A, the energy is
// det(A) V Psi(F A^-1); that is the same kernel with Dm^-1 -> Dm^-1 A^-1 and V -> V det A.
#include <Eigen/Core>

#include "fem/material.hpp"

namespace softdeca::fem {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;
using Mat34 = Eigen::Matrix<double, 3, 4>;  ///< node positions as columns

/// Reference data of one P1 tet.
struct TetShape {
  Mat3 Dm_inv;          ///< Dm^-1 (1/mm)
  double volume = 0.0;  ///< signed reference volume V (mm^3); > 0 for a valid tet
};

/// Reference data from the rest positions X (columns X0..X3).
TetShape p1_shape(const Mat34& X);

/// The same shape with a rest-shape change A (3x3, det A > 0): Dm^-1 A^-1, V det A.
TetShape p1_shape_transformed(const TetShape& shape, const Mat3& A);

/// F = Ds Dm^-1 from current positions x (columns x0..x3).
Mat3 p1_deformation_gradient(const TetShape& shape, const Mat34& x);

/// Result of one element evaluation.
struct ElementEval {
  double energy = 0.0;  ///< V Psi(F) (N mm)
  double det_F = 1.0;
  Vec12 gradient;       ///< dW/dx, node-major
  Mat12 hessian;        ///< d2W/dx2, node-major (symmetric)
};

/// Evaluates energy / gradient / Hessian of one P1 tet (EvalNeeds bits: kEnergy, kStress ->
/// gradient, kTangent -> Hessian). With `project` the 9x9 material tangent is clamped to PSD
/// first, which makes the 12x12 Hessian V B^T T B PSD as well. Returns false if F is outside
/// the material's domain (energy = +inf).
bool p1_element_eval(const Material& material, const TetShape& shape, const Mat34& x, int needs,
                     bool project, ElementEval& out);

/// 9x12 matrix B = dvec(F)/dx (column-major vec(F), node-major x); for tests and reference.
Eigen::Matrix<double, 9, 12> p1_dF_dx(const TetShape& shape);

}  // namespace softdeca::fem
