// The head FEM on the real template: level 4 (the coarsest level whose wraps fit this head: at
// levels 2-3 most skin vertices lie outside the tets and no tet carries a muscle), two layers per
// tissue (the default). The template and the solver (activation data included) are built once per program.
// Rest state, mouthSmileLeft = 1 and jawOpen = 0.3 through HeadSolver.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <memory>
#include <string>

#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "fem/sample_api.hpp"
#include "lhm/pipeline.hpp"
#include "template_fixture.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

std::array<double, 52> weights(const char* text) { return lhm::parse_weights(text, "test"); }

double mean_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().mean(); }

int landmark_vertex(const lhm::HeadModel& m, const std::string& name) {
  for (const auto& l : m.landmarks)
    if (l.name == name) return l.skin_vertex;
  return -1;
}

class HeadTemplate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    petsc_ = new PetscSession();
    model_ = &fixtures::template_model(4, 2);  // the default: one layer per tissue halves the smile (tets too coarse radially)
    solver_ = new HeadSolver(*model_, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  }
  static void TearDownTestSuite() {
    delete solver_;
    delete petsc_;
  }
  static void expect_valid(const SampleResult& r) {
    EXPECT_TRUE(r.stats.converged) << r.stats.snes_reason;
    EXPECT_TRUE(r.stats.valid);
    EXPECT_GT(r.stats.min_det_F, 0.0);
    EXPECT_EQ(r.stats.inverted_tets, 0);
    EXPECT_TRUE(r.skin.allFinite());
  }
  static PetscSession* petsc_;
  static const lhm::HeadModel* model_;
  static HeadSolver* solver_;
};
PetscSession* HeadTemplate::petsc_ = nullptr;
const lhm::HeadModel* HeadTemplate::model_ = nullptr;
HeadSolver* HeadTemplate::solver_ = nullptr;

}  // namespace

TEST_F(HeadTemplate, EveryTetIsTargetedAndTheMuscleLayerActuated) {
  const lhm::HeadModel& m = *model_;
  const Json r = solver_->report();
  const long long muscle_layer = (m.tets.region.array() == lhm::kMuscleLayer).count();
  const long long with_id = (m.tets.muscle.array() >= 0).count();
  ASSERT_GT(muscle_layer, 0);
  EXPECT_EQ(r["muscles"]["targeted_tets"].get<long long>(), m.tets.mesh.T.rows());
  EXPECT_EQ(r["muscles"]["actuated_tets"].get<long long>(), muscle_layer);
  EXPECT_EQ(r["muscles"]["fat_tets"].get<long long>(), m.tets.mesh.T.rows() - muscle_layer);
  EXPECT_GT(muscle_layer, 4 * with_id);  // the muscle ids alone would actuate far fewer tets
  // The seam between cranium and mandible is blended, not a hard cut.
  EXPECT_GT(r["skull"]["blended_nodes"].get<int>(), 0);
}

TEST_F(HeadTemplate, RestStateIsExact) {
  const lhm::HeadModel& m = *model_;
  const SampleResult r = solver_->solve(HeadMaterials{}, std::array<double, 52>{});
  expect_valid(r);
  EXPECT_LT(r.stats.residual_norm, 1e-12);
  EXPECT_LT((r.skin - m.skin.V).cwiseAbs().maxCoeff(), 1e-9);  // mm: round-off
  EXPECT_EQ((r.linear - m.skin.V).cwiseAbs().maxCoeff(), 0.0);
}

