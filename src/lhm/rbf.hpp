#pragma once
// Triharmonic radial basis function space warp (Botsch & Kobbelt 2005, "Real-time shape editing
// using radial basis functions"): a smooth map R^3 -> R^3 that takes given centres exactly to
// given targets and reproduces affine maps exactly.
#include <Eigen/Core>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca::lhm {

/// f(x) = x + sum_j w_j phi(|x - c_j|) + A x + b,   phi(r) = r^3,
/// with  f(c_i) = t_i  and the side conditions  sum_j w_j = 0,  sum_j w_j c_j^T = 0  (which make
/// the interpolant unique and its polynomial part exactly affine). The displacement t - c is
/// interpolated, so identical centres and targets give exactly the identity map.
class RbfWarp {
 public:
  RbfWarp() = default;
  /// Fit from centres C (#C by 3) to targets T (#C by 3), #C >= 4 and not coplanar.
  /// Coordinates are centred and scaled to unit size for the solve (conditioning).
  RbfWarp(const RowMatX3d& centres, const RowMatX3d& targets);

  /// Warped points  P  #P by 3  ->  f(P)  #P by 3.
  RowMatX3d apply(const RowMatX3d& points) const;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const;
  /// Jacobian df/dx at p (3 by 3): I + A + sum_j w_j 3 |x - c_j| (x - c_j)^T  (in mm/mm).
  Eigen::Matrix3d jacobian(const Eigen::Vector3d& p) const;

  int num_centres() const { return static_cast<int>(centres_.rows()); }
  /// Max |f(c_i) - t_i| over the centres (mm), measured after the fit.
  double centre_residual() const { return centre_residual_; }

 private:
  RowMatX3d centres_;   // normalised: (c - shift) / scale
  RowMatX3d weights_;   // #C by 3 (mm per unit^3)
  Eigen::Matrix<double, 4, 3> poly_ = Eigen::Matrix<double, 4, 3>::Zero();  // rows: x, y, z, 1
  Eigen::RowVector3d shift_ = Eigen::RowVector3d::Zero();
  double scale_ = 1.0;
  double centre_residual_ = 0.0;
};

/// Deterministic farthest-point subsample of `count` row indices of V (#V by 3), starting from
/// the given seed indices (kept first, in order). Returns all rows if count >= #V.
std::vector<int> farthest_point_sample(const RowMatX3d& V, int count, const std::vector<int>& seeds = {});

}  // namespace softdeca::lhm
