// The same problem on a 2-rank communicator (METIS-partitioned tets, MPIAIJ) and on each rank
// alone (PETSC_COMM_SELF) must agree to solver tolerance.
#include <gtest/gtest.h>

#include "fem/nonlinear_solver.hpp"
#include "fem/units.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

Eigen::VectorXd solve_bar(MPI_Comm comm, SolveStats* stats) {
  FemMesh fm = box_mesh({20, 10, 10}, {8, 4, 4}, 0.2, 3);
  ElasticModel model = test::model_of(fm, test::material("stable-neo-hookean", 1.0, 0.3));
  test::constrain(model, fm, "xmin", -1);
  Eigen::VectorXd f = gravity_forces(model, {0, -2 * units::kStandardGravity, 0});
  NonlinearSolver solver(model, comm);
  SolveControls c;
  c.initial_step = 0.5;
  c.rtol = 1e-11;
  c.atol = 1e-14;
  *stats = solver.solve(ScaledLoads{Eigen::VectorXd::Zero(model.num_dofs()), f}, c);
  return solver.assembler().gather(solver.displacement());
}
}  // namespace

TEST(Parallel, TwoRanksAgreeWithOne) {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  SolveStats par, ser;
  const Eigen::VectorXd u_par = solve_bar(PETSC_COMM_WORLD, &par);
  const Eigen::VectorXd u_ser = solve_bar(PETSC_COMM_SELF, &ser);
  ASSERT_TRUE(par.converged) << par.snes_reason;
  ASSERT_TRUE(ser.converged) << ser.snes_reason;
  EXPECT_GT(u_ser.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((u_par - u_ser).cwiseAbs().maxCoeff(), 1e-8 * u_ser.cwiseAbs().maxCoeff()) << "ranks " << size;
  EXPECT_NEAR(par.min_det_F, ser.min_det_F, 1e-8);
}
