#pragma once
// Contact of a skin sub-surface with itself (effect "contact", effects/contact.cpp): an IPC
// log barrier on close point-triangle and edge-edge pairs, and a conservative step bound
// (additive CCD) so that no Newton step makes the surface pass through itself.
//
// The surface's vertices are skin vertices embedded in the tets (lhm::Embedding):
//   y_v = S_v + sum_k b_vk (x_{n_vk} - X_{n_vk})        (S the rest skin, b the barycentrics)
// an affine map of the node positions x, so every derivative below reaches the nodes through
//   dE/dx_n = sum_v b_vn dE/dy_v,   d2E/dx_n dx_m = sum_{v,w} b_vn b_wm d2E/dy_v dy_w.
//
// Energy (Li et al. 2020, "Incremental Potential Contact", on squared distances as ipc-toolkit):
//   E = sum_{pairs, s < s_hat} b(s),   b(s) = -kappa (s - s_hat)^2 ln(s / s_hat),   s_hat = dhat^2
// over point-triangle pairs (a vertex and a face not containing it) and edge-edge pairs (edges
// without a common vertex) of the surface, s their squared distance. b is C2 at s_hat (b = b' =
// 0) and -> inf as s -> 0. Each pair's 12x12 Hessian (b'' grad s grad s^T + b' hess s) is
// projected to PSD before it is mapped to the nodes. Edge pairs closer to parallel than
// sin(angle) < 1e-3 are left to the point-triangle pairs of their end points (their distance
// Hessian is singular there; IPC mollifies it instead).
//
// Groups: the surface may hold several pieces that never meet each other (the lips, the left
// eye's lids, the right eye's lids: ContactSurface::vertex_group). Only pairs whose four points
// are of one group count, only the groups switched on (ContactTerm::set_active_groups), and the
// Hessian pattern couples only nodes of one group.
//
// Prescribed jumps (the jaw between load steps): the continuation moves the mandible's skull-wrap
// nodes (prescribed values) and the lower teeth (the obstacle) from one load step's values to the
// next in one jump, outside any Newton step and its step bound. So an evaluation whose prescribed
// nodes (set_prescribed_nodes) or obstacle differ from those of the last admissible evaluation
// (the reference) while every other node is where it was (the new load step's first state) is
// certified by the same additive CCD along the straight path from the reference, all points
// moving (y_ref -> y, z_ref -> z), where the reference asked for a gradient or Hessian (an iterate
// of a solve: a load step's last state, the predictor's linearisation point; start checks ask for
// the energy alone, and their candidates are no path of the solve). A path it cannot certify whole makes the state inadmissible
// (evaluate returns false), and so is every later state at those prescribed values until an
// admissible evaluation elsewhere: the solver cuts the load step back and tries a smaller jump.
// A state where the free nodes moved too is a new start (a warm start, a start check), whose
// admissibility is the caller's (state_problem); reset_reference (a solve's s = 0, a new sample)
// forgets the reference.
//
// Candidates: CGAL's box_intersection_d on the primitives' bounding boxes inflated by dhat
// (rebuilt at every evaluation, i.e. at every Newton iterate and line-search trial).
//
// A rigid obstacle (the teeth, ContactTerm::set_obstacle) adds the same barrier on the pairs of a
// surface primitive with an obstacle primitive (surface point / obstacle face, obstacle vertex /
// surface face, surface edge / obstacle edge; never obstacle with obstacle). The obstacle's
// positions z are data of the load step (the lower teeth follow the jaw), not unknowns: in
// E(y(x), z) only the surface points carry derivatives, so a pair's gradient and Hessian are
// those above restricted to its surface points (rows and columns of the obstacle's points dropped).
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <array>
#include <cstdint>
#include <functional>
#include <unordered_set>
#include <limits>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/summary.hpp"
#include "fem/elements.hpp"
#include "fem/model.hpp"
#include "lhm/head_model.hpp"

