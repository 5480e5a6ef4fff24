// IPC barrier, additive CCD and the contact node-set term (math in contact.hpp).
#include "fem/contact.hpp"

#include <CGAL/Bbox_3.h>
#include <CGAL/box_intersection_d.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "lhm/geometry.hpp"

namespace softdeca::fem::contact {
namespace {

using V3 = Eigen::Vector3d;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, int>;

V3 point(const Vec12& x, int k) { return x.segment<3>(3 * k); }

/// Squared distance and derivatives of r = sum_k w_k x_k with w = w0 + B lambda minimised over
/// the m free parameters (contact.hpp): `w` at the minimiser, B its 4 by m derivative.
PairDistance envelope_distance(const Vec12& x, const Eigen::Vector4d& w, const Eigen::Matrix<double, 4, Eigen::Dynamic>& B,
                               bool hessian) {
  PairDistance out;
  V3 r = V3::Zero();
  for (int k = 0; k < 4; ++k) r += w[k] * point(x, k);
  out.s = r.squaredNorm();
  for (int k = 0; k < 4; ++k) out.grad.segment<3>(3 * k) = 2.0 * w[k] * r;  // ds/dx_k = 2 w_k r
  if (!hessian) return out;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) out.hess.block<3, 3>(3 * a, 3 * b) = 2.0 * w[a] * w[b] * Eigen::Matrix3d::Identity();
  const int m = static_cast<int>(B.cols());
  if (m == 0) return out;
  Eigen::Matrix<double, 3, Eigen::Dynamic> E(3, m);  // e_i = sum_k B_ki x_k = dr/dlambda_i
  for (int i = 0; i < m; ++i) {
    E.col(i).setZero();
    for (int k = 0; k < 4; ++k) E.col(i) += B(k, i) * point(x, k);
  }
  const Eigen::MatrixXd M = 2.0 * E.transpose() * E;  // d2s/dlambda2
  Eigen::Matrix<double, 12, Eigen::Dynamic> F(12, m);  // d2s/dx dlambda
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < m; ++i) F.block<3, 1>(3 * k, i) = 2.0 * (B(k, i) * r + w[k] * E.col(i));
  out.hess -= F * M.ldlt().solve(F.transpose());
  return out;
}

/// Barycentrics (on t0, t1, t2) of the point of the triangle closest to p (Ericson, Real-Time
/// Collision Detection 5.1.5): exact zeros on the feature's boundary.
Eigen::Vector3d closest_triangle_bary(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const V3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const V3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

/// Parameters (s on a0->a1, t on b0->b1) of the closest points of two segments (Ericson 5.1.9),
/// clamped to [0, 1] with exact 0 / 1 on the ends.
std::pair<double, double> closest_segment_params(const V3& p1, const V3& q1, const V3& p2, const V3& q2) {
  const V3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double c = d1.dot(r), b = d1.dot(d2);
  auto clamp01 = [](double v) { return std::clamp(v, 0.0, 1.0); };
  if (a <= 0.0 || e <= 0.0) return {0.0, e > 0.0 ? clamp01(f / e) : 0.0};
  const double denom = a * e - b * b;
  double s = denom > 0.0 ? clamp01((b * f - c * e) / denom) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) t = 0.0, s = clamp01(-c / a);
  else if (t > 1.0) t = 1.0, s = clamp01((b - c) / a);
  return {s, t};
}

double pair_distance_only(const Vec12& x, bool edge_edge) {
  return std::sqrt(edge_edge ? edge_edge_distance(x, false).s : point_triangle_distance(x, false).s);
}

}  // namespace

PairDistance point_triangle_distance(const Vec12& x, bool hessian) {
  const Eigen::Vector3d beta = closest_triangle_bary(point(x, 0), point(x, 1), point(x, 2), point(x, 3));
  // r = p - sum_j beta_j t_j; free barycentrics: those > 0, the first of them the dependent one.
  const Eigen::Vector4d w(1.0, -beta[0], -beta[1], -beta[2]);
  std::vector<int> free;
  for (int j = 0; j < 3; ++j)
    if (beta[j] > 0.0) free.push_back(j);
  Eigen::Matrix<double, 4, Eigen::Dynamic> B = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, free.size() - 1);
  for (size_t i = 1; i < free.size(); ++i) B(1 + free[i], i - 1) = -1.0, B(1 + free[0], i - 1) = 1.0;
  return envelope_distance(x, w, B, hessian);
}