// The smile: every visible skin vertex lies in the tets (the skull wrap keeps below the skin), so
// the FEM skin follows the rig. What limits the share at level 4 is the tets' resolution (7.6 mm
// edges against the mouth corner's ~1 cm motion, upper and lower lip in the same tets): the
// volumetric extension itself reaches ~72 % (level 5: 83 %); the FEM ~69 % (level 5: 74 %)
// (template version 2). Version 3 (2026-12-21): 0.627; a quarter of the rig's motion is in the
// mouth slit near the corner, where the tets carry 13 % of it and the detail layer the rest
// (slit share 0.89), outside the slit 0.55 (docs/model-format.md). With passive fat
// (fat_targeting = 0) the skin follows less.
TEST_F(HeadTemplate, SmileMovesTheSkinTowardTheLinearRig) {
  const lhm::HeadModel& m = *model_;
  const SampleResult r = solver_->solve(HeadMaterials{}, weights("mouthSmileLeft=1"));
  expect_valid(r);
  const double rest_to_linear = mean_distance(m.skin.V, r.linear);
  const double sim_to_linear = mean_distance(r.skin, r.linear);
  const double gain = rig_share(m.skin.V, r.skin, r.linear);
  std::printf("smile: %d Newton its, rig gain %.3f, mean |sim - linear| %.4f mm (rest %.4f)\n",
              r.stats.newton_iterations, gain, sim_to_linear, rest_to_linear);
  ASSERT_GT(rest_to_linear, 0.1);  // mm: the rig's smile is not trivial
  // Physics version 5's isochoric fat keeps the fat's thickness where the smile's extension
  // changes it, and the output skin departs from the rig by the FEM skin's departure from the
  // extension (the detail layer): 0.0636 mm against 0.1025 mm at rest (0.62; version 4, fat
  // volumetric: below 0.6); with volumetric fat targets it is below 0.6 (checked below).
  EXPECT_LT(sim_to_linear, 0.7 * rest_to_linear) << "rest to linear " << rest_to_linear;
  HeadMaterials volumetric_fat;
  volumetric_fat.isochoric_fat = false;
  const SampleResult v = solver_->solve(volumetric_fat, weights("mouthSmileLeft=1"));
  expect_valid(v);
  EXPECT_LT(mean_distance(v.skin, v.linear), 0.6 * rest_to_linear);
  std::printf("smile, volumetric fat: mean |sim - linear| %.4f mm\n", mean_distance(v.skin, v.linear));
  EXPECT_GT(gain, 0.55);
  EXPECT_LT(gain, 1.1);

  HeadMaterials passive;
  passive.fat_targeting = 0.0;
  const SampleResult p = solver_->solve(passive, weights("mouthSmileLeft=1"));
  expect_valid(p);
  const double passive_gain = rig_share(m.skin.V, p.skin, p.linear);
  EXPECT_LT(passive_gain, gain);
  EXPECT_GT(passive_gain, 0.2);
  std::printf("smile, passive fat: rig gain %.3f\n", passive_gain);
}

// A hard case: the jaw fully open (20 degrees) stretches the tets that bridge the lips and folds
// the chin. Both materials stay numerically stable (converged, finite); the stable Neo-Hookean
// (defined for inverted F) lets ~10 tets invert at the chin and under the jaw, the classic
// Neo-Hookean's -mu ln J barrier keeps every tet positive (the energy line search backtracks
// from non-finite energies).
TEST_F(HeadTemplate, WideJawOpenStaysStable) {
  const SampleResult stable = solver_->solve(HeadMaterials{}, weights("jawOpen=1"));
  EXPECT_TRUE(stable.stats.converged) << stable.stats.snes_reason;
  EXPECT_TRUE(stable.skin.allFinite());
  EXPECT_LT(stable.stats.inverted_tets, 40);
  HeadMaterials barrier;
  barrier.fat.model = barrier.muscle.model = "neo-hookean";
  const SampleResult nh = solver_->solve(barrier, weights("jawOpen=1"));
  expect_valid(nh);
  EXPECT_EQ(nh.stats.inverted_tets, 0);
  std::printf("jawOpen=1: stable-neo-hookean %d Newton its, %d inverted tets (min det F %.3f); neo-hookean %d its, "
              "min det F %.3f\n", stable.stats.newton_iterations, stable.stats.inverted_tets, stable.stats.min_det_F,
              nh.stats.newton_iterations, nh.stats.min_det_F);
}

TEST_F(HeadTemplate, JawOpenOpensTheMouth) {
  const lhm::HeadModel& m = *model_;
  const int lip = landmark_vertex(m, "lower_lip");
  ASSERT_GE(lip, 0);
  const SampleResult r = solver_->solve(HeadMaterials{}, weights("jawOpen=0.3"));
  expect_valid(r);
  const double down = m.skin.V(lip, 1) - r.skin(lip, 1);  // +Y is up
  EXPECT_GT(down, 3.0) << "mm";
  EXPECT_LT(down, 30.0) << "mm";
}