namespace softdeca::fem::contact {

/// Squared distance s of a pair of simplices with its gradient and Hessian in the 12 coordinates
/// of its 4 points (node-major): point-triangle x = (p, t0, t1, t2), edge-edge x = (a0, a1, b0, b1).
///
/// Both are s(x) = min_lambda |r(x, lambda)|^2, r = sum_k w_k(lambda) x_k with weights affine in
/// the free parameters lambda of the closest feature (w = w0 + B lambda; a point-face pair has 2,
/// a point-edge pair 1, a point-point pair 0). At the minimiser (envelope theorem, implicit
/// function theorem for dlambda/dx):
///   ds/dx_k = 2 w_k r
///   d2s/dx2 = 2 (w w^T) (x) I3 - F M^-1 F^T,   M = 2 E^T E,  E = [e_i] with e_i = sum_k B_ki x_k,
///   F_(k c),i = 2 (B_ki r_c + w_k e_ic).
struct PairDistance {
  double s = 0.0;
  Vec12 grad = Vec12::Zero();
  Mat12 hess = Mat12::Zero();
};
PairDistance point_triangle_distance(const Vec12& x, bool hessian);
PairDistance edge_edge_distance(const Vec12& x, bool hessian);
/// sin^2 of the angle between the edges (a0, a1) and (b0, b1) of x.
double edge_sin2(const Vec12& x);

/// b(s), b'(s), b''(s) of the barrier above (0 for s >= s_hat, inf for s <= 0).
struct BarrierValue {
  double b = 0.0, d1 = 0.0, d2 = 0.0;
};
BarrierValue barrier(double s, double s_hat, double kappa);

/// Additive CCD (Li et al. 2021, "Codimensional IPC", Alg. 1) of a pair moving linearly from x by
/// dx over t in [0, t_max]: the largest t it certifies such that the distance stays above
/// `gap_fraction` of its start value. With the mean step removed, l = max |dx| over the first
/// simplex + max over the second bounds how fast the distance can fall, so each advance by
/// 0.9 d / l (re-measuring d) is safe.
double additive_ccd(const Vec12& x, const Vec12& dx, bool edge_edge, double t_max, double gap_fraction = 0.1);

/// The symmetric H with negative eigenvalues clamped to 0.
Mat12 project_psd(const Mat12& H);

/// A skin sub-surface in the tets: faces (local vertex ids), its skin vertices and embedding.
struct ContactSurface {
  std::vector<int> skin_vertices;  ///< #P skin vertex ids
  RowMatX3i faces;                 ///< #F by 3, indices into skin_vertices
  std::vector<std::array<int, 2>> edges;  ///< unique edges of faces
  std::vector<int> nodes;          ///< model nodes of the embedding tets (sorted)
  std::vector<std::array<int, 4>> vertex_node;  ///< #P: indices into nodes
  std::vector<std::array<double, 4>> vertex_bary;  ///< #P: the barycentrics
  std::vector<int> vertex_tet;     ///< #P: the embedding tet
  std::vector<int> vertex_side;    ///< #P: +1 upper lip, -1 lower lip, 0 else (sign of its tet's lip_side sum)
  std::vector<int> vertex_group;   ///< #P: the piece (0 lips, 1 left eyelids, 2 right eyelids); empty: all 0
  RowMatX3d rest_offset;           ///< #P by 3: S_v - sum_k b_vk X_{n_vk}
};

/// The surface of skin faces `faces` (indices into skin.F) embedded in `mesh` by `embedding`.
ContactSurface make_contact_surface(const TriMesh& skin, const std::vector<int>& faces,
                                    const Eigen::VectorXi& embedding_tet,
                                    const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& embedding_bary,
                                    const TetMesh& mesh, const Eigen::VectorXi& lip_side = Eigen::VectorXi());

/// Skin faces (indices into head.skin.F) whose three vertices lie in the face region "lips": the
/// contact surface of effect "contact" (effects/contact.cpp).
std::vector<int> lip_faces(const lhm::HeadModel& head);
/// Skin faces whose three vertices lie, for either eye, within 2.25 r of the eyeball's centre
/// (head.eyes split at x = 0; c the mean of its vertices, r their mean distance to c): the lids,
/// their slit, the socket lining behind them and the crease below the brow; with [contact]
/// eyelids = true part of the contact surface. `left`: per face, 1 for the subject's left eye
/// (+X). None without both eyeballs. (The template's lower_lid landmarks lie in the socket, 30 mm
/// behind the upper ones, so the lids' landmarks do not bound them.)
std::vector<int> eyelid_faces(const lhm::HeadModel& head, std::vector<char>* left = nullptr);

/// Intersecting pairs among the faces `faces` (indices into F) of the mesh (V, F), by CGAL
/// (lhm::count_self_intersections on the sub-mesh).
int count_face_self_intersections(const RowMatX3d& V, const RowMatX3i& F, const std::vector<int>& faces);

/// Removes the self-intersections that a detail layer adds to an intersection-free skin:
/// `embedded` (#S by 3, intersection-free on `faces`), `skin` = embedded + detail (#S by 3). While
/// some pair of `faces` (indices into F) intersects in `skin` (CGAL), the detail of the vertices
/// of the intersecting faces is halved, after 6 halvings set to 0; after 12 passes the detail of
/// every vertex of `faces` is 0 (skin = embedded there). Returns the vertices whose detail was
/// reduced, *passes the passes run.
int remove_detail_intersections(const RowMatX3d& embedded, RowMatX3d& skin, const RowMatX3i& F,
                                const std::vector<int>& faces, int* passes);

/// A partial warm start with contact: the largest fraction t of the start displacement u (3#N,
/// every node of `mesh`, node-major) whose straight path from rest, X -> X + t u, the term's step
/// bound (additive CCD) certifies free of crossings, halved while `admissible(t, t u)` is false
/// (a crossing among the pairs the barrier leaves out, an inverted tet; at most `halvings`
/// times). Returns t (< 0: none admissible) and sets *start = t u. The same on every rank (the
/// inputs are; the term's counters count the bound as a limited step).
double crossing_free_fraction(NodeSetTerm& term, const TetMesh& mesh, const Eigen::VectorXd& u,
                              const std::function<bool(double, const Eigen::VectorXd&)>& admissible, int halvings,
                              Eigen::VectorXd* start);

/// The barrier and step bound on a ContactSurface as the model's node-set term.
class ContactTerm : public NodeSetTerm {
 public:
  explicit ContactTerm(ContactSurface surface);
  void set_parameters(double dhat_mm, double kappa);
  double dhat() const { return dhat_; }
  /// Which groups of ContactSurface::vertex_group take part (default: group 0 only); pairs of
  /// the others are skipped everywhere (barrier, step bound, state_problem).
  void set_active_groups(const std::vector<bool>& active);
  int num_groups() const { return num_groups_; }
  /// Model nodes whose positions a load step prescribes (skull-wrap nodes): a change of theirs
  /// between evaluations is a jump that evaluate() certifies by CCD (see above). Nodes not in
  /// the term are ignored.
  void set_prescribed_nodes(const std::vector<int>& model_nodes);
  /// Forget the reference state: the next evaluation starts a new path (a new solve or start).
  void reset_reference();
  /// Pairs closer than dhat at the rest positions x_rest (3 #nodes) are left out from now on,
  /// except pairs across the lips (an upper-lip point against a lower-lip one): neighbours on one
  /// side (a vertex and a face of its 2-ring), which a rest state must not push apart. Returns
  /// their number.
  int exclude_rest_pairs(const Eigen::VectorXd& x_rest);
  /// Off: the pair Hessians as they are (the finite-difference tests); on by default.
  void set_project_psd(bool on) { project_psd_ = on; }
  /// A rigid obstacle: faces F (#O by 3) over its vertices V (#Q by 3, mm, their current
  /// positions). Replaces any earlier one; its pairs are never left out (another body).
  void set_obstacle(const RowMatX3d& V, const RowMatX3i& F);
  /// New positions of the obstacle's vertices (#Q by 3), e.g. the lower teeth at a load step.
  void move_obstacle(const RowMatX3d& V);
  /// The obstacle at its current positions (empty without one).
  TriMesh obstacle_mesh() const;