PairDistance edge_edge_distance(const Vec12& x, bool hessian) {
  const auto [s, t] = closest_segment_params(point(x, 0), point(x, 1), point(x, 2), point(x, 3));
  // r = (1 - s) a0 + s a1 - (1 - t) b0 - t b1; a parameter strictly inside (0, 1) is free.
  const Eigen::Vector4d w(1.0 - s, s, -(1.0 - t), -t);
  const bool s_free = s > 0.0 && s < 1.0, t_free = t > 0.0 && t < 1.0;
  Eigen::Matrix<double, 4, Eigen::Dynamic> B = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, int(s_free) + int(t_free));
  int col = 0;
  if (s_free) B(0, col) = -1.0, B(1, col) = 1.0, ++col;
  if (t_free) B(2, col) = 1.0, B(3, col) = -1.0;
  return envelope_distance(x, w, B, hessian);
}

double edge_sin2(const Vec12& x) {
  const V3 ea = point(x, 1) - point(x, 0), eb = point(x, 3) - point(x, 2);
  const double den = ea.squaredNorm() * eb.squaredNorm();
  return den > 0.0 ? ea.cross(eb).squaredNorm() / den : 0.0;
}

// b(s)   = -kappa (s - sh)^2 ln(s/sh)
// b'(s)  = -kappa [2 (s - sh) ln(s/sh) + (s - sh)^2 / s]
// b''(s) = -kappa [2 ln(s/sh) + 4 (s - sh) / s - (s - sh)^2 / s^2]
BarrierValue barrier(double s, double s_hat, double kappa) {
  BarrierValue v;
  if (s >= s_hat) return v;
  if (!(s > 0.0)) {
    v.b = std::numeric_limits<double>::infinity();
    return v;
  }
  const double d = s - s_hat, l = std::log(s / s_hat);
  v.b = -kappa * d * d * l;
  v.d1 = -kappa * (2.0 * d * l + d * d / s);
  v.d2 = -kappa * (2.0 * l + 4.0 * d / s - d * d / (s * s));
  return v;
}

double additive_ccd(const Vec12& x0, const Vec12& dx0, bool edge_edge, double t_max, double gap_fraction) {
  Vec12 dx = dx0;
  V3 mean = V3::Zero();
  for (int k = 0; k < 4; ++k) mean += 0.25 * point(dx, k);
  for (int k = 0; k < 4; ++k) dx.segment<3>(3 * k) -= mean;  // only the relative motion matters
  const int first = edge_edge ? 2 : 1;  // points of the first simplex: (a0, a1) or (p)
  double l1 = 0.0, l2 = 0.0;
  for (int k = 0; k < 4; ++k) (k < first ? l1 : l2) = std::max(k < first ? l1 : l2, point(dx, k).norm());
  const double lp = l1 + l2;
  if (lp <= 0.0) return t_max;
  Vec12 x = x0;
  double d = pair_distance_only(x, edge_edge);
  const double gap = gap_fraction * d;
  double t = 0.0, step = (1.0 - gap_fraction) * d / lp;
  for (int it = 0; it < 10000; ++it) {
    x += step * dx;
    d = pair_distance_only(x, edge_edge);
    if (t > 0.0 && d < gap) break;
    t += step;
    if (t > t_max) return t_max;
    step = 0.9 * d / lp;
  }
  return std::min(t, t_max);
}

