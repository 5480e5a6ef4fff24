// HeadSimulator on a spherical layered head built by the real LHM stages (prism split, muscle
// labels, embedding): rest state, jawOpen = 0.3, mouthSmileLeft = 1, the smile toward the rig with
// and without fat targeting. (The activation cache is tested in test_activation.cpp.)
#include <string>
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>

#include "fem/activation.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "sphere_head.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
const lhm::HeadModel& head() {
  static const lhm::HeadModel m = test::sphere_head(2, 1);
  return m;
}
double mean_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().mean(); }
}  // namespace

TEST(HeadSphere, ModelHasMuscleTetsAndMandible) {
  const lhm::HeadModel& m = head();
  EXPECT_GT((m.tets.muscle.array() >= 0).count(), 10);
  EXPECT_GT((m.tets.node_class.array() == lhm::kMandibleNode).count(), 5);
  EXPECT_EQ(m.embedding.num_outside, 0);
}

TEST(HeadSphere, RestJawAndSmile) {
  PetscSession petsc;
  const lhm::HeadModel& m = head();
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const std::array<double, 52> zero{};
  const SampleResult rest = s.solve(HeadMaterials{}, zero);
  EXPECT_TRUE(rest.stats.converged);
  EXPECT_LT(rest.stats.residual_norm, 1e-12);
  EXPECT_LT((rest.skin - m.skin.V).cwiseAbs().maxCoeff(), 1e-9);  // mm: round-off

  for (const char* text : {"jawOpen=0.3", "mouthSmileLeft=1"}) {
    SCOPED_TRACE(text);
    const SampleResult r = s.solve(HeadMaterials{}, lhm::parse_weights(text, "test"));
    EXPECT_TRUE(r.stats.converged) << r.stats.snes_reason;
    EXPECT_GT(r.stats.min_det_F, 0.0);
    EXPECT_TRUE(r.skin.allFinite());
    EXPECT_GT((r.skin - m.skin.V).rowwise().norm().maxCoeff(), 0.3);
    // Both bring the skin toward the rig.
    EXPECT_LT(mean_distance(r.skin, r.linear), mean_distance(m.skin.V, r.linear));
    std::printf("%s: %d Newton its, %d cutbacks, mean |sim - linear| %.3f mm, mean |rest - linear| %.3f mm\n", text,
                r.stats.newton_iterations, r.stats.cutbacks, mean_distance(r.skin, r.linear),
                mean_distance(m.skin.V, r.linear));
  }
}

// The smile through the whole soft tissue (fat_targeting = 1, the default): the FEM reaches the
// rig up to the sphere's coarse tets; with passive fat it reaches less, stronger muscles more.
// The output skin (with the detail layer) departs from the rig by exactly the FEM skin's departure
// from the shape's extension (docs/fem-head.md, "Skin detail layer"). With volumetric fat targets
// the extension is the targets' equilibrium, so the skin is the rig's (physics version 4, fat
// volumetric: within 0.5 of the rest distance). The default isochoric fat (physics version 5)
// keeps the fat's thickness where the extension changes it: mean 0.053 mm from the rig against
// 0.081 mm at rest (0.65; 2026-12-21), so that claim is 0.7 now, and volumetric fat is closer.
TEST(HeadSphere, SmileMovesTowardTheRig) {
  PetscSession petsc;
  const lhm::HeadModel& m = head();
  HeadSolver s(m, {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const auto w = lhm::parse_weights("mouthSmileLeft=1", "test");
  const SampleResult r = s.solve(HeadMaterials{}, w);
  ASSERT_TRUE(r.stats.valid);
  const double rest = mean_distance(m.skin.V, r.linear);
  EXPECT_LT(mean_distance(r.skin, r.linear), 0.7 * rest);
  HeadMaterials volumetric_fat;
  volumetric_fat.isochoric_fat = false;
  const SampleResult v = s.solve(volumetric_fat, w);
  ASSERT_TRUE(v.stats.valid);
  EXPECT_LT(mean_distance(v.skin, v.linear), 0.5 * rest);
  EXPECT_LT(mean_distance(v.skin, v.linear), mean_distance(r.skin, r.linear));
  std::printf("smile: mean |skin - rig| %.4f mm (default), %.4f mm (volumetric fat), rest %.4f mm\n",
              mean_distance(r.skin, r.linear), mean_distance(v.skin, v.linear), rest);
  HeadMaterials passive;
  passive.fat_targeting = 0.0;
  const SampleResult p = s.solve(passive, w);
  ASSERT_TRUE(p.stats.valid);
  EXPECT_GT(mean_distance(p.skin, p.linear), mean_distance(r.skin, r.linear));
}
