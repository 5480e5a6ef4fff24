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