Mat12 project_psd(const Mat12& H) {
  Eigen::SelfAdjointEigenSolver<Mat12> eig(0.5 * (H + H.transpose()));
  const Vec12 lambda = eig.eigenvalues().cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

ContactSurface make_contact_surface(const TriMesh& skin, const std::vector<int>& faces,
                                    const Eigen::VectorXi& embedding_tet,
                                    const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& embedding_bary,
                                    const TetMesh& mesh, const Eigen::VectorXi& lip_side) {
  ContactSurface c;
  std::map<int, int> local;  // skin vertex -> surface vertex
  c.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = skin.F(faces[f], k);
      auto [it, added] = local.emplace(v, static_cast<int>(c.skin_vertices.size()));
      if (added) c.skin_vertices.push_back(v);
      c.faces(static_cast<Eigen::Index>(f), k) = it->second;
    }
  std::set<std::array<int, 2>> edges;
  for (Eigen::Index f = 0; f < c.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = c.faces(f, k), b = c.faces(f, (k + 1) % 3);
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  c.edges.assign(edges.begin(), edges.end());
  std::set<int> nodes;
  for (int v : c.skin_vertices)
    for (int k = 0; k < 4; ++k) nodes.insert(mesh.T(embedding_tet[v], k));
  c.nodes.assign(nodes.begin(), nodes.end());
  const int P = static_cast<int>(c.skin_vertices.size());
  c.vertex_node.resize(P);
  c.vertex_bary.resize(P);
  c.vertex_tet.resize(P);
  c.vertex_side.assign(P, 0);
  c.rest_offset.resize(P, 3);
  for (int i = 0; i < P; ++i) {
    const int v = c.skin_vertices[i];
    c.vertex_tet[i] = embedding_tet[v];
    if (lip_side.size() == mesh.num_nodes()) {
      int sum = 0;
      for (int k = 0; k < 4; ++k) sum += lip_side[mesh.T(embedding_tet[v], k)];
      c.vertex_side[i] = (sum > 0) - (sum < 0);
    }
    Eigen::RowVector3d embedded = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      const int n = mesh.T(embedding_tet[v], k);
      c.vertex_node[i][k] = static_cast<int>(std::lower_bound(c.nodes.begin(), c.nodes.end(), n) - c.nodes.begin());
      c.vertex_bary[i][k] = embedding_bary(v, k);
      embedded += embedding_bary(v, k) * mesh.V.row(n);
    }
    c.rest_offset.row(i) = skin.V.row(v) - embedded;
  }
  return c;
}

ContactTerm::ContactTerm(ContactSurface surface)
    : surface_(std::move(surface)), all_faces_(surface_.faces), all_edges_(surface_.edges) {
  for (int g : surface_.vertex_group) num_groups_ = std::max(num_groups_, g + 1);
  std::vector<bool> active(static_cast<size_t>(num_groups_), false);
  active[0] = true;
  set_active_groups(active);
}

void ContactTerm::set_active_groups(const std::vector<bool>& active) {
  if (static_cast<int>(active.size()) != num_groups_)
    throw std::logic_error("ContactTerm::set_active_groups: expected one flag per group");
  active_groups_ = active;
  // The dense Hessian of evaluate() spans the nodes of the active groups only.
  dense_index_.assign(surface_.nodes.size(), -1);
  dense_nodes_ = 0;
  for (size_t i = 0; i < surface_.vertex_node.size(); ++i)
    if (active_groups_[group(static_cast<int>(i))])
      for (int k = 0; k < 4; ++k) dense_index_[surface_.vertex_node[i][k]] = 0;
  for (int& d : dense_index_)
    if (d == 0) d = dense_nodes_++;
  cached_x_.resize(0);  // the cached broad phase is of the old groups
}

bool ContactTerm::in_active_group(const Pair& p) const {
  const int g = group(p.v[0]);
  if (!active_groups_[g]) return false;
  for (int k = 1; k < 4; ++k)
    if (group(p.v[k]) != g) return false;
  return true;
}

void ContactTerm::set_obstacle(const RowMatX3d& V, const RowMatX3i& F) {
  obstacle_V_ = V;
  obstacle_F_ = F;
  const int P = static_cast<int>(surface_.skin_vertices.size());
  all_faces_.resize(surface_.faces.rows() + F.rows(), 3);
  all_faces_.topRows(surface_.faces.rows()) = surface_.faces;
  all_faces_.bottomRows(F.rows()) = F.array() + P;
  std::set<std::array<int, 2>> edges;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k) + P, b = F(f, (k + 1) % 3) + P;
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  all_edges_ = surface_.edges;
  all_edges_.insert(all_edges_.end(), edges.begin(), edges.end());
  cached_x_.resize(0);  // the cached broad phase is of the old obstacle
}

void ContactTerm::move_obstacle(const RowMatX3d& V) {
  if (V.rows() != obstacle_V_.rows()) throw std::logic_error("ContactTerm::move_obstacle: vertex count changed");
  if (V == obstacle_V_) return;
  obstacle_V_ = V;
  cached_x_.resize(0);
}

