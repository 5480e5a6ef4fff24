// The Newton stop test with the opt-in inversion barrier (materials/inversion_barrier.cpp): its
// reference residual is the start's without the barrier (model.hpp WithoutInversionBarrier,
// nonlinear_solver.cpp reference_residual), so a start with a nearly flat tet, whose barrier
// forces are orders of magnitude above the problem's, does not loosen the test. On a compressed
// box whose equilibrium has every tet far above J0, the barrier's solve from such a start ends
// where the solve without it does (within the solver tolerance), with the barrier-free residual
// test met.
#include <gtest/gtest.h>
#include <petscsys.h>

#include <cmath>

#include "fem/materials/registry.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

constexpr double kJ0 = 0.05;

struct Box {
  FemMesh fm = box_mesh({2, 1, 1}, {8, 4, 4}, 0.0, 3);
  MaterialPtr plain = test::material("stable-neo-hookean", 10.0, 0.45);
  ElasticModel model;
  ScaledLoads loads;
  explicit Box(bool barrier) {
    model = test::model_of(fm, barrier ? with_inversion_barrier(plain, {kJ0, 100.0}) : plain);
    test::constrain(model, fm, "xmin", -1);
    test::constrain(model, fm, "xmax", -1);
    loads.prescribed_u_full = Eigen::VectorXd::Zero(model.num_dofs());
    for (int n : fm.sets.at("xmax").nodes) loads.prescribed_u_full[3 * n] = -0.5;  // 25 % shorter
  }
};

/// The homogeneous compression with one interior node pushed 99.95 % of the way to the opposite
/// face of one of its tets (det F of that tet 5e-4 of its neighbours', below the barrier's J0 / 100, not inverted).
Eigen::VectorXd flat_tet_start(const Box& b, int* flat_tet) {
  const TetMesh& m = b.model.mesh;
  Eigen::VectorXd u(b.model.num_dofs());
  for (int n = 0; n < m.num_nodes(); ++n) u.segment<3>(3 * n) = Eigen::Vector3d(-0.25 * m.V(n, 0), 0, 0);
  // The first tet with an interior node (not on any boundary face of the box).
  auto interior = [&](int n) {
    const Eigen::RowVector3d x = m.V.row(n);
    return x(0) > 1e-9 && x(0) < 2 - 1e-9 && x(1) > 1e-9 && x(1) < 1 - 1e-9 && x(2) > 1e-9 && x(2) < 1 - 1e-9;
  };
  for (int t = 0; t < m.num_tets(); ++t)
    for (int a = 0; a < 4; ++a) {
      const int n = m.T(t, a);
      if (!interior(n)) continue;
      Eigen::Vector3d x[4];
      for (int k = 0; k < 4; ++k) x[k] = (m.V.row(m.T(t, k)).transpose() + u.segment<3>(3 * m.T(t, k)));
      // Foot of the node on the plane of its opposite face.
      const Eigen::Vector3d p0 = x[(a + 1) % 4], p1 = x[(a + 2) % 4], p2 = x[(a + 3) % 4];
      const Eigen::Vector3d normal = (p1 - p0).cross(p2 - p0).normalized();
      const double h = (x[a] - p0).dot(normal);
      u.segment<3>(3 * n) -= 0.9995 * h * normal;
      *flat_tet = t;
      return u;
    }
  ADD_FAILURE() << "no tet with an interior node";
  return u;
}

double max_node_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double d = 0.0;
  for (Eigen::Index n = 0; n < a.size() / 3; ++n) d = std::max(d, (a.segment<3>(3 * n) - b.segment<3>(3 * n)).norm());
  return d;
}

}  // namespace

