// register_surface(): landmarks -> similarity -> RBF -> non-rigid closest-point iterations.
//
// Non-rigid step (one iteration, current source positions x_i, closest target points c_i found
// with CGAL's AABB tree through SurfaceQuery): the displacement u (#S by 3) minimises
//   E(u) = sum_i w_i |x_i + u_i - c_i|^2                  (closest-point data)
//        + lambda sum_{(i,j) edges} |u_i - u_j|^2           (membrane smoothness of the update)
//        + mu sum_l |x_l + u_l - y_l|^2                     (landmark pairs, y_l target vertex)
//        + eps sum_i |u_i|^2                                (keeps the system definite)
// with w_i = 1 where |c_i - x_i| <= max_distance and n_i . n(c_i) >= min_normal_dot (source
// vertex normal against the target face normal), else 0. The normal equations
//   (W + lambda L + mu P + eps I) u = W (c - x) + mu P (y - x),   L = D - A (graph Laplacian)
// are the same for the three coordinates: one sparse Cholesky (Eigen SimplicialLDLT) per
// iteration. lambda falls geometrically from stiffness_start to stiffness_end, so the first
// iterations move the surface as a whole and the last ones follow the target's detail.
#include "lhm/registration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/log.hpp"
#include "lhm/geometry.hpp"
#include "lhm/rbf.hpp"

namespace softdeca::lhm {

using V3 = Eigen::Vector3d;

Eigen::Matrix4d similarity_from_points(const RowMatX3d& A, const RowMatX3d& B) {
  if (A.rows() != B.rows() || A.rows() == 0) throw std::invalid_argument("similarity_from_points: point counts differ or zero");
  if (A.rows() >= 3) return Eigen::umeyama(A.transpose(), B.transpose(), true);
  const Eigen::RowVector3d ca = A.colwise().mean(), cb = B.colwise().mean();
  double sa = 0, sb = 0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) sa += (A.row(i) - ca).norm(), sb += (B.row(i) - cb).norm();
  const double s = sa > 1e-12 ? sb / sa : 1.0;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() *= s;
  T.block<3, 1>(0, 3) = (cb - s * ca).transpose();
  return T;
}

namespace {

/// Unique undirected edges of F.
std::vector<std::pair<int, int>> mesh_edges(const TriMesh& m) {
  std::vector<std::pair<int, int>> e;
  e.reserve(3 * m.num_faces());
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      e.emplace_back(a, b);
    }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

/// Unit face normals of m.  #F by 3
RowMatX3d face_normals(const TriMesh& m) {
  RowMatX3d N(m.num_faces(), 3);
  for (int f = 0; f < m.num_faces(); ++f) {
    const V3 a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    const V3 n = (b - a).cross(c - a);
    N.row(f) = (n.norm() > 0 ? V3(n.normalized()) : V3::Zero()).transpose();
  }
  return N;
}

/// Distances of every vertex of `x` to the target (mean, max) and of the used pairs.
struct Distances {
  double mean = 0, max = 0, p95 = 0;
};
Distances distances(const RowMatX3d& x, const SurfaceQuery& q) {
  std::vector<double> d(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) d[i] = q.distance(x.row(i).transpose());
  Distances r;
  if (d.empty()) return r;
  for (double v : d) r.mean += v / d.size(), r.max = std::max(r.max, v);
  std::sort(d.begin(), d.end());
  r.p95 = d[static_cast<std::size_t>(0.95 * (d.size() - 1))];
  return r;
}

}  // namespace