TriMesh ContactTerm::obstacle_mesh() const {
  TriMesh m;
  m.V = obstacle_V_;
  m.F = obstacle_F_;
  return m;
}

RowMatX3d ContactTerm::all_positions(const RowMatX3d& y) const {
  if (obstacle_V_.rows() == 0) return y;
  RowMatX3d out(y.rows() + obstacle_V_.rows(), 3);
  out.topRows(y.rows()) = y;
  out.bottomRows(obstacle_V_.rows()) = obstacle_V_;
  return out;
}

bool ContactTerm::touches_obstacle(const Pair& p) const {
  return std::any_of(p.v.begin(), p.v.end(), [&](int v) { return is_obstacle(v); });
}

std::uint64_t ContactTerm::pair_key(const Pair& p) {
  // PT: (p, face's first vertex, second, third); EE: both edges; 16 bits each is not enough for
  // every surface, so mix: a 64-bit FNV-1a of the 4 ids and the type.
  std::uint64_t h = p.edge_edge ? 0x9e3779b97f4a7c15ull : 1469598103934665603ull;
  for (int v : p.v) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
  return h;
}

bool ContactTerm::excluded(const Pair& p) const {
  if (touches_obstacle(p)) return false;  // another body: never left out
  const int t = surface_.vertex_tet[p.v[0]];
  if (surface_.vertex_tet[p.v[1]] == t && surface_.vertex_tet[p.v[2]] == t && surface_.vertex_tet[p.v[3]] == t)
    return true;
  return !rest_excluded_.empty() && rest_excluded_.count(pair_key(p)) > 0;
}

int ContactTerm::exclude_rest_pairs(const Eigen::VectorXd& x_rest) {
  rest_excluded_.clear();
  const RowMatX3d y = all_positions(surface_positions(x_rest));
  const std::vector<bool> active = active_groups_;
  set_active_groups(std::vector<bool>(active.size(), true));  // every group's rest pairs, on or off
  const std::vector<Pair> pairs = candidates(y, nullptr, dhat_);
  set_active_groups(active);
  for (const Pair& p : pairs) {
    if (touches_obstacle(p)) continue;
    const Vec12 xp = pair_coordinates(y, p);
    const double s = p.edge_edge ? edge_edge_distance(xp, false).s : point_triangle_distance(xp, false).s;
    const int first = p.edge_edge ? 2 : 1;  // points of the first primitive
    bool up1 = false, lo1 = false, up2 = false, lo2 = false;
    for (int k = 0; k < 4; ++k) {
      const int side = surface_.vertex_side[p.v[k]];
      (k < first ? up1 : up2) |= side > 0;
      (k < first ? lo1 : lo2) |= side < 0;
    }
    const bool across = (up1 && lo2) || (lo1 && up2);
    if (s < dhat_ * dhat_ && !across) rest_excluded_.insert(pair_key(p));
  }
  return static_cast<int>(rest_excluded_.size());
}

void ContactTerm::set_parameters(double dhat_mm, double kappa) {
  dhat_ = dhat_mm;
  kappa_ = kappa;
}

std::vector<std::pair<int, int>> ContactTerm::coupled_pairs() const {
  // Bit g of a node's mask: a surface vertex of group g embeds in one of its tets.
  const int n = static_cast<int>(surface_.nodes.size());
  std::vector<std::uint32_t> mask(static_cast<size_t>(n), 0u);
  for (size_t i = 0; i < surface_.vertex_node.size(); ++i)
    for (int k = 0; k < 4; ++k) mask[surface_.vertex_node[i][k]] |= 1u << group(static_cast<int>(i));
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j)
      if (mask[i] & mask[j]) out.push_back({i, j});
  return out;
}

RowMatX3d ContactTerm::surface_positions(const Eigen::VectorXd& x) const {
  RowMatX3d y = surface_.rest_offset;
  for (Eigen::Index i = 0; i < y.rows(); ++i)
    for (int k = 0; k < 4; ++k) y.row(i) += surface_.vertex_bary[i][k] * x.segment<3>(3 * surface_.vertex_node[i][k]).transpose();
  return y;
}

TriMesh ContactTerm::surface_mesh(const Eigen::VectorXd& x) const {
  TriMesh m;
  m.V = surface_positions(x);
  m.F = surface_.faces;
  return m;
}

