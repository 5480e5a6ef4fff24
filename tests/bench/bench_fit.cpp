// Fit figures for issue 2: fit_model for one identity on the level-4 template (2 layers per
// tissue) with the per-stage split as counters, and the dense RBF solve for 500..3000 centres.
#include <benchmark/benchmark.h>

#include "lhm/pipeline.hpp"
#include "lhm/rbf.hpp"
#include "lhm/rig.hpp"
#include "template_fixture.hpp"

using namespace softdeca;

namespace {
const lhm::HeadModel& level4() { return fixtures::template_model(4, 2); }
}  // namespace

static void BM_FitIdentityLevel4(benchmark::State& state) {
  const lhm::HeadModel& t = level4();
  const TriMesh skin = lhm::identity_skin(t, lhm::sample_identities(7, 1)[0]);
  for (auto _ : state) {
    Json report;
    lhm::HeadModel m = lhm::fit_model(t, skin, "bench", {}, &report);
    benchmark::DoNotOptimize(m.skull.V.data());
    for (auto it = report["timings_s"].begin(); it != report["timings_s"].end(); ++it)
      state.counters[it.key() + "_s"] = it.value().get<double>();
    state.counters["touches_skin"] = report["fit"]["clearance"]["touches_skin"].get<bool>() ? 1 : 0;
  }
}
BENCHMARK(BM_FitIdentityLevel4)->Iterations(1)->Unit(benchmark::kSecond);

static void BM_RbfSolve(benchmark::State& state) {
  const lhm::HeadModel& t = level4();
  const TriMesh skin = lhm::identity_skin(t, lhm::sample_identities(7, 1)[0]);
  const std::vector<int> pick = lhm::farthest_point_sample(t.skin.V, static_cast<int>(state.range(0)));
  RowMatX3d C(pick.size(), 3), T(pick.size(), 3);
  for (std::size_t i = 0; i < pick.size(); ++i) C.row(i) = t.skin.V.row(pick[i]), T.row(i) = skin.V.row(pick[i]);
  for (auto _ : state) {
    lhm::RbfWarp w(C, T);
    benchmark::DoNotOptimize(&w);
    state.counters["centre_residual_mm"] = w.centre_residual();
  }
}
BENCHMARK(BM_RbfSolve)->Arg(500)->Arg(1000)->Arg(1500)->Arg(3000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
