// P1 tetrahedron kernels (math in elements.hpp).
#include "fem/elements.hpp"

#include <Eigen/LU>
#include <limits>

namespace softdeca::fem {

TetShape p1_shape(const Mat34& X) {
  Mat3 Dm;
  Dm << X.col(1) - X.col(0), X.col(2) - X.col(0), X.col(3) - X.col(0);
  TetShape s;
  s.volume = Dm.determinant() / 6.0;
  s.Dm_inv = Dm.inverse();
  return s;
}

TetShape p1_shape_transformed(const TetShape& shape, const Mat3& A) {
  TetShape s;
  s.Dm_inv = shape.Dm_inv * A.inverse();
  s.volume = shape.volume * A.determinant();
  return s;
}

Mat3 p1_deformation_gradient(const TetShape& shape, const Mat34& x) {
  Mat3 Ds;
  Ds << x.col(1) - x.col(0), x.col(2) - x.col(0), x.col(3) - x.col(0);
  return Ds * shape.Dm_inv;
}

namespace {
// g(:, a): the gradient of the shape function of node a (g_0 = -(g_1 + g_2 + g_3)).
inline Mat34 shape_gradients(const Mat3& Dm_inv) {
  Mat34 g;
  g.rightCols<3>() = Dm_inv.transpose();
  g.col(0) = -(g.col(1) + g.col(2) + g.col(3));
  return g;
}
}  // namespace

Eigen::Matrix<double, 9, 12> p1_dF_dx(const TetShape& shape) {
  const Mat34 g = shape_gradients(shape.Dm_inv);
  Eigen::Matrix<double, 9, 12> B = Eigen::Matrix<double, 9, 12>::Zero();
  for (int a = 0; a < 4; ++a)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) B(i + 3 * j, 3 * a + i) = g(j, a);  // dF_ij/dx_ai = g_aj
  return B;
}

bool p1_element_eval(const Material& material, const TetShape& shape, const Mat34& x, int needs,
                     bool project, ElementEval& out) {
  const Mat3 F = p1_deformation_gradient(shape, x);
  out.det_F = F.determinant();
  MaterialEval m;
  const int mat_needs = (needs & kEnergy) | ((needs & kStress) ? kStress : 0) | ((needs & kTangent) ? kTangent : 0);
  const bool ok = material.evaluate(F, mat_needs, m);
  const double V = shape.volume;
  if (needs & kEnergy) out.energy = V * m.psi;
  if (!ok) {
    out.energy = std::numeric_limits<double>::infinity();
    return false;
  }
  const Mat34 g = shape_gradients(shape.Dm_inv);
  if (needs & kStress) {
    const Mat34 PG = V * m.P * g;  // column a: V P g_a
    out.gradient = Eigen::Map<const Vec12>(PG.data());
  }
  if (needs & kTangent) {
    if (project) project_psd(m.dPdF);
    const Mat9& T = m.dPdF;
    // TB[(i,j), (b,k)] = sum_l T[(i,j),(k,l)] g_bl ; then H[(a,i),(b,k)] = V sum_j g_aj TB[(i,j),(b,k)]
    Eigen::Matrix<double, 9, 12> TB;
    for (int b = 0; b < 4; ++b)
      for (int k = 0; k < 3; ++k)
        TB.col(3 * b + k) = T.col(k) * g(0, b) + T.col(k + 3) * g(1, b) + T.col(k + 6) * g(2, b);
    for (int a = 0; a < 4; ++a) {
      const double g0 = V * g(0, a), g1 = V * g(1, a), g2 = V * g(2, a);
      for (int i = 0; i < 3; ++i)
        out.hessian.row(3 * a + i) = g0 * TB.row(i) + g1 * TB.row(i + 3) + g2 * TB.row(i + 6);
    }
  }
  return true;
}

}  // namespace softdeca::fem