Vec12 ContactTerm::pair_coordinates(const RowMatX3d& y, const Pair& p) const {
  Vec12 x;
  for (int k = 0; k < 4; ++k) x.segment<3>(3 * k) = y.row(p.v[k]).transpose();
  return x;
}

std::vector<ContactTerm::Pair> ContactTerm::candidates(const RowMatX3d& y, const RowMatX3d* dy, double radius) const {
  // Each primitive's box over its points at t = 0 and (with dy) t = 1, grown by radius / 2: two
  // primitives whose boxes do not meet are more than `radius` apart all along the step.
  const double half = 0.5 * radius;
  auto box_of = [&](std::initializer_list<int> verts, int info) {
    double lo[3], hi[3];
    for (int c = 0; c < 3; ++c) lo[c] = std::numeric_limits<double>::infinity(), hi[c] = -lo[c];
    for (int v : verts)
      for (int c = 0; c < 3; ++c) {
        const double a = y(v, c), b = dy ? a + (*dy)(v, c) : a;
        lo[c] = std::min({lo[c], a - half, b - half});
        hi[c] = std::max({hi[c], a + half, b + half});
      }
    return Box(lo, hi, info);
  };
  // Primitives of the groups switched off get no box (a primitive's group: its first vertex's).
  const auto on = [&](int v) { return active_groups_[group(v)]; };
  std::vector<Box> points, tris, edges;
  for (Eigen::Index v = 0; v < y.rows(); ++v)
    if (on(int(v))) points.push_back(box_of({int(v)}, int(v)));
  for (Eigen::Index f = 0; f < all_faces_.rows(); ++f)
    if (on(all_faces_(f, 0))) tris.push_back(box_of({all_faces_(f, 0), all_faces_(f, 1), all_faces_(f, 2)}, int(f)));
  for (size_t e = 0; e < all_edges_.size(); ++e)
    if (on(all_edges_[e][0])) edges.push_back(box_of({all_edges_[e][0], all_edges_[e][1]}, int(e)));
  std::vector<Pair> out;
  auto keep = [&](const Pair& p) {
    if (in_active_group(p)) out.push_back(p);  // pieces of different groups never meet
  };
  CGAL::box_intersection_d(points.begin(), points.end(), tris.begin(), tris.end(), [&](const Box& p, const Box& t) {
    const int v = p.info();
    const auto f = all_faces_.row(t.info());
    if (is_obstacle(v) && is_obstacle(f[0])) return;  // the obstacle with itself: rigid
    if (f[0] != v && f[1] != v && f[2] != v) keep({false, {v, f[0], f[1], f[2]}});
  });
  CGAL::box_self_intersection_d(edges.begin(), edges.end(), [&](const Box& a, const Box& b) {
    const auto& ea = all_edges_[a.info()];
    const auto& eb = all_edges_[b.info()];
    if (is_obstacle(ea[0]) && is_obstacle(eb[0])) return;
    if (ea[0] != eb[0] && ea[0] != eb[1] && ea[1] != eb[0] && ea[1] != eb[1]) keep({true, {ea[0], ea[1], eb[0], eb[1]}});
  });
  return out;
}

void ContactTerm::set_prescribed_nodes(const std::vector<int>& model_nodes) {
  prescribed_local_.clear();
  for (int n : model_nodes) {
    const auto it = std::lower_bound(surface_.nodes.begin(), surface_.nodes.end(), n);
    if (it != surface_.nodes.end() && *it == n) prescribed_local_.push_back(static_cast<int>(it - surface_.nodes.begin()));
  }
  std::sort(prescribed_local_.begin(), prescribed_local_.end());
}

void ContactTerm::reset_reference() {
  reference_x_.resize(0);
  reference_obstacle_.resize(0, 3);
  poison_x_.resize(0);
}

