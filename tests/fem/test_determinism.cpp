// A sample's result depends only on the sample: not on what the process solved before (SNES/KSP/
// PC state, eigenvalue estimates, assembler caches, the loads the last solve ended with). And an
// exception inside a SNES callback is a failed load step with its message, not a crash.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "fem/head_solver.hpp"
#include "fem/nonlinear_solver.hpp"
#include "fem_test_util.hpp"
#include "lhm/pipeline.hpp"
#include "sphere_head.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
::testing::Environment* const petsc_env = ::testing::AddGlobalTestEnvironment(new fem::test::PetscEnvironment);

const lhm::HeadModel& sphere() {
  static const lhm::HeadModel m = softdeca::test::sphere_head(2, 1);
  return m;
}

struct Sample {
  HeadMaterials materials;
  std::array<double, 52> weights;
};

// Two samples that differ in every load the solver sees (jaw Dirichlet values, activation,
// materials), each taking several Newton iterations over more than one load step.
Sample sample_a() { return {HeadMaterials{}, lhm::parse_weights("jawOpen=0.3,mouthSmileLeft=1", "test")}; }
Sample sample_b() {
  Sample s{HeadMaterials{}, lhm::parse_weights("jawOpen=0.6,mouthSmileLeft=0.4", "test")};
  s.materials.fat.youngs_kpa = 3.0;
  s.materials.muscle_strength = 2.0;
  return s;
}

SampleResult solve(HeadSolver& solver, const Sample& s, const char* name, SolveStart start) {
  SolveControls c;
  c.start = start;
  const SampleResult r = solver.solve(s.materials, s.weights, c);
  std::printf("sample %s (%s): %s, %d Newton its, %d load steps, %d cutbacks\n", name, r.stats.start.c_str(),
              r.stats.snes_reason.c_str(), r.stats.newton_iterations, r.stats.load_steps, r.stats.cutbacks);
  return r;
}

// Bitwise equality (== on doubles: -0 equals +0, NaN equals nothing).
bool bitwise_equal(const RowMatX3d& a, const RowMatX3d& b) {
  return a.rows() == b.rows() && (a.array() == b.array()).all();
}

}  // namespace

