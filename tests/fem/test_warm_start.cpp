// Where a head solve starts (HeadSolver::solve, SolveControls::start) and the skin detail layer,
// on the sphere test head (level 2, one layer): the warm start X + sum_i w_i u_i reaches the same
// state as the load continuation from rest in fewer Newton iterations; a sequence starts from
// the previous frame; a single shape at weight 1 with no other effect reproduces the rig to
// 0.01 mm with the detail layer (and not without it); the activation cache keeps the node
// extensions bitwise.
#include <gtest/gtest.h>
#include <mpi.h>

#include <filesystem>
#include <string>
#include <unistd.h>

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
double max_distance(const RowMatX3d& a, const RowMatX3d& b) { return (a - b).rowwise().norm().maxCoeff(); }
SolveControls with_start(SolveStart s) {
  SolveControls c;
  c.start = s;
  return c;
}
}  // namespace

// With volumetric targets (isochoric_muscle = isochoric_fat = false) the start X + sum_i w_i u_i
// is the shape the targets ask for, and Newton needs fewer iterations from it than the
// continuation. With isochoric targets (the muscle layer's until physics version 5, the fat's
// since) the start is farther off: on this sphere head the smile took
// 12 warm iterations against 6 of the continuation (measured 2026-12-17), so for the default only
// the state is checked (WarmStart.DefaultTargetsReachTheSameState); at L4-K2 the warm start is
// still 3.1x faster (docs/fem-head.md, bench solve).
TEST(WarmStart, SameStateAsTheRestContinuationInFewerNewtonIterations) {
  PetscSession petsc;
  HeadSolver s(head(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  HeadMaterials volumetric;
  volumetric.isochoric_muscle = volumetric.isochoric_fat = false;
  for (const char* text : {"mouthSmileLeft=1", "jawOpen=0.3, mouthSmileLeft=0.7"}) {
    SCOPED_TRACE(text);
    const auto w = lhm::parse_weights(text, "test");
    const SampleResult warm = s.solve(volumetric, w);
    const SampleResult rest = s.solve(volumetric, w, with_start(SolveStart::kRest));
    ASSERT_TRUE(warm.stats.valid) << warm.stats.snes_reason << " " << warm.stats.start_note;
    ASSERT_TRUE(rest.stats.valid) << rest.stats.snes_reason;
    EXPECT_EQ(warm.stats.start, "warm") << warm.stats.start_note;
    EXPECT_EQ(rest.stats.start, "rest continuation");
    EXPECT_EQ(warm.stats.load_steps, 1);
    EXPECT_LT(warm.stats.newton_iterations, rest.stats.newton_iterations);
    EXPECT_LT(max_distance(warm.embedded, rest.embedded), 1e-5);  // mm: the solver tolerance, not the start
    std::printf("%s: warm %d Newton its, rest continuation %d (%d load steps), max |warm - rest| %.2e mm\n", text,
                warm.stats.newton_iterations, rest.stats.newton_iterations, rest.stats.load_steps,
                max_distance(warm.embedded, rest.embedded));
  }
}

TEST(WarmStart, DefaultTargetsReachTheSameState) {
  PetscSession petsc;
  HeadSolver s(head(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const auto w = lhm::parse_weights("mouthSmileLeft=1", "test");
  const SampleResult warm = s.solve(HeadMaterials{}, w);
  const SampleResult rest = s.solve(HeadMaterials{}, w, with_start(SolveStart::kRest));
  ASSERT_TRUE(warm.stats.valid) << warm.stats.start_note;
  ASSERT_TRUE(rest.stats.valid);
  EXPECT_LT(max_distance(warm.embedded, rest.embedded), 1e-5);
  std::printf("default targets: warm (%s) %d Newton its, rest continuation %d\n", warm.stats.start.c_str(),
              warm.stats.newton_iterations, rest.stats.newton_iterations);
}

TEST(WarmStart, WithoutMusclesTheSolveContinuesFromRest) {
  PetscSession petsc;
  HeadSolver s(head(), {"elasticity", "jaw"}, MPI_COMM_SELF);
  const SampleResult r = s.solve(HeadMaterials{}, lhm::parse_weights("jawOpen=0.3", "test"));
  EXPECT_TRUE(r.stats.valid);
  EXPECT_EQ(r.stats.start, "rest continuation");
  EXPECT_NE(r.stats.start_note.find("muscles"), std::string::npos) << r.stats.start_note;
  EXPECT_FALSE(s.skin_detail());  // no extensions: the output skin is the FEM skin
  EXPECT_EQ(r.skin, r.embedded);
}

TEST(WarmStart, SequenceStartsFromThePreviousFrame) {
  PetscSession petsc;
  HeadSolver s(head(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  const auto w1 = lhm::parse_weights("mouthSmileLeft=0.8", "test");
  const auto w2 = lhm::parse_weights("mouthSmileLeft=1", "test");
  const SampleResult first = s.solve(HeadMaterials{}, w1);
  ASSERT_TRUE(first.stats.valid);
  const RowMatX3d previous = s.node_positions();
  const SampleResult next = s.solve(HeadMaterials{}, w2, with_start(SolveStart::kPrevious), &previous);
  const SampleResult alone = s.solve(HeadMaterials{}, w2);
  ASSERT_TRUE(next.stats.valid);
  EXPECT_EQ(next.stats.start, "previous");
  EXPECT_LT(max_distance(next.embedded, alone.embedded), 1e-5);
  // Without a previous state "previous" is the shapes start.
  EXPECT_EQ(s.solve(HeadMaterials{}, w2, with_start(SolveStart::kPrevious)).stats.start, "warm");
  // A previous state of the wrong size is a programming error, not a silent rest start.
  const RowMatX3d wrong = RowMatX3d::Zero(3, 3);
  EXPECT_THROW(s.solve(HeadMaterials{}, w2, with_start(SolveStart::kPrevious), &wrong), std::invalid_argument);
}

// A warm solve keeps its SNES, KSP and GAMG hierarchy for the next (SolveControls::
// keep_warm_solver, the default): the next sample, with other weights and other materials, ends
// bitwise where a solver that never solved before ends (the aggregation depends on the matrix
// pattern only), with the same Newton iterations; ":fresh" (keep_warm_solver = false) is the same.
TEST(WarmStart, KeptSolverGivesTheResultOfANewOne) {
  PetscSession petsc;
  HeadSolver kept(head(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  HeadSolver fresh(head(), {"elasticity", "muscles", "jaw"}, MPI_COMM_SELF);
  HeadMaterials stiffer;
  stiffer.fat.youngs_kpa *= 3.0;
  const SampleResult first = kept.solve(HeadMaterials{}, lhm::parse_weights("mouthSmileLeft=1", "test"));
  ASSERT_TRUE(first.stats.valid) << first.stats.start_note;
  const auto w = lhm::parse_weights("jawOpen=0.2, browInnerUp=1, mouthSmileRight=0.5", "test");
  const SampleResult second = kept.solve(stiffer, w);
  SolveControls new_solver;
  new_solver.keep_warm_solver = false;
  const SampleResult alone = fresh.solve(stiffer, w, new_solver);
  ASSERT_TRUE(second.stats.valid) << second.stats.start_note;
  ASSERT_TRUE(alone.stats.valid) << alone.stats.start_note;
  EXPECT_EQ(second.stats.start, alone.stats.start);
  EXPECT_EQ(second.stats.newton_iterations, alone.stats.newton_iterations);
  EXPECT_EQ(max_distance(second.skin, alone.skin), 0.0);
  const SampleResult again = fresh.solve(stiffer, w);  // kept from `alone` on
  EXPECT_EQ(max_distance(again.skin, alone.skin), 0.0);
}

// The detail layer adds D(w) - B sum_i w_i u_i. A single shape at weight 1 whose every tet targets
// its extension (fat_targeting 1, non-isochoric targets, no jaw) has the extension as its
// zero-energy state, so FEM skin + layer = the rig.
TEST(SkinDetail, SingleShapeReproducesTheRigWithTheLayerOnly) {
  PetscSession petsc;
  HeadSolver s(head(), {"elasticity", "muscles"}, MPI_COMM_SELF);
  HeadMaterials m;
  m.fat_targeting = 1.0;
  m.isochoric_muscle = m.isochoric_fat = false;
  const auto w = lhm::parse_weights("mouthSmileLeft=1", "test");
  ASSERT_TRUE(s.skin_detail());
  const SampleResult on = s.solve(m, w);
  ASSERT_TRUE(on.stats.valid) << on.stats.snes_reason;
  const double with_layer = max_distance(on.skin, on.linear), without = max_distance(on.embedded, on.linear);
  std::printf("single shape: max |skin - rig| %.2e mm with the detail layer, %.3f mm without\n", with_layer, without);
  EXPECT_LT(with_layer, 0.01);
  EXPECT_GT(without, 0.1);  // the sphere's coarse tets cannot carry the rig alone
  EXPECT_GT(rig_share(head().skin.V, on.skin, on.linear), rig_share(head().skin.V, on.embedded, on.linear));
  // From rest the continuation reaches the extension too (to the solver tolerance).
  const SampleResult from_rest = s.solve(m, w, with_start(SolveStart::kRest));
  ASSERT_TRUE(from_rest.stats.valid);
  EXPECT_LT(max_distance(from_rest.skin, from_rest.linear), 0.01);
  s.set_skin_detail(false);
  const SampleResult off = s.solve(m, w);
  EXPECT_EQ(off.skin, off.embedded);
  EXPECT_LT(max_distance(off.embedded, on.embedded), 1e-12);  // the layer changes the output, not the solve
}

TEST(ActivationCache, KeepsTheNodeExtensionsBitwise) {
  PetscSession petsc;
  const SkullConstraints skull = build_skull_constraints(head());
  const ActivationData computed = compute_activation(head(), {}, &skull);
  ASSERT_TRUE(computed.node_extension);
  ASSERT_EQ(computed.node_extension->size(), 52u);
  EXPECT_EQ((*computed.node_extension)[0].rows(), head().tets.mesh.num_nodes());
  EXPECT_EQ(find_node_extensions(computed.model_hash), computed.node_extension);  // registered, not copied
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("warm_start_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  save_activation(computed, dir / "activation.h5");
  const auto loaded = load_activation(dir / "activation.h5", computed.model_hash);
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(loaded);
  ASSERT_TRUE(loaded->node_extension);
  for (int i = 0; i < 52; ++i) EXPECT_EQ((*loaded->node_extension)[i], (*computed.node_extension)[i]) << i;
  // sum_i w_i u_i of the loaded data: the jaw shape's extension carries the mandible's motion.
  std::array<double, 52> w{};
  w[lhm::arkit_index("jawOpen")] = 1.0;
  const RowMatX3d u = loaded->blend_extensions(w);
  EXPECT_GT(u.rowwise().norm().maxCoeff(), 0.1);
}