bool ContactTerm::evaluate(const Eigen::VectorXd& x, double* E, Eigen::VectorXd* g,
                           std::vector<Eigen::Triplet<double>>* H) {
  ++evaluations_;
  // A jump of the prescribed nodes or the obstacle since the reference with the other nodes where
  // they were (a load step's new Dirichlet values): certified or inadmissible. A state at the
  // prescribed values of a rejected jump stays inadmissible (the load step's other tries).
  if (reference_x_.size() == x.size() && reference_solver_state_) {
    const auto prescribed_differ = [&](const Eigen::VectorXd& r, const RowMatX3d& z) {
      if (z.rows() != obstacle_V_.rows() || z != obstacle_V_) return true;
      for (int i : prescribed_local_)
        if (x.segment<3>(3 * i) != r.segment<3>(3 * i)) return true;
      return false;
    };
    if (poison_x_.size() == x.size() && !prescribed_differ(poison_x_, poison_obstacle_)) return false;
    bool jumped = prescribed_differ(reference_x_, reference_obstacle_);
    if (jumped) {  // only the prescribed nodes moved?
      std::vector<char> prescribed(x.size() / 3, 0);
      for (int i : prescribed_local_) prescribed[i] = 1;
      for (Eigen::Index i = 0; jumped && i < x.size() / 3; ++i)
        if (!prescribed[i] && x.segment<3>(3 * i) != reference_x_.segment<3>(3 * i)) jumped = false;  // a new start
    }
    if (jumped) {
      const RowMatX3d y0 = surface_positions(reference_x_);
      const RowMatX3d dz = reference_obstacle_.rows() == obstacle_V_.rows() ? RowMatX3d(obstacle_V_ - reference_obstacle_)
                                                                            : RowMatX3d::Zero(obstacle_V_.rows(), 3);
      const RowMatX3d z0 = obstacle_V_ - dz;
      const double t = path_bound(y0, surface_positions(x) - y0, z0, dz);
      ++jumps_checked_;
      min_jump_fraction_ = std::min(min_jump_fraction_, t);
      if (t < 1.0) {
        ++jumps_rejected_;
        poison_x_ = x;
        poison_obstacle_ = obstacle_V_;
        return false;
      }
    }
  }
  const RowMatX3d y = all_positions(surface_positions(x));
  const double s_hat = dhat_ * dhat_;
  int active = 0, active_obstacle = 0;
  double energy = 0.0;
  // The Hessian is summed densely over the active groups' nodes (few: the lips' and lids' tets),
  // then emitted at the term's node indices.
  const Eigen::Index n3 = 3 * static_cast<Eigen::Index>(dense_nodes_);
  Eigen::MatrixXd dense;
  if (H) dense.setZero(n3, n3);
  // SNES asks for the objective, the gradient and the Hessian at the same iterate: one broad phase.
  if (!(cached_x_.size() == x.size() && cached_x_ == x && cached_dhat_ == dhat_)) {
    cached_pairs_ = candidates(y, nullptr, dhat_);
    cached_x_ = x;
    cached_dhat_ = dhat_;
  }
  for (const Pair& p : cached_pairs_) {
    if (excluded(p)) continue;
    const Vec12 xp = pair_coordinates(y, p);
    if (p.edge_edge && edge_sin2(xp) < 1e-6) continue;  // near-parallel: left to the point-triangle pairs
    const PairDistance d = p.edge_edge ? edge_edge_distance(xp, H != nullptr) : point_triangle_distance(xp, H != nullptr);
    if (d.s >= s_hat) continue;
    min_distance_ = std::min(min_distance_, std::sqrt(d.s));
    if (!(d.s > 0.0)) return false;  // (no reference update: not admissible)
    ++active;
    const bool obstacle = touches_obstacle(p);
    if (obstacle) ++active_obstacle, min_obstacle_distance_ = std::min(min_obstacle_distance_, std::sqrt(d.s));
    const BarrierValue b = barrier(d.s, s_hat, kappa_);
    energy += b.b;
    // Chain rule through the embedding: surface point k of the pair -> its 4 tet nodes (an
    // obstacle point has none: its position is data).
    if (g) {
      const Vec12 gy = b.d1 * d.grad;
      for (int k = 0; k < 4; ++k) {
        if (is_obstacle(p.v[k])) continue;
        for (int a = 0; a < 4; ++a)
          g->segment<3>(3 * surface_.vertex_node[p.v[k]][a]) += surface_.vertex_bary[p.v[k]][a] * gy.segment<3>(3 * k);
      }
    }
    if (H) {
      const Mat12 Hb = b.d2 * d.grad * d.grad.transpose() + b.d1 * d.hess;
      // With an obstacle point the surface points' block alone (the obstacle's rows and
      // columns dropped) is projected: the Hessian of E in the surface points.
      Mat12 Hs = Hb;
      if (obstacle)
        for (int k = 0; k < 4; ++k)
          if (is_obstacle(p.v[k])) Hs.middleRows<3>(3 * k).setZero(), Hs.middleCols<3>(3 * k).setZero();
      const Mat12 Hy = project_psd_ ? project_psd(Hs) : Hs;
      for (int k = 0; k < 4; ++k)
        for (int l = 0; l < 4; ++l) {
          if (is_obstacle(p.v[k]) || is_obstacle(p.v[l])) continue;
          for (int a = 0; a < 4; ++a)
            for (int c = 0; c < 4; ++c) {
              const double w = surface_.vertex_bary[p.v[k]][a] * surface_.vertex_bary[p.v[l]][c];
              if (w == 0.0) continue;
              const int na = dense_index_[surface_.vertex_node[p.v[k]][a]];
              const int nc = dense_index_[surface_.vertex_node[p.v[l]][c]];
              dense.block<3, 3>(3 * na, 3 * nc) += w * Hy.block<3, 3>(3 * k, 3 * l);
            }
        }
    }
  }
  if (H && active > 0) {
    std::vector<int> node_of(static_cast<size_t>(dense_nodes_));
    for (size_t n = 0; n < dense_index_.size(); ++n)
      if (dense_index_[n] >= 0) node_of[dense_index_[n]] = static_cast<int>(n);
    const auto dof = [&](Eigen::Index i) { return 3 * node_of[i / 3] + static_cast<int>(i % 3); };
    for (Eigen::Index c = 0; c < n3; ++c)
      for (Eigen::Index r = 0; r < n3; ++r)
        if (dense(r, c) != 0.0) H->emplace_back(dof(r), dof(c), dense(r, c));
  }
  last_active_ = active;
  max_active_ = std::max(max_active_, active);
  max_active_obstacle_ = std::max(max_active_obstacle_, active_obstacle);
  *E += energy;
  if (!std::isfinite(energy)) return false;
  reference_x_ = x;
  reference_obstacle_ = obstacle_V_;
  reference_solver_state_ = g != nullptr || H != nullptr;
  poison_x_.resize(0);
  return true;
}

