// The head FEM on the real template at a small resolution (level 2, one layer per tissue):
// rest state, jawOpen = 0.3 and mouthSmileLeft = 1 through the sweep's interface (HeadSimulator).
#include <gtest/gtest.h>
#include <mpi.h>

#include <string>

#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/sample_api.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

const lhm::HeadModel& small_head() {
  static const lhm::HeadModel model = [] {
    lhm::TemplateOptions o;
    o.level = 2;
    o.layers = 1;
    return lhm::build_template(o);
  }();
  return model;
}

std::array<double, 52> weights(const char* text) { return lhm::parse_weights(text, "test"); }

double mean_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().mean(); }

class HeadTemplate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { petsc_ = new PetscSession(); }
  static void TearDownTestSuite() { delete petsc_; }
  static PetscSession* petsc_;
};
PetscSession* HeadTemplate::petsc_ = nullptr;

}  // namespace

TEST_F(HeadTemplate, RestStateAndActivationAtZeroWeights) {
  const lhm::HeadModel& m = small_head();
  const ActivationData act = compute_activation(m);
  ASSERT_GT(act.muscle_tets.size(), 0);
  const std::array<double, 52> zero{};
  for (Eigen::Index e = 0; e < act.muscle_tets.size(); ++e)
    ASSERT_EQ((act.blend(e, zero) - Eigen::Matrix3d::Identity()).norm(), 0.0);
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const SampleResult r = s.solve(HeadMaterials{}, zero);
  EXPECT_TRUE(r.stats.converged);
  EXPECT_LT(r.stats.residual_norm, 1e-12);
  EXPECT_LT((r.skin - m.skin.V).cwiseAbs().maxCoeff(), 1e-9);  // mm: round-off
  EXPECT_EQ((r.linear - m.skin.V).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(HeadTemplate, JawOpenAndSmileConvergeTowardTheLinearRig) {
  const lhm::HeadModel& m = small_head();
  HeadSimulator sim(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  for (const char* text : {"jawOpen=0.3", "mouthSmileLeft=1"}) {
    SCOPED_TRACE(text);
    const SampleResult r = sim.solve(HeadMaterials{}, weights(text));
    EXPECT_TRUE(r.stats.converged) << r.stats.snes_reason;
    EXPECT_GT(r.stats.min_det_F, 0.0);
    EXPECT_TRUE(r.skin.allFinite());
    const double moved = (r.skin - m.skin.V).rowwise().norm().maxCoeff();
    EXPECT_GT(moved, 0.5);  // mm: the face did move
    if (std::string(text).rfind("mouthSmile", 0) == 0) {  // the muscles pull toward the rig's smile
      const double rest_to_linear = mean_distance(m.skin.V, r.linear);
      const double sim_to_linear = mean_distance(r.skin, r.linear);
      EXPECT_LT(sim_to_linear, rest_to_linear) << "the simulated skin should move toward the linear rig";
    }
  }
}
