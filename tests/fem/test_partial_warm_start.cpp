// The partial warm start (HeadSolver::solve, issue 9) on the template at level 3 with one layer per
// tissue: a wide-open jaw with a smile, whose full warm start X + sum_i w_i u_i is not admissible
// (the jaw's prescribed motion with the full extension inverts tets), starts warm from the largest
// admissible fraction alpha of the extension, converges valid and reaches the state of the load
// continuation from rest within the solver tolerance, in fewer Newton iterations.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <string>

#include "fem/head_solver.hpp"
#include <petscsys.h>

#include "fem/petsc_session.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {
const lhm::HeadModel& small_template() {
  static const lhm::HeadModel model = [] {
    lhm::TemplateOptions o;
    o.level = 3;
    o.layers = 1;
    return lhm::build_template(o);
  }();
  return model;
}
double max_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().maxCoeff(); }
}  // namespace

// jawOpen=1 with jawLeft=1: the jaw's prescribed motion folds 79 tets of the full warm start
// (template version 3, 2026-12-21); the untangling's growing region clears them (on version 2 at
// most 2 smoothed rings left 1 inverted; on version 3 1 ring with the euclidean seam does).
TEST(PartialWarmStart, WideSidewaysJawStartsWarmAndReachesTheRestContinuationState) {
  PetscSession petsc;
  HeadSolver s(small_template(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  for (const char* text : {"jawOpen=1, jawLeft=1", "jawOpen=1, mouthSmileLeft=1, mouthSmileRight=1"}) {
    SCOPED_TRACE(text);
    const auto w = lhm::parse_weights(text, "test");
    const SampleResult warm = s.solve(HeadMaterials{}, w);
    SolveControls rest_start;
    rest_start.start = SolveStart::kRest;
    const SampleResult rest = s.solve(HeadMaterials{}, w, rest_start);
    ASSERT_TRUE(warm.stats.valid) << warm.stats.snes_reason << " " << warm.stats.start_note;
    ASSERT_TRUE(rest.stats.valid) << rest.stats.snes_reason;
    EXPECT_EQ(warm.stats.start, "warm") << warm.stats.start_note;
    EXPECT_NE(warm.stats.start_note.find("untangled"), std::string::npos) << warm.stats.start_note;
    EXPECT_EQ(warm.stats.load_steps, 1);
    EXPECT_LT(warm.stats.newton_iterations, rest.stats.newton_iterations);
    EXPECT_LT(max_distance(warm.embedded, rest.embedded), 1e-5);  // mm: the solver tolerance
    std::printf("%s: warm (%s) %d Newton its %.2f s, rest continuation %d its %.2f s, max |warm - rest| %.2e mm\n", text,
                warm.stats.start_note.c_str(), warm.stats.newton_iterations, warm.stats.seconds,
                rest.stats.newton_iterations, rest.stats.seconds, max_distance(warm.embedded, rest.embedded));
  }
}

// The untangling held to one ring and the former straight-distance seam (seam_metric
// "euclidean"; with the default rings the full start is admissible): jawOpen=1 with jawRight=1's
// full start keeps 1 inverted tet, so the solve starts from the extension with the jaw at the
// largest admissible fraction of its motion (bisection) and continues the jaw to 1; it ends valid
// at the rest continuation's state. On template version 3 (2026-12-21, L3-K1, 43 jaw frames:
// jawOpen 0.7 / 1 with jawLeft, jawRight, jawForward, smiles, funnel, stretch) no frame takes
// this path with 2 rings (every full start untangles); with 1 ring jawOpen=1 + jawRight=1 (with
// and without smile, funnel or stretch) and jawOpen=1 + jawLeft=1 + smile do, jaw at 0.9688; with
// 0 rings the start at jaw fraction 0 is not admissible either (the rest continuation).
namespace {
/// The skull constraints the partial-start cases were found with: the former straight-distance
/// seam (seam_metric "euclidean") at physics version 4's width, the drum under the lips held.
/// With version 5's (seam_width 60 mm, the drum released at 22 mm) the full start of the first
/// case still keeps 1 inverted tet, but so does the start with the jaw at 0 (the extension alone),
/// so no fraction is admissible and the solve falls back to the rest continuation (valid, the
/// same state; measured 2026-12-21): the path these tests are for is not taken there.
SkullConstraintOptions straight_seam_v4() {
  SkullConstraintOptions o;
  o.seam_metric = SeamMetric::kEuclidean;
  o.seam_width = 45.0;
  o.lip_release = 0.0;
  return o;
}
}  // namespace

TEST(PartialWarmStart, InadmissibleFullStartStartsPartiallyWarm) {
  PetscSession petsc;
  PetscOptionsSetValue(nullptr, "-softdeca_untangle_rings", "1");
  HeadSolver s(small_template(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF, "effects", straight_seam_v4());
  const auto w = lhm::parse_weights("jawOpen=1, jawRight=1", "test");
  const SampleResult warm = s.solve(HeadMaterials{}, w);
  SolveControls rest_start;
  rest_start.start = SolveStart::kRest;
  const SampleResult rest = s.solve(HeadMaterials{}, w, rest_start);
  PetscOptionsClearValue(nullptr, "-softdeca_untangle_rings");
  ASSERT_TRUE(warm.stats.valid) << warm.stats.snes_reason << " " << warm.stats.start_note;
  ASSERT_TRUE(rest.stats.valid) << rest.stats.snes_reason;
  EXPECT_EQ(warm.stats.start, "warm") << warm.stats.start_note;
  EXPECT_NE(warm.stats.start_note.find("partial warm start: the jaw at"), std::string::npos) << warm.stats.start_note;
  EXPECT_NE(warm.stats.start_note.find("full start: 1 inverted tets"), std::string::npos) << warm.stats.start_note;
  EXPECT_LT(max_distance(warm.embedded, rest.embedded), 1e-5);  // mm: the solver tolerance
  std::printf("partial: %s; %d Newton its %.2f s (%d load steps), rest continuation %d its %.2f s, max |warm - rest| "
              "%.2e mm\n",
              warm.stats.start_note.c_str(), warm.stats.newton_iterations, warm.stats.seconds, warm.stats.load_steps,
              rest.stats.newton_iterations, rest.stats.seconds, max_distance(warm.embedded, rest.embedded));
}

// The demo sweep's material (inputs/sweeps/demo.toml: classic neo-Hookean in fat and muscle, its
// first Sobol row), whose jawOpen 0.8 at L4-K2 starts partially warm: the largest admissible jaw
// fraction's start has nearly flat tets by the mandible (the untangling stops at the first pass
// without an inverted tet), so the jaw's remaining motion inverts them at once (ln J undefined:
// DIVERGED_FUNCTION_DOMAIN at every cut-back step's first iterate; there 6-8 cutbacks, 46-62
// Newton its). The solve relaxes at the fraction's loads first and continues the jaw from there:
// the same state as the former cut-back continuation (-softdeca_partial_relax 0), in fewer Newton
// iterations (2026-12-21: jaw at 0.9688, 14 its against 33 with 3 cutbacks, 2.8e-7 mm apart).
TEST(PartialWarmStart, ClassicNeoHookeanJawRelaxesAtItsFractionFirst) {
  PetscSession petsc;
  // At L3-K1 with the default untangling the full start is admissible; held to one ring with
  // the straight seam of the test above the start is partial (jawOpen=1 + jawRight=1).
  PetscOptionsSetValue(nullptr, "-softdeca_untangle_rings", "1");
  HeadMaterials m;
  m.fat = {"neo-hookean", 3.72708, 0.45, 1000.0};
  m.muscle = {"neo-hookean", 20.0369, 0.47, 1000.0};
  m.muscle_strength = 0.786167;
  m.fat_targeting = 0.54967;
  HeadSolver s(small_template(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF, "effects", straight_seam_v4());
  const auto w = lhm::parse_weights("jawOpen=1, jawRight=1", "test");
  const SampleResult relaxed = s.solve(m, w);
  PetscOptionsSetValue(nullptr, "-softdeca_partial_relax", "0");
  const SampleResult cut_back = s.solve(m, w);
  PetscOptionsClearValue(nullptr, "-softdeca_partial_relax");
  PetscOptionsClearValue(nullptr, "-softdeca_untangle_rings");
  ASSERT_TRUE(relaxed.stats.valid) << relaxed.stats.snes_reason << " " << relaxed.stats.start_note;
  ASSERT_TRUE(cut_back.stats.valid) << cut_back.stats.snes_reason << " " << cut_back.stats.start_note;
  EXPECT_EQ(relaxed.stats.start, "warm") << relaxed.stats.start_note;
  EXPECT_NE(relaxed.stats.start_note.find("relaxed there"), std::string::npos) << relaxed.stats.start_note;
  EXPECT_EQ(cut_back.stats.start_note.find("relaxed there"), std::string::npos) << cut_back.stats.start_note;
  EXPECT_LT(relaxed.stats.newton_iterations, cut_back.stats.newton_iterations);
  EXPECT_LT(max_distance(relaxed.embedded, cut_back.embedded), 1e-4);  // mm: both within the solver tolerance
  std::printf("relaxed: %s; %d Newton its, %d cutbacks, %.2f s; cut back (%s): %d its, %d cutbacks, %.2f s; "
              "max |relaxed - cut back| %.2e mm\n",
              relaxed.stats.start_note.c_str(), relaxed.stats.newton_iterations, relaxed.stats.cutbacks,
              relaxed.stats.seconds, cut_back.stats.start.c_str(), cut_back.stats.newton_iterations,
              cut_back.stats.cutbacks, cut_back.stats.seconds, max_distance(relaxed.embedded, cut_back.embedded));
}