double ContactTerm::step_bound(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) {
  const RowMatX3d ys = surface_positions(x);
  const RowMatX3d dys = surface_positions(x + dx) - ys;
  const double L = dys.rowwise().norm().maxCoeff();
  if (!(L > 0.0)) return 1.0;
  // The obstacle holds still within a step.
  const double t = path_bound(ys, dys, obstacle_V_, RowMatX3d());
  if (t < 1.0) ++limited_steps_, min_step_ = std::min(min_step_, t);
  return t;
}

double ContactTerm::path_bound(const RowMatX3d& ys, const RowMatX3d& dys, const RowMatX3d& z, const RowMatX3d& dz) {
  RowMatX3d y(ys.rows() + z.rows(), 3), dy = RowMatX3d::Zero(ys.rows() + z.rows(), 3);
  y.topRows(ys.rows()) = ys;
  y.bottomRows(z.rows()) = z;
  dy.topRows(dys.rows()) = dys;
  if (dz.rows() == z.rows()) dy.bottomRows(z.rows()) = dz;
  // Swept boxes: a pair whose boxes over the whole step (grown by dhat / 10) do not meet stays
  // more than dhat / 10 apart all along it; the others get their CCD bound.
  double t = 1.0;
  for (const Pair& p : candidates(y, &dy, 0.1 * dhat_)) {
    if (excluded(p)) continue;
    const Vec12 xp = pair_coordinates(y, p);
    Vec12 dp;
    for (int k = 0; k < 4; ++k) dp.segment<3>(3 * k) = dy.row(p.v[k]).transpose();
    t = std::min(t, additive_ccd(xp, dp, p.edge_edge, t));
  }
  return t;
}

