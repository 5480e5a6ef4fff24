// Contact (fem/contact.hpp, effect "contact"): the pair distances' gradients and Hessians and the
// barrier against finite differences, the additive CCD bound (no crossing inside it), the
// assembler's node-set term (energy, gradient, Hessian on both Hessian paths against finite
// differences, its matrix pattern preallocated), and a solve of two blocks pressed together:
// with the barrier the skin patches embedded in them stay apart (and the step limit shortens
// Newton steps), without it they pass through each other; the same with one patch a rigid
// obstacle (the teeth of effect contact).
#include <gtest/gtest.h>
#include <petscsys.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "fem/contact.hpp"
#include "fem/effects/effect.hpp"
#include "fem/jaw.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem_test_util.hpp"
#include "lhm/mouth_cut.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;
using namespace softdeca::fem::contact;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

Vec12 random_pair(std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Vec12 x;
  for (int i = 0; i < 12; ++i) x[i] = U(rng);
  x.head<3>() *= spread;  // the first point: from near the second simplex to far beyond it
  return x;
}

/// Checks s's gradient by central differences of s and its Hessian by those of the gradient.
void expect_derivatives(const Vec12& x, bool edge_edge) {
  auto eval = [&](const Vec12& y) { return edge_edge ? edge_edge_distance(y, true) : point_triangle_distance(y, true); };
  const PairDistance d = eval(x);
  const double h = 1e-6;
  Mat12 Hfd;
  Vec12 gfd;
  for (int i = 0; i < 12; ++i) {
    Vec12 xp = x, xm = x;
    xp[i] += h, xm[i] -= h;
    const PairDistance p = eval(xp), m = eval(xm);
    gfd[i] = (p.s - m.s) / (2 * h);
    Hfd.col(i) = (p.grad - m.grad) / (2 * h);
  }
  EXPECT_LT((gfd - d.grad).norm(), 1e-6 * (1.0 + d.grad.norm())) << (edge_edge ? "edge-edge" : "point-triangle");
  EXPECT_LT((Hfd - d.hess).norm(), 1e-5 * (1.0 + d.hess.norm())) << (edge_edge ? "edge-edge" : "point-triangle");
}

/// Brute-force squared distance between the pair's simplices on a parameter grid (upper bound).
double sampled_distance(const Vec12& x, bool edge_edge) {
  double best = std::numeric_limits<double>::infinity();
  const int n = 200;
  auto P = [&](int k) { return Eigen::Vector3d(x.segment<3>(3 * k)); };
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double a = double(i) / n, b = double(j) / n;
      Eigen::Vector3d r;
      if (edge_edge) r = (1 - a) * P(0) + a * P(1) - (1 - b) * P(2) - b * P(3);
      else if (a + b <= 1) r = P(0) - ((1 - a - b) * P(1) + a * P(2) + b * P(3));
      else continue;
      best = std::min(best, r.squaredNorm());
    }
  return best;
}

}  // namespace

TEST(ContactDistance, GradientAndHessianMatchFiniteDifferencesOnEveryFeature) {
  // Each closest feature once by construction: triangle (0,0,0), (1,0,0), (0,1,0) with the point
  // above its face, beyond an edge, beyond a vertex; edges crossing inside, at one end, at both.
  auto pair = [](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c, Eigen::Vector3d d) {
    Vec12 x;
    x << a, b, c, d;
    return x;
  };
  const Eigen::Vector3d t0(0, 0, 0), t1(1, 0, 0.1), t2(0, 1, -0.1);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.3, 0.2, 0.4), Eigen::Vector3d(0.7, 0.7, 0.3),
                                   Eigen::Vector3d(-0.5, -0.4, 0.2)}) {
    const Vec12 x = pair(p, t0, t1, t2);
    EXPECT_NEAR(point_triangle_distance(x, false).s, sampled_distance(x, false), 1e-4);
    expect_derivatives(x, false);
  }
  for (double shift : {0.5, 1.3, -0.4}) {
    const Vec12 x = pair({shift, -1, 0.3}, {shift + 0.2, 1, 0.4}, {-1, 0.1, 0}, {1, -0.2, 0.1});
    EXPECT_NEAR(edge_edge_distance(x, false).s, sampled_distance(x, true), 1e-4);
    expect_derivatives(x, true);
  }
  std::mt19937 rng(7);
  for (int trial = 0; trial < 400; ++trial) {
    const bool ee = trial % 2 == 1;
    const Vec12 x = random_pair(rng, trial % 4 < 2 ? 0.5 : 3.0);
    if (ee && edge_sin2(x) < 1e-3) continue;
    const PairDistance d = ee ? edge_edge_distance(x, false) : point_triangle_distance(x, false);
    EXPECT_LE(d.s, sampled_distance(x, ee) + 1e-12);
    expect_derivatives(x, ee);
  }
}

