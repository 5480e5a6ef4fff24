// An exception inside a SNES callback on ONE rank of a 2-rank solve: every rank learns of it in
// the assembler's reduction, every rank's SNESSolve returns the error, and the solve reports
// failure on both ranks instead of leaving one waiting in a collective. Registered with RANKS 2.
#include <gtest/gtest.h>
#include <mpi.h>

#include <stdexcept>
#include <string>

#include "fem/nonlinear_solver.hpp"
#include "fem_test_util.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new test::PetscEnvironment);

// Throws for the Jacobian (tangent) away from the rest state, on MPI_COMM_WORLD rank 1 only.
class ThrowsOnRankOne : public Material {
 public:
  explicit ThrowsOnRankOne(MaterialPtr inner) : inner_(std::move(inner)) { MPI_Comm_rank(MPI_COMM_WORLD, &rank_); }
  const std::string& name() const override { return inner_->name(); }
  bool evaluate(const Mat3& F, int needs, MaterialEval& out) const override {
    if (rank_ == 1 && (needs & kTangent) && (F - Mat3::Identity()).cwiseAbs().maxCoeff() > 0.05)
      throw std::runtime_error("rank 1 material throws");
    return inner_->evaluate(F, needs, out);
  }
  bool defined_for_inverted() const override { return inner_->defined_for_inverted(); }
  Lame lame() const override { return inner_->lame(); }
  double density() const override { return inner_->density(); }

 private:
  MaterialPtr inner_;
  int rank_ = 0;
};
}  // namespace

TEST(SolverMpi, ExceptionOnOneRankFailsTheStepOnEveryRank) {
  int size = 0, rank = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  ASSERT_EQ(size, 2) << "run on 2 ranks";
  const double L = 2.0;
  FemMesh fm = box_mesh({L, 1, 1}, {4, 2, 2});
  ElasticModel model = test::model_of(
      fm, std::make_shared<ThrowsOnRankOne>(test::material("stable-neo-hookean", 20.0, 0.3)));
  test::constrain(model, fm, "xmin", 0);
  test::constrain(model, fm, "ymin", 1);
  test::constrain(model, fm, "zmin", 2);
  test::constrain(model, fm, "xmax", 0);
  Eigen::VectorXd u_bc = Eigen::VectorXd::Zero(model.num_dofs());
  for (int n : fm.sets.at("xmax").nodes) u_bc[3 * n] = 0.3 * L;
  NonlinearSolver solver(model, MPI_COMM_WORLD);
  ASSERT_GT(solver.assembler().num_local_tets(), 0);
  SolveControls c;
  c.min_step = 1.0 / 16;
  SolveStats st;
  ASSERT_NO_THROW(st = solver.solve(ScaledLoads{u_bc, {}}, c));
  EXPECT_FALSE(st.converged);
  EXPECT_GE(st.cutbacks, 2);
  EXPECT_NE(st.snes_reason.find("PETSC_ERROR"), std::string::npos) << st.snes_reason;
  const std::string expected = rank == 1 ? "rank 1 material throws" : "exception on another rank";
  EXPECT_NE(st.snes_reason.find(expected), std::string::npos) << st.snes_reason;
  EXPECT_GT(st.min_det_F, 0.0);
}