  const std::vector<int>& nodes() const override { return surface_.nodes; }
  /// Every pair of nodes of one group: any two surface points of a group may come close.
  std::vector<std::pair<int, int>> coupled_pairs() const override;
  bool evaluate(const Eigen::VectorXd& x, double* E, Eigen::VectorXd* g,
                std::vector<Eigen::Triplet<double>>* H) override;
  /// min over the pairs whose boxes swept over the step (grown by dhat / 10) meet of their ACCD
  /// bound; the other pairs stay more than dhat / 10 apart along the whole step (each primitive
  /// stays inside its swept box).
  double step_bound(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) override;
  /// The CCD bound of the straight path from the surface positions y to y + dy together with the
  /// obstacle from z to z + dz (#Q by 3; empty: it holds still): the pairs' smallest.
  double path_bound(const RowMatX3d& y, const RowMatX3d& dy, const RowMatX3d& z, const RowMatX3d& dz);
  /// "contact surface self-intersects (n face pairs)" (CGAL, lhm::count_self_intersections);
  /// with an obstacle, of the surface and the obstacle together ("... or meets the obstacle").
  std::string state_problem(const Eigen::VectorXd& x) override;

  /// Surface vertex positions y (#P by 3) from the node positions x (3 #nodes).
  RowMatX3d surface_positions(const Eigen::VectorXd& x) const;
  /// The surface as a triangle mesh at node positions x.
  TriMesh surface_mesh(const Eigen::VectorXd& x) const;
  const ContactSurface& surface() const { return surface_; }

