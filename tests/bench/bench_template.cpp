// Template generation time per level (figures for issue 2): build_template at levels 4 and 5
// with 2 layers per tissue; counters carry the tet count and the stage times.
#include <benchmark/benchmark.h>

#include "lhm/pipeline.hpp"

using namespace softdeca;

static void BM_BuildTemplate(benchmark::State& state) {
  lhm::TemplateOptions opt;
  opt.level = static_cast<int>(state.range(0));
  opt.layers = 2;
  for (auto _ : state) {
    Json timings;
    lhm::HeadModel m = lhm::build_template(opt, &timings);
    state.counters["tets"] = m.tets.mesh.num_tets();
    for (auto it = timings.begin(); it != timings.end(); ++it) state.counters[it.key() + "_s"] = it.value().get<double>();
  }
}
BENCHMARK(BM_BuildTemplate)->Arg(4)->Arg(5)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK_MAIN();
