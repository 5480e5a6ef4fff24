#pragma once
// Principal component analysis of a few long rows (n rows of d = 3V columns, n << d) through the
// n by n Gram matrix. Torch-free.
#include <Eigen/Core>

namespace softdeca::train {

/// mean, basis and variances of the leading components.
///   mean       d
///   basis      k by d, orthonormal rows (principal directions)
///   variances  k eigenvalues of the covariance (divided by n), descending
struct Pca {
  Eigen::VectorXd mean;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> basis;
  Eigen::VectorXd variances;
  double total_variance = 0;  ///< trace of the covariance (all components)
  double explained() const { return total_variance > 0 ? variances.sum() / total_variance : 1.0; }
};

/// PCA of the rows of X (n by d). With Xc = X - 1 mean^T and the Gram matrix G = Xc Xc^T
/// (n by n) = U Lambda U^T, the principal directions are b_k = Xc^T u_k / sqrt(lambda_k) and the
/// covariance eigenvalues lambda_k / n. Keeps the smallest k whose variances reach
/// `variance_fraction` of the total, at most `max_components`, and never components with
/// lambda_k <= 1e-10 lambda_max (numerical null space). max_components = 0 gives k = 0.
Pca pca_gram(const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& X,
             int max_components, double variance_fraction);

/// What restrict_to_support kept.
///   mean            d (= 3V) column means of X before centring
///   vertices        number of vertices in the support
///   energy_dropped  share of the centred energy sum |X - 1 mean^T|^2 outside the support
struct CorrectionSupport {
  Eigen::VectorXd mean;
  long vertices = 0;
  double energy_dropped = 0;
};

/// Centres X (n by 3V, vertex-major xyz columns) in place and sets to exactly zero the columns of
/// every vertex outside its support: the fewest vertices, by descending energy
/// e_v = sum_rows |x_v - mean_v|^2, whose energies reach `energy_share` of the total (1: every
/// vertex). A PCA of the result has basis vectors that are exactly zero off the support, which is
/// what lets the inference library evaluate U c over the support only. The mean is returned, not
/// restricted.
CorrectionSupport restrict_to_support(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& X,
                                      double energy_share);

/// What drop_small_rows removed.
///   rows_kept       (vector, vertex) rows left non-zero
///   rows_total      K * V
///   energy_dropped  share of the components' variance sum_k lambda_k in the dropped rows
struct RowDrop {
  long long rows_kept = 0, rows_total = 0;
  double energy_dropped = 0;
};

/// Makes each principal direction local: with e_kv = lambda_k |b_kv|^2 the variance that row
/// (k, v) (vertex v's xyz in direction k) carries (sum_v |b_kv|^2 = 1, so sum e = sum lambda),
/// sets to exactly zero the rows of smallest e whose sum stays within `energy_share` of
/// sum_k lambda_k (0: nothing dropped). The basis is then no longer orthonormal: coefficients
/// are least-squares projections on it (trainer). Rows are compared across directions, so a
/// small component loses most of its far-away rows and a large one few.
RowDrop drop_small_rows(Pca& pca, double energy_share);

}  // namespace softdeca::train