TEST(ContactBarrier, DerivativesMatchFiniteDifferencesAndVanishAtDhat) {
  const double s_hat = 0.25, kappa = 2.0, h = 1e-7;
  for (double s : {0.01, 0.05, 0.1, 0.2, 0.249}) {
    const BarrierValue b = barrier(s, s_hat, kappa), p = barrier(s + h, s_hat, kappa), m = barrier(s - h, s_hat, kappa);
    EXPECT_GT(b.b, 0.0);
    EXPECT_LT(b.d1, 0.0);  // repulsive
    EXPECT_GT(b.d2, 0.0);
    EXPECT_NEAR((p.b - m.b) / (2 * h), b.d1, 1e-6 * std::abs(b.d1) + 1e-9);
    EXPECT_NEAR((p.d1 - m.d1) / (2 * h), b.d2, 1e-5 * std::abs(b.d2) + 1e-9);
  }
  const BarrierValue at = barrier(s_hat * (1 - 1e-9), s_hat, kappa);
  EXPECT_NEAR(at.b, 0.0, 1e-15);
  EXPECT_NEAR(at.d1, 0.0, 1e-8);
  EXPECT_EQ(barrier(s_hat, s_hat, kappa).b, 0.0);
  EXPECT_TRUE(std::isinf(barrier(0.0, s_hat, kappa).b));
}

TEST(ContactCcd, BoundKeepsEveryPairApartAlongTheStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int limited = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const bool ee = trial % 2 == 1;
    const Vec12 x = random_pair(rng, 2.0);
    if (ee && edge_sin2(x) < 1e-3) continue;
    // A step that carries the first simplex through the second: towards and past it.
    Vec12 dx = Vec12::Zero();
    const Eigen::Vector3d c2 = ee ? Eigen::Vector3d(0.5 * (x.segment<3>(6) + x.segment<3>(9)))
                                  : Eigen::Vector3d((x.segment<3>(3) + x.segment<3>(6) + x.segment<3>(9)) / 3);
    const Eigen::Vector3d c1 = ee ? Eigen::Vector3d(0.5 * (x.segment<3>(0) + x.segment<3>(3))) : Eigen::Vector3d(x.head<3>());
    const Eigen::Vector3d through = 2.0 * (c2 - c1);
    for (int k = 0; k < (ee ? 2 : 1); ++k) dx.segment<3>(3 * k) = through + 0.1 * Eigen::Vector3d(U(rng), U(rng), U(rng));
    const double t = additive_ccd(x, dx, ee, 1.0);
    EXPECT_GT(t, 0.0);
    EXPECT_LE(t, 1.0);
    limited += t < 1.0;
    const double d0 = std::sqrt(ee ? edge_edge_distance(x, false).s : point_triangle_distance(x, false).s);
    for (int i = 1; i <= 100; ++i) {
      const Vec12 y = x + (t * i / 100.0) * dx;
      const double d = std::sqrt(ee ? edge_edge_distance(y, false).s : point_triangle_distance(y, false).s);
      ASSERT_GT(d, 0.09 * d0) << "trial " << trial << " at " << t * i / 100.0;
    }
  }
  EXPECT_GT(limited, 50);  // most of these steps would pass through: they are limited
}

