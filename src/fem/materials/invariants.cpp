// Building blocks of isotropic hyperelastic kernels: cofactor, Hessian of det F, PSD projection.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "fem/material.hpp"

namespace softdeca::fem {

Mat3 cofactor(const Mat3& F) {
  Mat3 C;
  C.col(0) = F.col(1).cross(F.col(2));
  C.col(1) = F.col(2).cross(F.col(0));
  C.col(2) = F.col(0).cross(F.col(1));
  return C;
}

namespace {
// Writes s * [a]x into the 3x3 block (r, c) of H ([a]x b = a x b).
inline void put_cross(Mat9& H, int r, int c, const Eigen::Vector3d& a, double s) {
  H(3 * r + 0, 3 * c + 1) = -s * a.z();
  H(3 * r + 0, 3 * c + 2) = s * a.y();
  H(3 * r + 1, 3 * c + 0) = s * a.z();
  H(3 * r + 1, 3 * c + 2) = -s * a.x();
  H(3 * r + 2, 3 * c + 0) = -s * a.y();
  H(3 * r + 2, 3 * c + 1) = s * a.x();
}
}  // namespace

Mat9 det_hessian(const Mat3& F) {
  Mat9 H = Mat9::Zero();
  // d(f1 x f2)/df1 = -[f2]x, d(f1 x f2)/df2 = [f1]x, and cyclically.
  put_cross(H, 0, 1, F.col(2), -1.0);
  put_cross(H, 0, 2, F.col(1), 1.0);
  put_cross(H, 1, 0, F.col(2), 1.0);
  put_cross(H, 1, 2, F.col(0), -1.0);
  put_cross(H, 2, 0, F.col(1), -1.0);
  put_cross(H, 2, 1, F.col(0), 1.0);
  return H;
}

void project_psd(Mat9& H) {
  if (Eigen::LLT<Mat9>(H).info() == Eigen::Success) return;  // already PD: cheap common case
  Eigen::SelfAdjointEigenSolver<Mat9> eig(H);
  const Vec9& lam = eig.eigenvalues();
  if (lam.minCoeff() >= 0.0) return;
  H = eig.eigenvectors() * lam.cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace softdeca::fem
