#include "fem/muscle_term.hpp"

#include <Eigen/Dense>

namespace softdeca::fem {

Activation Activation::from(const Eigen::Matrix3d& A) {
  Activation a;
  a.A = A;
  a.A_inv = A.inverse();
  a.det_A = A.determinant();
  return a;
}

void actuated_density(const PassiveDensity& passive, const Eigen::Matrix3d& F,
                      const Activation& act, int order, DensityDerivs& out) {
  const Eigen::Matrix3d G = F * act.A_inv;
  DensityDerivs g;
  passive(G, order, g);
  out.psi = act.det_A * g.psi;
  if (order >= 1) out.P = act.det_A * g.P * act.A_inv.transpose();
  if (order >= 2) {
    // M = A^-T (x) I3: M(i + 3 j, k + 3 l) = A^-T(j, l) delta_ik = A^-1(l, j) delta_ik.
    Mat9 M = Mat9::Zero();
    for (int j = 0; j < 3; ++j)
      for (int l = 0; l < 3; ++l)
        for (int i = 0; i < 3; ++i) M(i + 3 * j, i + 3 * l) = act.A_inv(l, j);
    out.dPdF = act.det_A * (M.transpose() * g.dPdF * M);
  }
}

// F_ij = sum_a x_ai B_aj with B = [-1^T Dm_inv; Dm_inv] (4 by 3), so dF_ij/dx_ai = B_aj.
Eigen::Matrix<double, 9, 12> deformation_gradient_jacobian(const Eigen::Matrix3d& Dm_inv) {
  Eigen::Matrix<double, 4, 3> B;
  B.row(0) = -Dm_inv.colwise().sum();
  B.bottomRows<3>() = Dm_inv;
  Eigen::Matrix<double, 9, 12> D = Eigen::Matrix<double, 9, 12>::Zero();
  for (int a = 0; a < 4; ++a)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) D(i + 3 * j, 3 * a + i) = B(a, j);
  return D;
}

double actuated_element(const PassiveDensity& passive, const Mat43& x, const Eigen::Matrix3d& Dm_inv,
                        double volume, const Activation& act, int order, Vec12* grad, Mat12* hess) {
  Eigen::Matrix3d Ds;
  for (int a = 0; a < 3; ++a) Ds.col(a) = (x.row(a + 1) - x.row(0)).transpose();
  const Eigen::Matrix3d F = Ds * Dm_inv;
  DensityDerivs d;
  actuated_density(passive, F, act, order, d);
  if (order >= 1 && (grad || hess)) {
    const Eigen::Matrix<double, 9, 12> D = deformation_gradient_jacobian(Dm_inv);
    if (grad) {
      const Eigen::Map<const Eigen::Matrix<double, 9, 1>> vecP(d.P.data());  // Eigen is column-major
      *grad = volume * (D.transpose() * vecP);
    }
    if (hess && order >= 2) *hess = volume * (D.transpose() * d.dPdF * D);
  }
  return volume * d.psi;
}

}  // namespace softdeca::fem