namespace {

/// Two blocks 1 x 1 x 1 (4 x 4 x 4 cells) on top of each other with a gap, A at z in [0, 1] and
/// B at z in [1.2, 2.2]; a 5 x 5 skin patch inside each near the gap, A's at z = 0.95 and B's at
/// z = 0.95 + gap, embedded in their blocks. `contact` adds the barrier on both patches; with
/// `a_is_obstacle` the barrier's surface is B's patch alone and A's patch, at its rest positions,
/// is the term's rigid obstacle (ContactTerm::set_obstacle). With `groups` (the eyelids' layout,
/// effects/contact.cpp) a third patch C lies deep in A at z = 0.3 as group 0 (the lips: switched
/// off), A's and B's patches are group 1 (one eye's upper and lower lid), or A's 1 and B's 2 with
/// `split_groups` (pieces that must never pair).
struct TwoBlocks {
  ElasticModel model;
  std::shared_ptr<ContactTerm> term;
  std::vector<int> bottom_nodes, top_nodes;  // A's z = 0 face, B's z = 2.2 face
  int patch_vertices = 0;
  bool a_is_obstacle = false;
  TwoBlocks(double patch_gap, bool contact, double dhat, bool obstacle = false, bool groups = false,
            bool split_groups = false)
      : a_is_obstacle(obstacle) {
    FemMesh a = box_mesh({1, 1, 1}, {4, 4, 4});
    TetMesh m = a.mesh;
    const int nA = m.num_nodes(), tA = m.num_tets();
    m.V.conservativeResize(2 * nA, 3);
    m.T.conservativeResize(2 * tA, 4);
    for (int n = 0; n < nA; ++n) m.V.row(nA + n) = a.mesh.V.row(n) + Eigen::RowVector3d(0, 0, 1.2);
    for (int t = 0; t < tA; ++t) m.T.row(tA + t) = a.mesh.T.row(t).array() + nA;
    FemMesh both;
    both.mesh = m;
    model = test::model_of(both, test::material("stable-neo-hookean", 100.0, 0.4));
    for (int n = 0; n < 2 * nA; ++n) {
      if (std::abs(m.V(n, 2)) < 1e-12) bottom_nodes.push_back(n);
      if (std::abs(m.V(n, 2) - 2.2) < 1e-12) top_nodes.push_back(n);
    }
    DirichletSet fixed{"bottom", {}}, pushed{"top", {}};
    for (int n : bottom_nodes)
      for (int k = 0; k < 3; ++k) fixed.dofs.push_back(3 * n + k);
    for (int n : top_nodes)
      for (int k = 0; k < 3; ++k) pushed.dofs.push_back(3 * n + k);
    model.dirichlet = {fixed, pushed};
    // The patches: 5 x 5 vertices over [0.2, 0.8]^2 (B's shifted by 0.03 so no vertex faces a vertex).
    TriMesh skin;
    const int k = 5, patches = groups ? 3 : 2;
    skin.V.resize(patches * k * k, 3);
    for (int p = 0; p < patches; ++p)
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j)
          skin.V.row(p * k * k + i * k + j) << 0.2 + 0.15 * i + 0.03 * p, 0.2 + 0.15 * j + 0.03 * p,
              p < 2 ? 0.95 + p * patch_gap : 0.3;
    std::vector<Eigen::Vector3i> faces;
    for (int p = 0; p < patches; ++p)
      for (int i = 0; i + 1 < k; ++i)
        for (int j = 0; j + 1 < k; ++j) {
          const int v = p * k * k + i * k + j;
          faces.push_back({v, v + k, v + k + 1});
          faces.push_back({v, v + k + 1, v + 1});
        }
    skin.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
    for (size_t f = 0; f < faces.size(); ++f) skin.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
    patch_vertices = k * k;
    // Embedding: the tet of the vertex's block containing it.
    Eigen::VectorXi tet(skin.V.rows());
    Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> bary(skin.V.rows(), 4);
    for (Eigen::Index v = 0; v < skin.V.rows(); ++v) {
      double best = -1e9;
      for (int t = 0; t < m.num_tets(); ++t) {
        Eigen::Matrix3d D;
        for (int c = 0; c < 3; ++c) D.col(c) = (m.V.row(m.T(t, c + 1)) - m.V.row(m.T(t, 0))).transpose();
        const Eigen::Vector3d l = D.inverse() * (skin.V.row(v) - m.V.row(m.T(t, 0))).transpose();
        const Eigen::Vector4d b(1 - l.sum(), l[0], l[1], l[2]);
        if (b.minCoeff() > best) best = b.minCoeff(), tet[v] = t, bary.row(v) = b.transpose();
      }
    }
    const size_t half = static_cast<size_t>((k - 1) * (k - 1) * 2);  // A's faces, then B's (then C's)
    std::vector<int> surface_faces;
    for (size_t f = obstacle ? half : 0; f < faces.size(); ++f) surface_faces.push_back(static_cast<int>(f));
    ContactSurface surface = make_contact_surface(skin, surface_faces, tet, bary, m);
    if (groups) {
      for (int v : surface.skin_vertices) {
        const int patch = v / (k * k);
        surface.vertex_group.push_back(patch == 2 ? 0 : patch == 1 && split_groups ? 2 : 1);
      }
    }
    term = std::make_shared<ContactTerm>(std::move(surface));
    if (groups) {
      std::vector<bool> on(static_cast<size_t>(term->num_groups()), true);
      on[0] = false;
      term->set_active_groups(on);
    }
    if (obstacle) {
      RowMatX3i F(static_cast<Eigen::Index>(half), 3);
      for (size_t f = 0; f < half; ++f) F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
      term->set_obstacle(skin.V.topRows(k * k), F);
    }
    term->set_parameters(dhat, 1e-3);
    if (contact) model.node_term = term;
  }
  /// The term's node positions at displacement u (model order).
  Eigen::VectorXd term_positions(const Eigen::VectorXd& u) const {
    Eigen::VectorXd x(3 * term->nodes().size());
    for (size_t i = 0; i < term->nodes().size(); ++i)
      x.segment<3>(3 * i) = model.mesh.V.row(term->nodes()[i]).transpose() + u.segment<3>(3 * term->nodes()[i]);
    return x;
  }
  /// z of the centre vertices of patch A and B at displacement u.
  std::pair<double, double> centre_heights(const Eigen::VectorXd& u) const {
    const RowMatX3d y = term->surface_positions(term_positions(u));
    double za = 0, zb = 0;
    const int centre = 2 * 5 + 2;
    if (a_is_obstacle) za = term->obstacle_mesh().V(centre, 2);
    for (Eigen::Index v = 0; v < y.rows(); ++v) {
      if (term->surface().skin_vertices[v] == centre) za = y(v, 2);
      if (term->surface().skin_vertices[v] == patch_vertices + centre) zb = y(v, 2);
    }
    return {za, zb};
  }
};

}  // namespace