// Both starts (issue 9): the load continuation from rest (several load steps) and the warm start
// X + sum_i w_i u_i (one Newton solve at s = 1) are functions of the sample alone.
void check_head_determinism(SolveStart start) {
  const bool rest = start == SolveStart::kRest;
  HeadSolver first(sphere(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const SampleResult a1 = solve(first, sample_a(), "A", start);
  ASSERT_TRUE(a1.stats.converged) << a1.stats.snes_reason;
  ASSERT_GE(a1.stats.newton_iterations, rest ? 4 : 2);
  if (rest) ASSERT_GE(a1.stats.load_steps, 2);
  else ASSERT_EQ(a1.stats.start, "warm") << a1.stats.start_note;
  const SampleResult b1 = solve(first, sample_b(), "B", start);
  ASSERT_TRUE(b1.stats.converged) << b1.stats.snes_reason;
  if (rest) ASSERT_GE(b1.stats.load_steps, 2);
  const SampleResult a2 = solve(first, sample_a(), "A again", start);
  EXPECT_TRUE(bitwise_equal(a1.skin, a2.skin)) << "max |A - A again| " << (a1.skin - a2.skin).cwiseAbs().maxCoeff();
  EXPECT_EQ(a1.stats.newton_iterations, a2.stats.newton_iterations);

  HeadSolver second(sphere(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const SampleResult b2 = solve(second, sample_b(), "B (second solver)", start);
  const SampleResult a3 = solve(second, sample_a(), "A (second solver, after B)", start);
  EXPECT_TRUE(bitwise_equal(b1.skin, b2.skin)) << "max |B - B| " << (b1.skin - b2.skin).cwiseAbs().maxCoeff();
  EXPECT_TRUE(bitwise_equal(a1.skin, a3.skin)) << "max |A - A after B| " << (a1.skin - a3.skin).cwiseAbs().maxCoeff();
}

TEST(Determinism, HeadSampleDoesNotDependOnTheSamplesBefore) { check_head_determinism(SolveStart::kRest); }
TEST(Determinism, WarmStartedHeadSampleDoesNotDependOnTheSamplesBefore) { check_head_determinism(SolveStart::kShapes); }

TEST(Determinism, CsrFastPathGivesTheMatSetValuesMatrixBitwise) {
  // On one rank the Hessian is added into the CSR value array of the assembler's matrix; into any
  // other matrix it is inserted with MatSetValues. The same sums in the same order: the same
  // matrix to the bit, at every call.
  FemMesh fm = box_mesh({2, 1, 1}, {3, 2, 2}, 0.25, 8);
  ElasticModel model = fem::test::model_of(fm, fem::test::material("stable-neo-hookean", 100.0, 0.4));
  fem::test::constrain(model, fm, "xmin", -1);
  fem::test::constrain(model, fm, "xmax", 0);
  Assembler a(model, PETSC_COMM_SELF);
  Eigen::VectorXd values(model.num_dofs());
  for (int i = 0; i < values.size(); ++i) values[i] = 0.05 * std::sin(1.7 * i + 0.3);
  const VecHandle u = a.create_vector();
  a.scatter(values, u);
  MatHandle inserted;
  ASSERT_EQ(MatDuplicate(a.matrix(), MAT_DO_NOT_COPY_VALUES, inserted.out()), 0);
  for (int pass = 0; pass < 2; ++pass) {
    SCOPED_TRACE("pass " + std::to_string(pass));
    ASSERT_TRUE(a.hessian(u, a.matrix()));  // CSR path
    ASSERT_TRUE(a.hessian(u, inserted));    // MatSetValues path
    MatInfo info;
    ASSERT_EQ(MatGetInfo(a.matrix(), MAT_LOCAL, &info), 0);
    const auto nnz = static_cast<PetscInt>(info.nz_used);
    ASSERT_EQ(MatGetInfo(inserted, MAT_LOCAL, &info), 0);
    ASSERT_EQ(static_cast<PetscInt>(info.nz_used), nnz);
    ASSERT_GT(nnz, 3 * fm.mesh.num_nodes());
    const PetscScalar *v1 = nullptr, *v2 = nullptr;
    ASSERT_EQ(MatSeqAIJGetArrayRead(a.matrix(), &v1), 0);
    ASSERT_EQ(MatSeqAIJGetArrayRead(inserted, &v2), 0);
    int differ = 0, nonzero = 0;
    for (PetscInt k = 0; k < nnz; ++k) differ += v1[k] != v2[k], nonzero += v1[k] != 0.0;
    EXPECT_EQ(differ, 0) << "of " << nnz << " entries";
    EXPECT_GT(nonzero, nnz / 2);
    ASSERT_EQ(MatSeqAIJRestoreArrayRead(inserted, &v2), 0);
    ASSERT_EQ(MatSeqAIJRestoreArrayRead(a.matrix(), &v1), 0);
  }
}

namespace {
// A material that throws a C++ exception when asked for `needs_bit` away from the rest state
// (max |F - I| > `threshold`): stands for any exception inside a SNES callback.
class ThrowingMaterial : public Material {
 public:
  ThrowingMaterial(MaterialPtr inner, int needs_bit, double threshold)
      : inner_(std::move(inner)), needs_bit_(needs_bit), threshold_(threshold) {}
  const std::string& name() const override { return inner_->name(); }
  bool evaluate(const Mat3& F, int needs, MaterialEval& out) const override {
    if ((needs & needs_bit_) && (F - Mat3::Identity()).cwiseAbs().maxCoeff() > threshold_)
      throw std::runtime_error("test material throws");
    return inner_->evaluate(F, needs, out);
  }
  bool defined_for_inverted() const override { return inner_->defined_for_inverted(); }
  Lame lame() const override { return inner_->lame(); }
  double density() const override { return inner_->density(); }

 private:
  MaterialPtr inner_;
  int needs_bit_;
  double threshold_;
};
}  // namespace

TEST(Solver, ExceptionInsideACallbackIsAFailedStepWithItsMessage) {
  // A bar stretched by 30 % (homogeneous F: max |F - I| = 0.3 s); the material throws above
  // 0.05, in the objective, function or Jacobian callback. The continuation converges the steps
  // below that, cuts back the others and reports failure with the exception's message.
  for (int bit : {kEnergy, kStress, kTangent}) {
    SCOPED_TRACE("throws for needs bit " + std::to_string(bit));
    const double L = 2.0;
    FemMesh fm = box_mesh({L, 1, 1}, {4, 2, 2});
    auto mat = std::make_shared<ThrowingMaterial>(fem::test::material("stable-neo-hookean", 20.0, 0.3), bit, 0.05);
    ElasticModel model = fem::test::model_of(fm, mat);
    fem::test::constrain(model, fm, "xmin", 0);
    fem::test::constrain(model, fm, "ymin", 1);
    fem::test::constrain(model, fm, "zmin", 2);
    fem::test::constrain(model, fm, "xmax", 0);
    Eigen::VectorXd u_bc = Eigen::VectorXd::Zero(model.num_dofs());
    for (int n : fm.sets.at("xmax").nodes) u_bc[3 * n] = 0.3 * L;
    NonlinearSolver solver(model, PETSC_COMM_SELF);
    SolveControls c;
    c.min_step = 1.0 / 16;
    ContinuationOptions o;
    o.retry_trust_region = false;  // newtontr never evaluates the objective
    SolveStats st;
    ASSERT_NO_THROW(st = solver.solve(ScaledLoads{u_bc, {}}, c, o));
    std::printf("needs bit %d: %s, %d load steps, %d cutbacks\n", bit, st.snes_reason.c_str(), st.load_steps,
                st.cutbacks);
    EXPECT_FALSE(st.converged);
    EXPECT_FALSE(st.valid);
    EXPECT_NE(st.snes_reason.find("PETSC_ERROR"), std::string::npos) << st.snes_reason;
    EXPECT_NE(st.snes_reason.find("test material throws"), std::string::npos) << st.snes_reason;
    EXPECT_GE(st.cutbacks, 2);
    // The returned state is the last converged one: finite, not inverted.
    EXPECT_TRUE(solver.assembler().gather(solver.displacement()).allFinite());
    EXPECT_GT(st.min_det_F, 0.0);
  }
}
