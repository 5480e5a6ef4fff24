// The same problem on a 2-rank communicator (METIS-partitioned tets, MPIAIJ) and on each rank
// alone (PETSC_COMM_SELF) must agree to solver tolerance. Registered with RANKS 2: on any other
// rank count the test fails instead of comparing a 1-rank solve with itself.
#include <gtest/gtest.h>

#include "fem/nonlinear_solver.hpp"
#include "fem/units.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

struct BarSolve {
  Eigen::VectorXd u;     ///< 3#V gathered displacement (model order)
  SolveStats stats;
  int local_tets = 0;    ///< tets this rank assembled
  int total_tets = 0;
};

// A cantilever bar (clamped at x = 0) sagging under 2 g, solved to a residual far below the
// comparison tolerance (SNES rtol 1e-11, atol 1e-14).
BarSolve solve_bar(MPI_Comm comm) {
  FemMesh fm = box_mesh({20, 10, 10}, {8, 4, 4}, 0.2, 3);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 1.0, 0.3));
  test::constrain(model, fm, "xmin", -1);
  Eigen::VectorXd f = gravity_forces(model, {0, -2 * units::kStandardGravity, 0});
  NonlinearSolver solver(model, comm);
  SolveControls c;
  c.initial_step = 0.5;
  c.rtol = 1e-11;
  c.atol = 1e-14;
  BarSolve r;
  r.stats = solver.solve(ScaledLoads{Eigen::VectorXd::Zero(model.num_dofs()), f}, c);
  r.u = solver.assembler().gather(solver.displacement());
  r.local_tets = solver.assembler().num_local_tets();
  r.total_tets = fm.mesh.num_tets();
  return r;
}
}  // namespace

TEST(Parallel, TwoRanksAgreeWithOne) {
  int size = 0;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  ASSERT_EQ(size, 2) << "fem_parallel must run on exactly 2 MPI ranks (ctest runs it under mpiexec -n 2)";
  const BarSolve par = solve_bar(PETSC_COMM_WORLD);
  const BarSolve ser = solve_bar(PETSC_COMM_SELF);
  ASSERT_TRUE(par.stats.converged) << par.stats.snes_reason;
  ASSERT_TRUE(ser.stats.converged) << ser.stats.snes_reason;
  // The 2-rank solve really was distributed: each rank assembled a proper, non-empty share.
  int tets_summed = 0;
  MPI_Allreduce(&par.local_tets, &tets_summed, 1, MPI_INT, MPI_SUM, PETSC_COMM_WORLD);
  EXPECT_EQ(tets_summed, par.total_tets);
  EXPECT_GT(par.local_tets, 0);
  EXPECT_LT(par.local_tets, par.total_tets);
  EXPECT_EQ(ser.local_tets, ser.total_tets);
  // The same answer to solver tolerance.
  EXPECT_GT(ser.u.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((par.u - ser.u).cwiseAbs().maxCoeff(), 1e-8 * ser.u.cwiseAbs().maxCoeff());
  EXPECT_NEAR(par.stats.min_det_F, ser.stats.min_det_F, 1e-8);
}

namespace {
// Gradient and Hessian of a stretched, sheared box at a deformed state, in model order: the
// gradient 3#V, the Hessian's columns for `columns` (model DOFs) through H e_j (exact: the other
// products are zeros), each 3#V.
struct Assembled {
  Eigen::VectorXd gradient;
  std::vector<Eigen::VectorXd> columns;
  int owned_nodes = 0, assembled_tets = 0;
};

Assembled assemble_box(MPI_Comm comm, const std::vector<int>& columns) {
  FemMesh fm = box_mesh({10, 8, 6}, {6, 5, 4}, 0.2, 7);
  ElasticModel model = test::model_of(fm, test::material("neo-hookean", 10.0, 0.45));
  test::constrain(model, fm, "xmin", -1);
  Assembler a(model, comm);
  Eigen::VectorXd u(model.num_dofs());
  for (int n = 0; n < fm.mesh.num_nodes(); ++n) {
    const Eigen::Vector3d X = fm.mesh.V.row(n).transpose();
    u.segment<3>(3 * n) = Eigen::Vector3d(0.3 * X.x() + 0.05 * X.y(), 0.02 * X.x() * X.z(), -0.04 * X.y());
  }
  const VecHandle uv = a.create_vector(), g = a.create_vector(), e = a.create_vector(), col = a.create_vector();
  a.scatter(u, uv);
  Assembled r;
  EXPECT_TRUE(a.gradient(uv, g));
  r.gradient = a.gather(g);
  EXPECT_TRUE(a.hessian(uv, a.matrix()));
  for (int j : columns) {
    Eigen::VectorXd unit = Eigen::VectorXd::Zero(model.num_dofs());
    unit[j] = 1.0;
    a.scatter(unit, e);
    SOFTDECA_PETSC(MatMult(a.matrix(), e, col));
    Eigen::VectorXd c = a.gather(col);
    for (const auto& set : model.dirichlet)  // gather() writes prescribed values at constrained DOFs
      for (int d : set.dofs) c[d] = 0.0;
    r.columns.push_back(c);
  }
  r.owned_nodes = a.num_owned_nodes();
  r.assembled_tets = a.num_assembled_tets();
  return r;
}
}  // namespace

// Each rank adds its own rows over every tet touching its nodes, in tet order: the 2-rank gradient
// and Hessian are bitwise the 1-rank ones (assembly.hpp).
TEST(Parallel, TwoRankAssemblyIsBitwiseTheOneRankAssembly) {
  int size = 0;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  ASSERT_EQ(size, 2) << "fem_parallel must run on exactly 2 MPI ranks";
  std::vector<int> columns;
  for (int j = 0; j < 3 * 7 * 6 * 5; j += 7) columns.push_back(j);  // every 7th DOF of the 7x6x5 nodes
  const Assembled par = assemble_box(PETSC_COMM_WORLD, columns);
  const Assembled ser = assemble_box(PETSC_COMM_SELF, columns);
  EXPECT_GT(par.owned_nodes, 0);
  EXPECT_LT(par.owned_nodes, 7 * 6 * 5);
  EXPECT_GT(ser.gradient.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((par.gradient - ser.gradient).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(par.columns.size(), ser.columns.size());
  double largest = 0.0, worst = 0.0;
  for (size_t k = 0; k < par.columns.size(); ++k) {
    largest = std::max(largest, ser.columns[k].cwiseAbs().maxCoeff());
    worst = std::max(worst, (par.columns[k] - ser.columns[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 0.0);
  EXPECT_EQ(worst, 0.0);
}