namespace {

void expect_assembler_derivatives(bool obstacle, bool groups = false) {
  SCOPED_TRACE(obstacle ? "B's patch against A's as a rigid obstacle"
                        : groups ? "both patches one group, a third patch in a group switched off" : "both patches embedded");
  // Patches 0.3 apart with dhat 0.4: every vertex of one patch is in a pair with the other.
  TwoBlocks b(0.3, true, 0.4, obstacle, groups);
  b.term->set_project_psd(false);  // compare the exact Hessian
  ElasticModel& model = b.model;
  const int n = model.num_dofs();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.03, 0.03);
  Eigen::VectorXd u(n), v(n);
  std::vector<char> fixed(n, 0);
  for (const auto& s : model.dirichlet)
    for (int d : s.dofs) fixed[d] = 1;
  for (int d = 0; d < n; ++d) u[d] = fixed[d] ? 0.0 : U(rng), v[d] = fixed[d] ? 0.0 : U(rng);
  Assembler a(model, PETSC_COMM_SELF);  // the pattern holds the term's blocks: no new nonzero below
  const double h = 1e-6;
  VecHandle x = a.create_vector(), xp = a.create_vector(), xm = a.create_vector(), vv = a.create_vector();
  VecHandle g = a.create_vector(), gp = a.create_vector(), gm = a.create_vector(), Hv = a.create_vector();
  a.scatter(u, x), a.scatter(u + h * v, xp), a.scatter(u - h * v, xm), a.scatter(v, vv);
  double E = 0, Ep = 0, Em = 0;
  ASSERT_TRUE(a.energy(x, &E) && a.energy(xp, &Ep) && a.energy(xm, &Em));
  // The barrier is on: the energy exceeds the elastic one by the term's own value.
  const Json rep = b.term->report();
  EXPECT_GT(rep["active_pairs_last"].get<int>(), 40);
  ElasticModel plain = model;
  plain.node_term = nullptr;
  Assembler a0(plain, PETSC_COMM_SELF);
  VecHandle x0 = a0.create_vector();
  a0.scatter(u, x0);
  double E0 = 0;
  ASSERT_TRUE(a0.energy(x0, &E0));
  EXPECT_GT(E - E0, 1e-6);
  ASSERT_TRUE(a.gradient(x, g));
  const double fd = (Ep - Em) / (2 * h), exact = a.gather(g).dot(v);
  EXPECT_NEAR(fd, exact, 1e-6 * std::abs(exact));
  ASSERT_TRUE(a.gradient(xp, gp) && a.gradient(xm, gm));
  const Eigen::VectorXd Hfd = (a.gather(gp) - a.gather(gm)) / (2 * h);
  for (int pass = 0; pass < 2; ++pass) {  // first MatSetValues, then the CSR fast path
    ASSERT_TRUE(a.hessian(x, a.matrix()));
    MatMult(a.matrix(), vv, Hv);
    Eigen::VectorXd Hx = a.gather(Hv);
    for (int d = 0; d < n; ++d)
      if (fixed[d]) Hx[d] = 0.0;
    EXPECT_LT((Hx - Hfd).norm(), 1e-5 * Hfd.norm()) << "pass " << pass;
  }
  // The rest state of the patches is admissible (no self-intersection).
  a.scatter(Eigen::VectorXd::Zero(n), x);
  EXPECT_EQ(a.node_term_state_problem(x), "");
  if (obstacle) EXPECT_GT(b.term->report()["obstacle"]["active_pairs_max"].get<int>(), 40);
}

}  // namespace