TEST(InversionBarrierStop, ScopeRemovesTheBarrierAndPutsItBack) {
  Box off(false), on(true);
  EXPECT_FALSE(has_inversion_barrier(off.model));
  EXPECT_TRUE(has_inversion_barrier(on.model));
  const MaterialPtr barred = on.model.materials[0];
  {
    const WithoutInversionBarrier plain(on.model);
    EXPECT_FALSE(has_inversion_barrier(on.model));
    EXPECT_EQ(on.model.materials[0], on.plain);
  }
  EXPECT_EQ(on.model.materials[0], barred);
  {
    const WithoutInversionBarrier plain(off.model);  // nothing to remove
    EXPECT_EQ(off.model.materials[0], off.plain);
  }
  EXPECT_EQ(without_inversion_barrier(on.plain), on.plain);
}

TEST(InversionBarrierStop, FlatTetStartEndsAtTheEquilibriumWithoutTheBarrier) {
  SolveControls frame;  // a head frame's tolerance (fem/parameters.hpp kHeadFrameRtol)
  frame.rtol = 1e-5;
  SolveControls tight = frame;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;

  Box off(false), on(true);
  int flat = -1;
  const Eigen::VectorXd start = flat_tet_start(off, &flat);

  NonlinearSolver reference(off.model, PETSC_COMM_WORLD);
  const SolveStats ref = reference.solve_from(start, off.loads, tight);
  ASSERT_TRUE(ref.valid) << ref.snes_reason << " " << ref.start_note;
  ASSERT_GT(ref.min_det_F, 2 * kJ0);  // the equilibrium is one of the barrier's energy too
  const Eigen::VectorXd u_ref = reference.assembler().gather(reference.displacement());

  NonlinearSolver without(off.model, PETSC_COMM_WORLD);
  const SolveStats st_off = without.solve_from(start, off.loads, frame);
  ASSERT_TRUE(st_off.valid);
  const double error_off = max_node_distance(without.assembler().gather(without.displacement()), u_ref);

  NonlinearSolver barrier(on.model, PETSC_COMM_WORLD);
  ASSERT_EQ(barrier.start_problem(start, on.loads), "");  // admissible: the flat tet is not inverted
  // The start's residual with the barrier is far above the one without it.
  double g_on = 0.0, g_off = 0.0;
  {
    Eigen::VectorXd s = start;
    for (const auto& set : on.model.dirichlet)
      for (int d : set.dofs) s[d] = on.loads.prescribed_u_full[d];
    const VecHandle u = barrier.assembler().create_vector(), g = barrier.assembler().create_vector();
    barrier.assembler().scatter(s, u);
    ASSERT_TRUE(barrier.assembler().gradient(u, g));
    VecNorm(g, NORM_2, &g_on);
    {
      const WithoutInversionBarrier plain(on.model);
      ASSERT_TRUE(barrier.assembler().gradient(u, g));
      VecNorm(g, NORM_2, &g_off);
    }
    EXPECT_LT(barrier.assembler().min_det_F(u), kJ0);
  }
  EXPECT_GT(g_on, 20 * g_off);  // 38x here; the L4-K2 jawOpen start 5,800x
  const SolveStats st_on = barrier.solve_from(start, on.loads, frame);
  ASSERT_TRUE(st_on.valid) << st_on.snes_reason;
  EXPECT_GT(st_on.min_det_F, 2 * kJ0);
  // The stop test met is the barrier-free one: rtol times the start's residual without the barrier.
  EXPECT_LE(st_on.residual_norm, frame.rtol * g_off * (1 + 1e-12));
  const double error_on = max_node_distance(barrier.assembler().gather(barrier.displacement()), u_ref);
  std::printf("flat tet %d: start residual %.3g N with the barrier, %.3g without; end residual %.3g (off: %.3g); "
              "distance to the tight equilibrium %.3g mm (off: %.3g mm); Newton its %d (off: %d)\n",
              flat, g_on, g_off, st_on.residual_norm, st_off.residual_norm, error_on, error_off, st_on.newton_iterations,
              st_off.newton_iterations);
  // Both at the head frames' tolerance: the same distance to the equilibrium in kind.
  EXPECT_LT(error_on, std::max(10 * error_off, 1e-9));
}
