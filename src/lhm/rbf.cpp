// Triharmonic RBF warp: dense saddle-point solve by the null-space method.
#include "lhm/rbf.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softdeca::lhm {

namespace {

using MatXd = Eigen::MatrixXd;

/// Kernel matrix  K_ij = |y_i - y_j|^3   (#C by #C, symmetric, zero diagonal).
MatXd kernel_matrix(const RowMatX3d& Y) {
  const Eigen::Index n = Y.rows();
  MatXd K(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    K(j, j) = 0.0;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double r = (Y.row(i) - Y.row(j)).norm();
      K(i, j) = K(j, i) = r * r * r;
    }
  }
  return K;
}

/// Solver for the saddle-point system
///     [ K   P ] [W]   [r1]        K  #C by #C kernel, P = [Y 1]  #C by 4
///     [ P^T 0 ] [a] = [r2]
/// by the null-space method: P = Q [R; 0] (Householder QR), W = Q [u; z] with R^T u = r2,
///   (Q2^T K Q2) z = Q2^T r1 - Q2^T K Q1 u      (Q2^T K Q2 is positive definite because r^3 is
///                                               conditionally positive definite of order 2),
///   R a = Q1^T (r1 - K W).
/// M = Q^T K Q is formed with the 4 Householder reflectors in O(#C^2).
struct SaddleSolver {
  Eigen::HouseholderQR<MatXd> qr;
  MatXd M;
  Eigen::LLT<MatXd> llt;
  Eigen::LDLT<MatXd> ldlt;
  bool use_ldlt = false;
  Eigen::Matrix4d R;

  SaddleSolver(const MatXd& K, const MatXd& P) : qr(P) {
    const Eigen::Index n = K.rows();
    R = qr.matrixQR().topRows(4).triangularView<Eigen::Upper>();
    if (R.diagonal().cwiseAbs().minCoeff() < 1e-10 * R.diagonal().cwiseAbs().maxCoeff())
      throw std::invalid_argument("RbfWarp: centres are coplanar (the linear polynomial is not determined)");
    M = K;
    M.applyOnTheLeft(qr.householderQ().adjoint());
    M.applyOnTheRight(qr.householderQ());
    const MatXd B = M.bottomRightCorner(n - 4, n - 4);
    llt.compute(B);
    if (llt.info() != Eigen::Success) {
      use_ldlt = true;
      ldlt.compute(B);
    }
  }

  void solve(const MatXd& r1, const MatXd& r2, MatXd& W, MatXd& a) const {
    const Eigen::Index n = M.rows();
    const MatXd u = R.transpose().triangularView<Eigen::Lower>().solve(r2);
    MatXd Qr1 = qr.householderQ().adjoint() * r1;
    const MatXd rhs = Qr1.bottomRows(n - 4) - M.bottomLeftCorner(n - 4, 4) * u;
    const MatXd z = use_ldlt ? MatXd(ldlt.solve(rhs)) : MatXd(llt.solve(rhs));
    MatXd uz(n, r1.cols());
    uz.topRows(4) = u;
    uz.bottomRows(n - 4) = z;
    W = qr.householderQ() * uz;
    const MatXd top = Qr1.topRows(4) - M.topLeftCorner(4, 4) * u - M.topRightCorner(4, n - 4) * z;
    a = R.triangularView<Eigen::Upper>().solve(top);
  }
};

}  // namespace

RbfWarp::RbfWarp(const RowMatX3d& centres, const RowMatX3d& targets) {
  const Eigen::Index n = centres.rows();
  if (n < 5 || targets.rows() != n)
    throw std::invalid_argument("RbfWarp: need at least 5 centres and as many targets");
  if (!centres.allFinite() || !targets.allFinite()) throw std::invalid_argument("RbfWarp: non-finite input");
  shift_ = centres.colwise().mean();
  scale_ = (centres.rowwise() - shift_).rowwise().norm().maxCoeff();
  if (!(scale_ > 0)) throw std::invalid_argument("RbfWarp: all centres coincide");
  centres_ = (centres.rowwise() - shift_) / scale_;

  const MatXd K = kernel_matrix(centres_);
  MatXd P(n, 4);
  P.leftCols(3) = centres_;
  P.col(3).setOnes();
  const SaddleSolver solver(K, P);

  const MatXd D = targets - centres;  // displacements (mm)
  MatXd W, a;
  solver.solve(D, MatXd::Zero(4, 3), W, a);
  // One step of iterative refinement on the full system (recovers digits lost to conditioning).
  for (int it = 0; it < 2; ++it) {
    const MatXd r1 = D - K * W - P * a;
    const MatXd r2 = -P.transpose() * W;
    MatXd dW, da;
    solver.solve(r1, r2, dW, da);
    W += dW;
    a += da;
  }
  weights_ = W;
  poly_ = a;
  centre_residual_ = (apply(centres) - targets).rowwise().norm().maxCoeff();
}

Eigen::Vector3d RbfWarp::apply(const Eigen::Vector3d& p) const {
  const Eigen::RowVector3d y = (p.transpose() - shift_) / scale_;
  Eigen::RowVector3d d = y * poly_.topRows(3) + poly_.row(3);
  for (Eigen::Index j = 0; j < centres_.rows(); ++j) {
    const double r = (y - centres_.row(j)).norm();
    d += (r * r * r) * weights_.row(j);
  }
  return p + d.transpose();
}

RowMatX3d RbfWarp::apply(const RowMatX3d& points) const {
  RowMatX3d out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) out.row(i) = apply(Eigen::Vector3d(points.row(i))).transpose();
  return out;
}

Eigen::Matrix3d RbfWarp::jacobian(const Eigen::Vector3d& p) const {
  const Eigen::RowVector3d y = (p.transpose() - shift_) / scale_;
  // dd/dy = A^T + sum_j 3 r_j w_j (y - c_j)^T  (rows: output component).
  Eigen::Matrix3d G = poly_.topRows(3).transpose();
  for (Eigen::Index j = 0; j < centres_.rows(); ++j) {
    const Eigen::RowVector3d dy = y - centres_.row(j);
    const double r = dy.norm();
    G.noalias() += (3.0 * r) * weights_.row(j).transpose() * dy;
  }
  return Eigen::Matrix3d::Identity() + G / scale_;
}

std::vector<int> farthest_point_sample(const RowMatX3d& V, int count, const std::vector<int>& seeds) {
  const int n = static_cast<int>(V.rows());
  std::vector<int> out;
  if (count >= n) {
    for (int i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  Eigen::VectorXd d = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  std::vector<char> taken(n, 0);
  auto take = [&](int i) {
    taken[i] = 1;
    out.push_back(i);
    for (int k = 0; k < n; ++k) d(k) = std::min(d(k), (V.row(k) - V.row(i)).squaredNorm());
  };
  for (int s : seeds)
    if (s >= 0 && s < n && !taken[s] && static_cast<int>(out.size()) < count) take(s);
  if (out.empty()) take(0);
  while (static_cast<int>(out.size()) < count) {
    Eigen::Index best;
    d.maxCoeff(&best);
    if (taken[best]) break;  // all remaining points coincide with taken ones
    take(static_cast<int>(best));
  }
  return out;
}

}  // namespace softdeca::lhm