TEST(ContactTerm, AssemblerEnergyGradientAndHessianMatchFiniteDifferencesOnBothPaths) {
  expect_assembler_derivatives(false);
}

TEST(ContactTerm, ObstacleTermMatchesFiniteDifferencesOnBothPaths) { expect_assembler_derivatives(true); }

// The eyelids' layout (effects/contact.cpp): the upper and the lower lid of one eye as one group
// of the surface beside a group switched off (the lips in a scene without them would be group 0;
// here C, whose nodes stay in the term's pattern but out of its dense Hessian).
TEST(ContactTerm, GroupTermMatchesFiniteDifferencesOnBothPaths) { expect_assembler_derivatives(false, true); }

TEST(ContactTerm, PiecesOfDifferentGroupsNeverPair) {
  // E and active pairs of a term at rest with the groups `on`.
  const auto at_rest = [](TwoBlocks& b, const std::vector<bool>& on) {
    b.term->set_active_groups(on);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * b.term->nodes().size());
    double E = 0;
    EXPECT_TRUE(b.term->evaluate(b.term_positions(Eigen::VectorXd::Zero(b.model.num_dofs())), &E, &g, nullptr));
    return std::make_pair(E, b.term->report()["active_pairs_last"].get<int>());
  };
  // A's patch group 1, B's group 2 (the left and the right eye), 0.3 apart with dhat 0.4: the
  // term is the sum of each patch's own pairs (neighbours within a patch), none across.
  TwoBlocks split(0.3, true, 0.4, false, true, true);
  const auto both = at_rest(split, {false, true, true});
  const auto a_only = at_rest(split, {false, true, false});
  const auto b_only = at_rest(split, {false, false, true});
  EXPECT_NEAR(both.first, a_only.first + b_only.first, 1e-12 * both.first);
  EXPECT_EQ(both.second, a_only.second + b_only.second);
  // One group (the lids of one eye): the pairs across the patches add to them; switched off, none.
  TwoBlocks one(0.3, true, 0.4, false, true);
  const auto joined = at_rest(one, {false, true});
  EXPECT_GT(joined.second, both.second + 40);
  EXPECT_GT(joined.first, both.first);
  EXPECT_EQ(at_rest(one, {false, false}).first, 0.0);
  one.term->set_active_groups({false, true});
  // The pattern couples only nodes of one group: C's nodes (group 0) with none of A's or B's.
  const auto pairs = one.term->coupled_pairs();
  const size_t n = one.term->nodes().size();
  EXPECT_LT(pairs.size(), n * (n + 1) / 2);
}

