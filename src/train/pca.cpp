// PCA through the Gram matrix (see pca.hpp for the math).
#include "train/pca.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace softdeca::train {

Pca pca_gram(const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& X,
             int max_components, double variance_fraction) {
  Pca pca;
  const long n = X.rows();
  pca.mean = X.colwise().mean().transpose();
  const Eigen::MatrixXd Xc = X.rowwise() - pca.mean.transpose();
  const Eigen::MatrixXd G = Xc * Xc.transpose();  // n by n
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
  // Eigen returns ascending eigenvalues: walk from the top.
  const Eigen::VectorXd lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
  pca.total_variance = lambda.sum() / std::max<long>(n, 1);
  const double floor = 1e-10 * (lambda.size() ? lambda(0) : 0.0);
  int k = 0;
  double acc = 0;
  while (k < std::min<long>(max_components, n) && lambda(k) > floor &&
         (k == 0 || acc < variance_fraction * lambda.sum())) {
    acc += lambda(k);
    ++k;
  }
  pca.basis.resize(k, X.cols());
  pca.variances.resize(k);
  for (int j = 0; j < k; ++j) {
    const Eigen::VectorXd u = eig.eigenvectors().col(n - 1 - j);
    Eigen::VectorXd b = Xc.transpose() * u / std::sqrt(lambda(j));
    // Deterministic sign: the largest-magnitude entry positive.
    Eigen::Index at;
    b.cwiseAbs().maxCoeff(&at);
    if (b(at) < 0) b = -b;
    pca.basis.row(j) = b.normalized().transpose();
    pca.variances(j) = lambda(j) / n;
  }
  return pca;
}

}  // namespace softdeca::train
