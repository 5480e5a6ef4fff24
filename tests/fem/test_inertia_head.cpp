// Effect "inertia" on the head: the example scene inputs/scenes/dynamics.toml (level 3, one layer
// per tissue; an abrupt smile held for the rest of the sequence) overshoots the smile's static
// equilibrium and settles on it. The static equilibrium is the same solver's next solve after
// restart_sequence() (a static solve by definition of the effect); started from the sample's own
// warm start instead of the last state it reaches the same equilibrium (no mass, no history).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <vector>

#include "fem/activation.hpp"
#include "fem/head_scene.hpp"
#include "fem/head_solver.hpp"
#include "fem/petsc_session.hpp"
#include "lhm/pipeline.hpp"

using namespace softdeca;
using namespace softdeca::fem;

namespace {

TEST(InertiaHead, AnAbruptSmileOvershootsAndSettles) {
  PetscSession petsc;
  const std::filesystem::path file = std::filesystem::path(SOFTDECA_SOURCE_DIR) / "inputs" / "scenes" / "dynamics.toml";
  const HeadScene sc = parse_head_scene(toml::parse_file(file.string()), file);
  ASSERT_TRUE(sc.sequence);
  ASSERT_GE(sc.frames.size(), 10u);
  const lhm::HeadModel head = lhm::build_template(sc.template_options);
  set_activation_cache_file(std::filesystem::path(SOFTDECA_BINARY_DIR) / "tests" / "fem" / "inertia_activation.h5");
  HeadSolver solver(head, sc.effects, MPI_COMM_SELF, file.string(), sc.skull);
  solver.set_skin_detail(sc.skin_detail);

  std::vector<RowMatX3d> skin;  // the FEM skin (embedding of the nodes) per frame
  std::optional<RowMatX3d> previous;
  for (std::size_t i = 0; i < sc.frames.size(); ++i) {
    const SampleResult r = solve_head_frame(solver, sc, i, previous ? &*previous : nullptr);
    ASSERT_TRUE(r.stats.valid) << "frame " << i << ": " << r.stats.snes_reason << " " << r.stats.start_note;
    previous = solver.node_positions();
    skin.push_back(r.embedded);
  }
  const Json fx = solver.report()["inertia"];
  EXPECT_EQ(fx["restarts"].get<int>(), 0);
  // The held expression's static equilibrium: a static solve from the last state.
  solver.restart_sequence();
  const SampleResult equilibrium = solver.solve(sc.materials, sc.frames.back().weights, sc.controls, &*previous);
  ASSERT_TRUE(equilibrium.stats.valid);
  // The same static solve without the last state (the shapes' warm start, HeadSolver::solve):
  // no mass and no history may enter it, so both starts reach one equilibrium, and the largest
  // static skin motion below is that of the scene's static problem (materials, targets, skull).
  solver.restart_sequence();
  const SampleResult from_shapes = solver.solve(sc.materials, sc.frames.back().weights, sc.controls, nullptr);
  ASSERT_TRUE(from_shapes.stats.valid);
  const double start_gap = (from_shapes.embedded - equilibrium.embedded).rowwise().norm().maxCoeff();
  std::printf("static equilibrium from the last state / from the shapes' warm start: %d / %d Newton its, largest gap %.2e mm\n",
              equilibrium.stats.newton_iterations, from_shapes.stats.newton_iterations, start_gap);
  EXPECT_LT(start_gap, 1e-3);

  // Progress toward the equilibrium per frame: sum_v (x_v - X_v) . d_v / sum_v |d_v|^2, d = the
  // equilibrium's displacement (1 = there; rig_share's formula with the equilibrium as target).
  std::vector<double> share;
  for (const RowMatX3d& s : skin) share.push_back(rig_share(head.skin.V, s, equilibrium.embedded));
  const auto peak = std::max_element(share.begin(), share.end());
  const double last = share.back();
  const double move = (equilibrium.embedded - head.skin.V).rowwise().norm().maxCoeff();
  std::printf("dynamics.toml: %zu frames, scheme %s, h = %.4g s, damping %.3g/s; largest static skin motion %.2f mm\n",
              sc.frames.size(), sc.materials.inertia.scheme.c_str(), sc.materials.inertia.time_step,
              sc.materials.inertia.damping, move);
  std::printf("progress toward the equilibrium per frame:");
  for (double s : share) std::printf(" %.3f", s);
  std::printf("\novershoot %.1f %% (frame %td), last frame %.4f; kinetic energy last/peak %.3g\n", 100 * (*peak - 1),
              peak - share.begin(), last, fx["final_to_peak_kinetic_energy"].get<double>());
  EXPECT_GT(*peak, 1.05);                  // overshoots by more than 5 %
  EXPECT_LT(peak - share.begin(), static_cast<long>(share.size()) / 2);  // early, not at the end
  EXPECT_NEAR(last, 1.0, 0.02);            // and settles on the equilibrium
  EXPECT_LT(fx["final_to_peak_kinetic_energy"].get<double>(), 0.01);
}

}  // namespace