TEST(ContactTerm, PressedBlockStopsAtARigidObstacle) {
  // B pushed down by 0.5: its patch would end 0.2 below A's; with A's patch as the obstacle it
  // stays above it, within dhat, and meeting it is no admissible state.
  TwoBlocks b(0.3, true, 0.1, true);
  Eigen::VectorXd push = Eigen::VectorXd::Zero(b.model.num_dofs());
  for (int n : b.top_nodes) push[3 * n + 2] = -0.5;
  NonlinearSolver solver(b.model, PETSC_COMM_SELF);
  SolveControls c;
  c.linear_solver = "cholmod";
  const SolveStats st = solver.solve(ScaledLoads{push, {}}, c);
  ASSERT_TRUE(st.converged) << st.snes_reason;
  const Eigen::VectorXd u = solver.assembler().gather(solver.displacement());
  const auto [za, zb] = b.centre_heights(u);
  const Json rep = b.term->report();
  std::printf("obstacle: centre gap %.4f mm, %d Newton its, step_limited %d, %s\n", zb - za, st.newton_iterations,
              st.step_limited, rep.dump().c_str());
  EXPECT_DOUBLE_EQ(za, 0.95) << "the obstacle does not move";
  EXPECT_GT(zb - za, 0.0);
  EXPECT_LT(zb - za, 0.1);
  EXPECT_GT(st.step_limited, 0);
  EXPECT_GT(rep["obstacle"]["active_pairs_max"].get<int>(), 0);
  EXPECT_EQ(b.term->state_problem(b.term_positions(u)), "");
  // Tilted through B's patch (dz = 0.5 (x - 0.5): from -0.15 to +0.15), the obstacle meets the
  // surface; back at rest it does not.
  const RowMatX3d V = b.term->obstacle_mesh().V;
  double E_rest = 0, E = 0;
  ASSERT_TRUE(b.term->evaluate(b.term_positions(u), &E_rest, nullptr, nullptr));
  RowMatX3d tilted = V;
  tilted.col(2) += 0.5 * (V.col(0).array() - 0.5).matrix();
  b.term->move_obstacle(tilted);
  EXPECT_NE(b.term->state_problem(b.term_positions(u)).find("meets the obstacle"), std::string::npos);
  b.term->evaluate(b.term_positions(u), &E, nullptr, nullptr);
  EXPECT_NE(E, E_rest) << "a moved obstacle is a new broad phase, not the cached one";
  b.term->move_obstacle(V);
  EXPECT_EQ(b.term->state_problem(b.term_positions(u)), "");
}

TEST(ContactTerm, PressedBlocksKeepTheirPatchesApartOnlyWithContact) {
  for (bool contact : {false, true}) {
    TwoBlocks b(0.3, contact, 0.1);
    Eigen::VectorXd push = Eigen::VectorXd::Zero(b.model.num_dofs());
    for (int n : b.top_nodes) push[3 * n + 2] = -0.5;  // B's patch would end 0.2 below A's
    ScaledLoads loads{push, {}};
    NonlinearSolver solver(b.model, PETSC_COMM_SELF);
    SolveControls c;
    c.linear_solver = "cholmod";
    const SolveStats st = solver.solve(loads, c);
    ASSERT_TRUE(st.converged) << st.snes_reason;
    const Eigen::VectorXd u = solver.assembler().gather(solver.displacement());
    const auto [za, zb] = b.centre_heights(u);
    std::printf("contact %d: centre gap %.4f mm, %d Newton its, %d load steps, step_limited %d, %s\n", contact, zb - za,
                st.newton_iterations, st.load_steps, st.step_limited, b.term->report().dump().c_str());
    if (contact) {
      EXPECT_GT(zb - za, 0.0) << "B's patch stays above A's";
      EXPECT_LT(zb - za, 0.1) << "within dhat: the barrier carries the load";
      EXPECT_EQ(b.term->state_problem(b.term_positions(u)), "");
      EXPECT_GT(st.step_limited, 0) << "the step limit shortened some step";
    } else {
      EXPECT_LT(zb - za, -0.15) << "without contact B's patch passes through A's";
      EXPECT_EQ(st.step_limited, -1);
    }
  }
}

