// Procedural template geometry time (issue 2): build_template_geometry at the default skin edge
// (3 mm) and a coarse one. The per-stage split (skin Mesh_3, remesh, cranium, mandible, muscles)
// is in the log lines of the run (wall and CPU seconds).
#include <benchmark/benchmark.h>

#include "lhm/pipeline.hpp"

using namespace softdeca;

static void BM_BuildTemplateGeometry(benchmark::State& state) {
  lhm::TemplateOptions opt;
  opt.skin_edge_mm = static_cast<double>(state.range(0));
  for (auto _ : state) {
    lhm::HeadModel m;
    lhm::build_template_geometry(m, opt);
    state.counters["skin_vertices"] = m.skin.num_vertices();
    state.counters["skull_vertices"] = m.skull.num_vertices();
    state.counters["muscle_vertices"] = m.muscles.num_vertices();
    // Coordinate sums: a cheap fingerprint to see whether a speed-up changed the geometry.
    state.counters["skin_sum"] = m.skin.V.sum();
    state.counters["skull_sum"] = m.skull.V.sum();
  }
}
BENCHMARK(BM_BuildTemplateGeometry)->Arg(3)->Arg(5)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