  /// Counters since construction (summary.json): evaluations, active pairs of the last one and
  /// the most seen, smallest distance seen (mm), step bounds < 1 returned and their smallest.
  Json report() const;


 private:
  struct Pair {
    bool edge_edge;
    // Points (p, t0, t1, t2) or (a0, a1, b0, b1): surface vertices 0..#P-1, then the obstacle's
    // vertices #P.. (#P + j: obstacle vertex j).
    std::array<int, 4> v;
  };
  /// Pairs of primitives whose boxes, inflated by `radius`, overlap (CGAL box_intersection_d).
  /// y and dy: #P + #Q rows (all_positions).
  std::vector<Pair> candidates(const RowMatX3d& y, const RowMatX3d* dy, double radius) const;
  Vec12 pair_coordinates(const RowMatX3d& y, const Pair& p) const;
  /// The surface positions y (#P by 3) followed by the obstacle's (#Q by 3).
  RowMatX3d all_positions(const RowMatX3d& y) const;
  bool is_obstacle(int v) const { return v >= static_cast<int>(surface_.skin_vertices.size()); }
  bool touches_obstacle(const Pair& p) const;
  int group(int v) const { return is_obstacle(v) || surface_.vertex_group.empty() ? 0 : surface_.vertex_group[v]; }
  /// The pair's four points are of one active group (an obstacle point counts as group 0).
  bool in_active_group(const Pair& p) const;

  /// Whether pair p is left out: its four points in one tet (the tet's affine map keeps them
  /// apart while det F > 0), or close at rest (exclude_rest_pairs).
  bool excluded(const Pair& p) const;
  static std::uint64_t pair_key(const Pair& p);

  ContactSurface surface_;
  // The surface's faces and edges, then the obstacle's (vertex ids as in Pair::v).
  RowMatX3i all_faces_;
  std::vector<std::array<int, 2>> all_edges_;
  RowMatX3d obstacle_V_;  // #Q by 3, current positions
  RowMatX3i obstacle_F_;  // #O by 3, obstacle vertex ids
  int num_groups_ = 1;
  std::vector<bool> active_groups_{true};
  std::vector<int> dense_index_;  // per term node: its row block in evaluate's dense Hessian (-1: no active group)
  int dense_nodes_ = 0;
  std::unordered_set<std::uint64_t> rest_excluded_;
  Eigen::VectorXd cached_x_;  // the positions of the last broad phase and its pairs
  double cached_dhat_ = 0.0;
  std::vector<Pair> cached_pairs_;
  double dhat_ = 0.5, kappa_ = 1e-3;
  bool project_psd_ = true;
  long evaluations_ = 0;
  int last_active_ = 0, max_active_ = 0;
  double min_distance_ = std::numeric_limits<double>::infinity();
  long limited_steps_ = 0;
  double min_step_ = 1.0;
  int max_active_obstacle_ = 0;  // of the pairs with the obstacle
  std::vector<int> prescribed_local_;  // term node indices of the prescribed nodes
  Eigen::VectorXd reference_x_;        // the last admissible evaluation's nodes (empty: none)
  RowMatX3d reference_obstacle_;       // and its obstacle positions
  bool reference_solver_state_ = false;  // it asked for a gradient or Hessian (a solver's iterate)
  Eigen::VectorXd poison_x_;           // the state of the last rejected jump (empty: none since)
  RowMatX3d poison_obstacle_;
  long jumps_checked_ = 0, jumps_rejected_ = 0;
  double min_jump_fraction_ = 1.0;
  double min_obstacle_distance_ = std::numeric_limits<double>::infinity();
};

}  // namespace softdeca::fem::contact