TEST(ContactTerm, CrossingFreeFractionOfAStartStopsBeforeThePatchesMeet) {
  // B tilted down, dz = -0.5 x (patches 0.3 apart, A's up to x = 0.8): the straight path makes
  // them meet at t = 0.3 / 0.4 = 0.75 and ends with B's patch through A's.
  TwoBlocks b(0.3, true, 0.1);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(b.model.num_dofs());
  for (int n = b.model.mesh.num_nodes() / 2; n < b.model.mesh.num_nodes(); ++n) u[3 * n + 2] = -0.5 * b.model.mesh.V(n, 0);
  ASSERT_NE(b.term->state_problem(b.term_positions(u)), "") << "the full start crosses";
  auto no_crossing = [&](double, const Eigen::VectorXd& v) { return b.term->state_problem(b.term_positions(v)).empty(); };
  Eigen::VectorXd start;
  const double t = crossing_free_fraction(*b.term, b.model.mesh, u, no_crossing, 5, &start);
  std::printf("crossing-free fraction %.4f (the patches meet at 0.75)\n", t);
  EXPECT_GT(t, 0.3);
  EXPECT_LT(t, 0.75);
  EXPECT_LT((start - t * u).norm(), 1e-12);
  const auto [za, zb] = b.centre_heights(start);
  EXPECT_GT(zb - za, 0.0);
  // Halved while the caller refuses it: the largest t / 2^k it accepts, none if it accepts none.
  auto below_tenth = [](double s, const Eigen::VectorXd&) { return s < 0.1; };
  const double halved = crossing_free_fraction(*b.term, b.model.mesh, u, below_tenth, 5, &start);
  double expected = t;
  while (expected >= 0.1) expected *= 0.5;
  EXPECT_NEAR(halved, expected, 1e-12);
  EXPECT_LT(expected, t / 2.0);
  auto never = [](double, const Eigen::VectorXd&) { return false; };
  EXPECT_LT(crossing_free_fraction(*b.term, b.model.mesh, u, never, 5, &start), 0.0);
}

// The jaw between load steps (fem/contact.hpp "Prescribed jumps"): B's patch nodes as the
// prescribed ones. After a solver iterate (an evaluation with a gradient), a jump of those nodes
// alone through A's patch is inadmissible, and so is every later state at those values; a jump
// that stays clear is certified; a state where the free nodes moved too is a new start.
TEST(ContactTerm, PrescribedJumpThroughTheOtherPatchIsInadmissible) {
  TwoBlocks b(0.3, true, 0.1);  // patches 0.3 apart, beyond dhat: no pair active at rest
  ContactTerm& t = *b.term;
  const std::vector<int>& nodes = t.nodes();
  std::vector<int> prescribed;  // the nodes of B's block (z >= 1.2)
  for (int n : nodes)
    if (b.model.mesh.V(n, 2) > 1.1) prescribed.push_back(n);
  ASSERT_FALSE(prescribed.empty());
  t.set_prescribed_nodes(prescribed);
  const auto moved = [&](double dz, bool free_too) {
    Eigen::VectorXd x = b.term_positions(Eigen::VectorXd::Zero(b.model.num_dofs()));
    for (size_t i = 0; i < nodes.size(); ++i)
      if (b.model.mesh.V(nodes[i], 2) > 1.1) x[3 * i + 2] += dz;
      else if (free_too) x[3 * i + 2] += 1e-3;
    return x;
  };
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * nodes.size());
  double E = 0;
  ASSERT_TRUE(t.evaluate(moved(0.0, false), &E, &g, nullptr));      // the reference: a solver iterate
  EXPECT_FALSE(t.evaluate(moved(-0.6, false), &E, nullptr, nullptr));  // B's patch 0.3 below A's
  EXPECT_FALSE(t.evaluate(moved(-0.6, false), &E, &g, nullptr));       // still at those values
  EXPECT_EQ(t.report()["prescribed_jumps"]["rejected"].get<int>(), 1);
  EXPECT_TRUE(t.evaluate(moved(-0.1, false), &E, &g, nullptr));        // 0.2 apart: certified
  EXPECT_TRUE(t.evaluate(moved(-0.6, true), &E, nullptr, nullptr));    // free nodes moved: a start
  EXPECT_EQ(t.report()["prescribed_jumps"]["checked"].get<int>(), 2);
  t.reset_reference();
  EXPECT_TRUE(t.evaluate(moved(-0.6, false), &E, &g, nullptr));        // no reference: a start
}

