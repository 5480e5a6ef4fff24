#pragma once
// Point location in a tet mesh: a uniform grid of tet bounding boxes (each cell lists the tets
// whose box overlaps it, CSR layout). Internal to src/lhm (embedding, muscle labels).
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "core/mesh.hpp"

namespace softdeca::lhm {

using Bary = Eigen::Matrix<double, 1, 4>;

// Barycentric coordinates of p in tet (x0..x3): solve [x1-x0, x2-x0, x3-x0] l = p - x0,
// l0 = 1 - l1 - l2 - l3; then p = sum_i l_i x_i exactly up to rounding.
inline Bary barycentric(const TetMesh& mesh, int t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d x0 = mesh.V.row(mesh.T(t, 0));
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i) M.col(i) = mesh.V.row(mesh.T(t, i + 1)).transpose() - x0;
  const Eigen::Vector3d l = M.partialPivLu().solve(p - x0);
  Bary b;
  b << 1.0 - l.sum(), l.transpose();
  return b;
}

/// Uniform grid over the tets' bounding boxes.
class TetGrid {
 public:
  explicit TetGrid(const TetMesh& mesh) : mesh_(mesh) {
    const int nt = mesh.num_tets();
    std::vector<Eigen::AlignedBox3d> boxes(nt);
    double mean_extent = 0.0;
    for (int t = 0; t < nt; ++t) {
      for (int i = 0; i < 4; ++i) boxes[t].extend(mesh.V.row(mesh.T(t, i)).transpose());
      mean_extent += boxes[t].sizes().maxCoeff();
      box_.extend(boxes[t]);
    }
    mean_extent /= std::max(1, nt);
    // Cells about one tet box wide, at most ~4 cells per tet overall.
    const Eigen::Vector3d ext = box_.sizes().cwiseMax(1e-9);
    double h = std::max(mean_extent, 1e-9);
    while ((ext / h).array().ceil().prod() > 4.0 * std::max(1, nt) + 8) h *= 1.25;
    h_ = h;
    for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(ext[k] / h)));
    const long ncell = static_cast<long>(dims_[0]) * dims_[1] * dims_[2];
    start_.assign(ncell + 1, 0);
    auto for_cells = [&](const Eigen::AlignedBox3d& b, auto&& fn) {
      const Eigen::Vector3i lo = cell_of(b.min()), hi = cell_of(b.max());
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) fn(flat(x, y, z));
    };
    for (int t = 0; t < nt; ++t) for_cells(boxes[t], [&](long c) { ++start_[c + 1]; });
    for (long c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
    items_.resize(start_[ncell]);
    std::vector<long> fill(start_.begin(), start_.end() - 1);
    for (int t = 0; t < nt; ++t) for_cells(boxes[t], [&](long c) { items_[fill[c]++] = t; });
  }

  /// The tet of p's cell (cells clamp to the grid) with the largest smallest barycentric coordinate (the tet p is
  /// deepest in), if that coordinate is >= -tol; else nullopt.
  std::optional<std::pair<int, Bary>> locate(const Eigen::Vector3d& p, double tol) const {
    const Eigen::Vector3i c = cell_of(p);
    const long cell = flat(c[0], c[1], c[2]);
    int best = -1;
    Bary best_b;
    double best_min = -std::numeric_limits<double>::infinity();
    for (long i = start_[cell]; i < start_[cell + 1]; ++i) {
      const Bary b = barycentric(mesh_, items_[i], p);
      if (b.minCoeff() > best_min) {
        best_min = b.minCoeff();
        best = items_[i];
        best_b = b;
      }
    }
    if (best < 0 || best_min < -tol) return std::nullopt;
    return std::make_pair(best, best_b);
  }

 private:
  Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<int>(std::floor((p[k] - box_.min()[k]) / h_)), 0, dims_[k] - 1);
    return c;
  }
  long flat(int x, int y, int z) const { return (static_cast<long>(z) * dims_[1] + y) * dims_[0] + x; }

  const TetMesh& mesh_;
  Eigen::AlignedBox3d box_;
  double h_ = 1.0;
  int dims_[3] = {1, 1, 1};
  std::vector<long> start_;
  std::vector<int> items_;
};

}  // namespace softdeca::lhm