RowMatX3d register_surface(const TriMesh& source, const TriMesh& target, const std::vector<VertexPair>& landmarks,
                           const RegistrationOptions& options, const Eigen::Matrix4d* initial, Json* report) {
  const int n = source.num_vertices();
  for (const VertexPair& p : landmarks)
    if (p.source < 0 || p.source >= n || p.target < 0 || p.target >= target.num_vertices())
      throw std::invalid_argument("register_surface: landmark '" + p.name + "' has a vertex out of range");
  Json rep = Json::object();
  RowMatX3d x = source.V;

  // 1. similarity on the landmarks
  if (!landmarks.empty() || initial) {
    RowMatX3d A(landmarks.size(), 3), B(landmarks.size(), 3);
    for (std::size_t i = 0; i < landmarks.size(); ++i)
      A.row(i) = source.V.row(landmarks[i].source), B.row(i) = target.V.row(landmarks[i].target);
    const Eigen::Matrix4d T = initial ? *initial : similarity_from_points(A, B);
    const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
    x = (x * sR.transpose()).rowwise() + T.block<3, 1>(0, 3).transpose();
    rep["similarity_scale"] = std::cbrt(sR.determinant());
    rep["similarity_translation_mm"] = {T(0, 3), T(1, 3), T(2, 3)};
    // 2. RBF on the landmarks (needs 4 points that span space)
    if (landmarks.size() >= 4) {
      RowMatX3d C(landmarks.size(), 3);
      for (std::size_t i = 0; i < landmarks.size(); ++i) C.row(i) = x.row(landmarks[i].source);
      const Eigen::RowVector3d mean = C.colwise().mean();
      Eigen::JacobiSVD<Eigen::MatrixXd> svd((C.rowwise() - mean).transpose() * (C.rowwise() - mean));
      if (svd.singularValues()(2) > 1e-6 * svd.singularValues()(0)) {
        const RbfWarp warp(C, B);
        x = warp.apply(x);
        rep["landmark_rbf"] = true;
      } else {
        rep["landmark_rbf"] = false;
      }
    }
  }

  // 3. non-rigid closest-point iterations
  const SurfaceQuery q(target);
  const RowMatX3d target_normals = face_normals(target);
  const auto edges = mesh_edges(source);
  const Distances start = distances(x, q);
  rep["initial_mean_distance_mm"] = start.mean;
  rep["initial_max_distance_mm"] = start.max;
  Json its = Json::array();
  TriMesh cur = source;
  for (int it = 0; it < options.iterations; ++it) {
    const double t = options.iterations > 1 ? static_cast<double>(it) / (options.iterations - 1) : 1.0;
    const double lambda = options.stiffness_start * std::pow(options.stiffness_end / options.stiffness_start, t);
    cur.V = x;
    const RowMatX3d N = vertex_normals(cur);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(n + 4 * edges.size() + landmarks.size());
    RowMatX3d rhs = RowMatX3d::Zero(n, 3);
    int used = 0;
    double sum_used = 0;
    for (int i = 0; i < n; ++i) {
      V3 c;
      int f = -1;
      const V3 xi = x.row(i).transpose();
      const double d = q.distance(xi, &c, &f);
      const bool ok = d <= options.max_distance_mm && N.row(i).dot(target_normals.row(f)) >= options.min_normal_dot;
      double w = 1e-6;
      if (ok) {
        w += 1.0;
        rhs.row(i) += (c - xi).transpose();
        ++used;
        sum_used += d;
      }
      trip.emplace_back(i, i, w);
    }
    for (const VertexPair& p : landmarks) {
      trip.emplace_back(p.source, p.source, options.landmark_weight);
      rhs.row(p.source) += options.landmark_weight * (target.V.row(p.target) - x.row(p.source));
    }
    for (auto [a, b] : edges) {
      trip.emplace_back(a, a, lambda);
      trip.emplace_back(b, b, lambda);
      trip.emplace_back(a, b, -lambda);
      trip.emplace_back(b, a, -lambda);
    }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
    if (solver.info() != Eigen::Success) throw std::runtime_error("register_surface: factorisation failed");
    Eigen::MatrixXd u(n, 3);
    for (int c = 0; c < 3; ++c) u.col(c) = solver.solve(Eigen::VectorXd(rhs.col(c)));
    x += u;
    const Distances now = distances(x, q);
    its.push_back({{"stiffness", lambda},
                   {"pairs_used", used},
                   {"mean_pair_distance_mm", used ? sum_used / used : 0.0},
                   {"mean_distance_mm", now.mean},
                   {"max_distance_mm", now.max}});
    log::info("registration: iteration %d/%d, stiffness %.2f, %d of %d pairs, mean %.3f mm, max %.2f mm", it + 1,
              options.iterations, lambda, used, n, now.mean, now.max);
  }
  const Distances end = distances(x, q);
  // The matched vertices: those whose closest point passes the distance and normal tests (the
  // rest, e.g. a mouth cavity or eye openings the target has not, follow by smoothness only).
  {
    cur.V = x;
    const RowMatX3d N = vertex_normals(cur);
    int matched = 0;
    double sum = 0, max = 0;
    for (int i = 0; i < n; ++i) {
      V3 c;
      int f = -1;
      const double d = q.distance(x.row(i).transpose(), &c, &f);
      if (d > options.max_distance_mm || N.row(i).dot(target_normals.row(f)) < options.min_normal_dot) continue;
      ++matched, sum += d, max = std::max(max, d);
    }
    rep["matched_vertices"] = matched;
    rep["matched_share"] = n ? static_cast<double>(matched) / n : 0.0;
    rep["final_matched_mean_distance_mm"] = matched ? sum / matched : 0.0;
    rep["final_matched_max_distance_mm"] = max;
  }
  rep["iterations"] = its;
  rep["final_mean_distance_mm"] = end.mean;
  rep["final_p95_distance_mm"] = end.p95;
  rep["final_max_distance_mm"] = end.max;
  double lm_max = 0;
  for (const VertexPair& p : landmarks) lm_max = std::max(lm_max, (x.row(p.source) - target.V.row(p.target)).norm());
  rep["landmark_max_residual_mm"] = lm_max;
  if (report) *report = rep;
  return x;
}

}  // namespace softdeca::lhm