// Effect "contact" with teeth on the template (level 3, one layer, mouth cut), jawOpen = 1: the
// lower teeth follow the same fraction f of the jaw's motion as the mandible nodes
// (HeadProblem::jaw_fraction, the partial warm start's beta0 + (1 - beta0) s; before, the teeth
// were placed at the full motion while the mandible nodes were at beta): at f = 0.5 both are
// half way, at f = 0 both at rest.
TEST(ContactEffect, LowerTeethFollowTheMandiblesFractionOfTheJawMotion) {
  lhm::TemplateOptions o;
  o.level = 3;
  o.layers = 1;
  lhm::HeadModel head = lhm::build_template(o);
  lhm::cut_mouth(head);
  ElasticModel model;
  model.mesh = head.tets.mesh;
  HeadProblem p{head, model, MPI_COMM_SELF, build_skull_constraints(head), {}, {}, {}};
  DirichletSet cranium{"cranium", {}}, mandible{"mandible", {}};
  for (int n = 0; n < model.mesh.num_nodes(); ++n) {
    const int c = p.skull.node_class[n];
    if (c == lhm::kFreeNode) continue;
    (c == lhm::kMandibleNode ? p.mandible_nodes : p.cranium_nodes).push_back(n);
    for (int k = 0; k < 3; ++k) (c == lhm::kMandibleNode ? mandible : cranium).dofs.push_back(3 * n + k);
  }
  model.dirichlet = {cranium, mandible};
  model.prescribed_u = Eigen::VectorXd::Zero(model.num_dofs());
  auto jaw = make_jaw_effect();
  auto contact = make_contact_effect();
  jaw->build(p);
  contact->build(p);
  auto* term = dynamic_cast<ContactTerm*>(model.node_term.get());
  ASSERT_NE(term, nullptr);
  HeadMaterials mat;
  mat.contact.teeth = true;
  std::array<double, 52> w{};
  w[kJawOpenIndex] = 1.0;
  const SampleSetup setup{mat, w};
  jaw->begin_sample(p, setup);
  contact->begin_sample(p, setup);
  // The mandible's prescribed values and the teeth at load step s = 1, jaw fraction f (effects in registry order).
  auto place = [&](double f, Eigen::VectorXd& u, RowMatX3d& teeth) {
    p.jaw_fraction = f;
    model.prescribed_u.setZero();
    jaw->apply(1.0, p);
    contact->apply(1.0, p);
    p.jaw_fraction = 1.0;
    u = model.prescribed_u;
    teeth = term->obstacle_mesh().V;
  };
  Eigen::VectorXd u0, u_half, u1;
  RowMatX3d rest, half, full;
  place(0.0, u0, rest);
  place(0.5, u_half, half);
  place(1.0, u1, full);
  const double teeth_motion = (full - rest).rowwise().norm().maxCoeff();
  ASSERT_GT(teeth_motion, 1.0);  // mm: jawOpen = 1 moves the lower teeth
  ASSERT_GT(u1.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT((u_half - 0.5 * u1).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(u0.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((half - rest - 0.5 * (full - rest)).rowwise().norm().maxCoeff(), 1e-9 * teeth_motion);
  // The lower teeth's motion at f is the mandible's rigid motion's: equal to x + f (m(x) - x).
  const RigidMotion m = jaw_motion(head, w, 1.0);
  const Eigen::Index first_lower = rest.rows() - 1;
  const Eigen::Vector3d x = rest.row(first_lower).transpose();
  EXPECT_LT((half.row(first_lower).transpose() - (x + 0.5 * (m.apply(x) - x))).norm(), 1e-9);
}
