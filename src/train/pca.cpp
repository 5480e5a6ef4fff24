// PCA through the Gram matrix (see pca.hpp for the math).
#include "train/pca.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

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

CorrectionSupport restrict_to_support(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& X,
                                      double energy_share) {
  CorrectionSupport out;
  out.mean = X.colwise().mean().transpose();
  X.rowwise() -= out.mean.transpose();
  const Eigen::Index V = X.cols() / 3;
  Eigen::VectorXd energy(V);
  for (Eigen::Index v = 0; v < V; ++v) energy(v) = X.middleCols(3 * v, 3).squaredNorm();
  const double total = energy.sum();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(V));
  std::iota(order.begin(), order.end(), Eigen::Index(0));
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return energy(a) > energy(b); });
  double kept = 0;
  std::size_t n = 0;
  if (energy_share >= 1.0 || !(total > 0)) {
    n = order.size();
    kept = total;
  } else {
    while (n < order.size() && kept < energy_share * total) kept += energy(order[n++]);
  }
  for (std::size_t i = n; i < order.size(); ++i) X.middleCols(3 * order[i], 3).setZero();
  out.vertices = static_cast<long>(n);
  out.energy_dropped = total > 0 ? std::max(0.0, 1.0 - kept / total) : 0.0;
  return out;
}

RowDrop drop_small_rows(Pca& pca, double energy_share) {
  RowDrop out;
  const Eigen::Index K = pca.basis.rows(), V = pca.basis.cols() / 3;
  out.rows_total = static_cast<long long>(K) * V;
  // e_kv over the rows that are non-zero (rows zeroed by restrict_to_support stay zero and
  // count as dropped already).
  std::vector<std::pair<double, Eigen::Index>> rows;  // (e_kv, k * V + v)
  for (Eigen::Index k = 0; k < K; ++k)
    for (Eigen::Index v = 0; v < V; ++v) {
      const double e = pca.variances(k) * pca.basis.block(k, 3 * v, 1, 3).squaredNorm();
      if (e > 0) rows.emplace_back(e, k * V + v);
    }
  const double total = pca.variances.sum();
  std::sort(rows.begin(), rows.end());
  double dropped = 0;
  std::size_t n = 0;
  if (energy_share > 0 && total > 0)
    while (n < rows.size() && dropped + rows[n].first <= energy_share * total) dropped += rows[n++].first;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index k = rows[i].second / V, v = rows[i].second % V;
    pca.basis.block(k, 3 * v, 1, 3).setZero();
  }
  out.rows_kept = static_cast<long long>(rows.size() - n);
  out.energy_dropped = total > 0 ? dropped / total : 0.0;
  return out;
}

}  // namespace softdeca::train