double crossing_free_fraction(NodeSetTerm& term, const TetMesh& mesh, const Eigen::VectorXd& u,
                              const std::function<bool(double, const Eigen::VectorXd&)>& admissible, int halvings,
                              Eigen::VectorXd* start) {
  const std::vector<int>& nodes = term.nodes();
  Eigen::VectorXd x(3 * nodes.size()), dx(3 * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    x.segment<3>(3 * i) = mesh.V.row(nodes[i]).transpose();
    dx.segment<3>(3 * i) = u.segment<3>(3 * nodes[i]);
  }
  double t = term.step_bound(x, dx);
  for (int k = 0; k <= halvings && t > 0.0; ++k, t *= 0.5) {
    Eigen::VectorXd v = t * u;
    if (admissible(t, v)) {
      *start = std::move(v);
      return t;
    }
  }
  return -1.0;
}

int count_face_self_intersections(const RowMatX3d& V, const RowMatX3i& F, const std::vector<int>& faces) {
  TriMesh sub;
  std::map<int, int> local;
  sub.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) sub.F(static_cast<Eigen::Index>(f), k) = local.emplace(F(faces[f], k), int(local.size())).first->second;
  sub.V.resize(static_cast<Eigen::Index>(local.size()), 3);
  for (const auto& [v, i] : local) sub.V.row(i) = V.row(v);
  return lhm::count_self_intersections(sub);
}

int remove_detail_intersections(const RowMatX3d& embedded, RowMatX3d& skin, const RowMatX3i& F,
                                const std::vector<int>& faces, int* passes) {
  TriMesh sub;
  std::map<int, int> local;
  sub.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) sub.F(static_cast<Eigen::Index>(f), k) = local.emplace(F(faces[f], k), int(local.size())).first->second;
  std::vector<int> global(local.size());
  for (const auto& [v, i] : local) global[i] = v;
  std::vector<int> halvings(global.size(), 0);
  std::set<int> reduced;
  sub.V.resize(static_cast<Eigen::Index>(global.size()), 3);
  *passes = 0;
  for (int pass = 0; pass < 12; ++pass) {
    for (size_t i = 0; i < global.size(); ++i) sub.V.row(i) = skin.row(global[i]);
    const auto pairs = lhm::self_intersecting_faces(sub);
    *passes = pass + 1;
    if (pairs.empty()) return static_cast<int>(reduced.size());
    std::set<int> hit;
    for (const auto& [a, b] : pairs)
      for (int k = 0; k < 3; ++k) hit.insert(sub.F(a, k)), hit.insert(sub.F(b, k));
    for (int i : hit) {
      const int v = global[i];
      reduced.insert(v);
      const bool last = ++halvings[i] > 6;
      skin.row(v) = last ? embedded.row(v) : Eigen::RowVector3d(embedded.row(v) + 0.5 * (skin.row(v) - embedded.row(v)));
    }
  }
  for (int v : global) skin.row(v) = embedded.row(v), reduced.insert(v);
  return static_cast<int>(reduced.size());
}

std::string ContactTerm::state_problem(const Eigen::VectorXd& x) {
  const bool obstacle = obstacle_V_.rows() > 0 && active_groups_[0];
  std::vector<int> faces;  // of the active groups (with the obstacle where group 0 is on)
  for (Eigen::Index f = 0; f < all_faces_.rows(); ++f)
    if (active_groups_[group(all_faces_(f, 0))]) faces.push_back(static_cast<int>(f));
  const int n = count_face_self_intersections(all_positions(surface_positions(x)), all_faces_, faces);
  if (n == 0) return std::string();
  return std::string(obstacle ? "contact surface self-intersects or meets the obstacle (" : "contact surface self-intersects (") +
         std::to_string(n) + " face pairs)";
}

Json ContactTerm::report() const {
  return {{"evaluations", evaluations_},
          {"active_pairs_last", last_active_},
          {"active_pairs_max", max_active_},
          {"min_distance_mm", std::isfinite(min_distance_) ? Json(min_distance_) : Json(nullptr)},
          {"limited_steps", limited_steps_},
          {"min_step_fraction", min_step_},
          {"prescribed_jumps",
           {{"checked", jumps_checked_}, {"rejected", jumps_rejected_}, {"min_fraction", min_jump_fraction_}}},
          {"obstacle",
           {{"vertices", obstacle_V_.rows()},
            {"faces", obstacle_F_.rows()},
            {"active_pairs_max", max_active_obstacle_},
            {"min_distance_mm", std::isfinite(min_obstacle_distance_) ? Json(min_obstacle_distance_) : Json(nullptr)}}}};
}

}  // namespace softdeca::fem::contact
