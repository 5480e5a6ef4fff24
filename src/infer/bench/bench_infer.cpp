// Per-frame cost of the inference library at about the default skin's size (V = 24,837, the skin
// when docs/inference-model-format.md's tables were measured; today's template skin has 24,269), K = 32, rig
// deltas 3.5 % non-zero (synthetic: the library cannot read the simulator's files), and with
// --model=FILE.sdm the same pieces for a trained model (each correction kernel, the small
// network alone, the linear rig alone in the sparse and the blocked layout, set_identity and
// set_material, evaluate with the rig pruned at the default threshold and unpruned):
//   bench_infer [--model=FILE.sdm ...] [--benchmark_out=infer.json --benchmark_out_format=json]
// Compare ratios within one run: evaluate / the faster of rig/sparse and rig/blocked is the
// figure of merit (issue 10: at most 2).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "../tests/synthetic_model.hpp"
#include "softdeca/infer/rig.hpp"

using namespace softdeca::infer;

namespace {

// support: share of vertices where the correction basis is non-zero (1 = dense basis);
// window: share of vertices each basis vector spans (1 = all).
std::shared_ptr<const Model> model_with(double support, double window, CorrectionKernel kernel) {
  testing::SyntheticSpec spec;
  spec.V = 24837;
  spec.K = 32;
  spec.d_id = 16;
  spec.d_mat = 8;
  spec.hyper_hidden = 64;
  spec.main_hidden = 64;
  spec.rig_density = 0.035;
  spec.corr_support = support;
  spec.corr_window = window;
  return Model::from_file(testing::synthetic_model(spec), "synthetic", kernel);
}

// The dense basis (the worst case), a basis zero outside 25 % of the vertices, and bases whose
// every vector spans its own 10 % or 5 % of the vertices.
const std::shared_ptr<const Model>& dense_model() {
  static const auto m = model_with(1.0, 1.0, CorrectionKernel::automatic);
  return m;
}
const std::shared_ptr<const Model>& local_model() {
  static const auto m = model_with(0.25, 1.0, CorrectionKernel::automatic);
  return m;
}
const std::shared_ptr<const Model>& window_model() {
  static const auto m = model_with(1.0, 0.1, CorrectionKernel::automatic);
  return m;
}
const std::shared_ptr<const Model>& window5_model() {
  static const auto m = model_with(1.0, 0.05, CorrectionKernel::automatic);
  return m;
}
const std::shared_ptr<const Model>& window_model_dense_kernel() {
  static const auto m = model_with(1.0, 0.1, CorrectionKernel::dense);
  return m;
}

std::vector<float> frame_weights() {
  testing::Random rnd(1);
  std::vector<float> w(52);
  for (auto& x : w) x = rnd.uniform(0.0f, 1.0f);  // every shape active: the worst case
  return w;
}

void BM_Evaluate(benchmark::State& state, const std::shared_ptr<const Model>& (*which)()) {
  Context ctx(which());
  const auto w = frame_weights();
  for (auto _ : state) benchmark::DoNotOptimize(ctx.evaluate(w));
  state.counters["V"] = double(ctx.model().num_vertices());
  state.counters["support"] = double(ctx.model().correction_support().size()) / ctx.model().num_vertices();
  state.counters["density"] = ctx.model().correction_density();
  state.counters["kernel"] = double(int(ctx.model().correction_kernel()));
}
BENCHMARK_CAPTURE(BM_Evaluate, dense_correction, dense_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Evaluate, support_25pct, local_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Evaluate, windows_10pct_sparse, window_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Evaluate, windows_5pct_sparse, window5_model)->Unit(benchmark::kMillisecond);

void BM_RigSparse(benchmark::State& state) {
  Context ctx(dense_model());
  const auto w = frame_weights();
  std::vector<float> out(3 * ctx.model().num_vertices());
  for (auto _ : state) {
    ctx.linear_rig_sparse(w.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["density"] = ctx.rig_density();
}
BENCHMARK(BM_RigSparse)->Unit(benchmark::kMillisecond);

// x = N0 + D^T w with the deltas as one dense 3V by 52 column-major matrix (a GEMV).
void time_dense_rig(benchmark::State& state, const ModelFile& f) {
  const Eigen::Map<const Eigen::MatrixXf> D(f.rig_deltas.data(), f.rig_deltas.cols(), f.rig_deltas.rows());
  const auto wv = frame_weights();
  const Eigen::Map<const Eigen::VectorXf> w(wv.data(), 52);
  Eigen::VectorXf out(D.rows());
  for (auto _ : state) {
    out = f.rig_neutral;
    out.noalias() += D * w;
    benchmark::DoNotOptimize(out.data());
  }
}
void BM_RigDense(benchmark::State& state) { time_dense_rig(state, dense_model()->file()); }
BENCHMARK(BM_RigDense)->Unit(benchmark::kMillisecond);

void BM_Correction(benchmark::State& state, const std::shared_ptr<const Model>& (*which)()) {
  Context ctx(which());
  const auto w = frame_weights();
  std::vector<float> out(3 * ctx.model().num_vertices(), 0.0f);
  for (auto _ : state) {
    ctx.add_correction(ctx.correction_coefficients(w.data()), out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK_CAPTURE(BM_Correction, dense, dense_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Correction, support_25pct, local_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Correction, windows_10pct_sparse, window_model)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Correction, windows_10pct_dense_kernel, window_model_dense_kernel)->Unit(benchmark::kMillisecond);

void BM_SetIdentity(benchmark::State& state) {
  Context ctx(dense_model());
  const ModelFile& f = dense_model()->file();
  for (auto _ : state) ctx.set_identity(f.rig_neutral, f.rig_deltas);
}
BENCHMARK(BM_SetIdentity)->Unit(benchmark::kMillisecond);

void BM_SetMaterial(benchmark::State& state) {
  Context ctx(dense_model());
  std::vector<double> p(ctx.material());
  for (auto _ : state) {
    p[0] += 1e-3;
    ctx.set_material(p);
  }
}
BENCHMARK(BM_SetMaterial)->Unit(benchmark::kMillisecond);

void BM_Load(benchmark::State& state) {
  const std::string path = "/tmp/bench_infer_model.sdm";
  dense_model()->file().write(path);
  for (auto _ : state) benchmark::DoNotOptimize(Model::load(path));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  std::fseek(f, 0, SEEK_END);
  state.counters["file_MB"] = double(std::ftell(f)) / 1e6;
  std::fclose(f);
  std::remove(path.c_str());
}
BENCHMARK(BM_Load)->Unit(benchmark::kMillisecond)->Iterations(3);

// ---- a trained model (--model=FILE.sdm): where evaluate()'s time goes ----
const char* kernel_label(CorrectionKernel k) {
  switch (k) {
    case CorrectionKernel::dense: return "dense";
    case CorrectionKernel::support: return "support";
    case CorrectionKernel::sparse: return "sparse";
    case CorrectionKernel::support_i16: return "support_i16";
    case CorrectionKernel::fused_i16: return "fused_i16";
    case CorrectionKernel::fused_bf16: return "fused_bf16";
    default: return "automatic";
  }
}

void register_model_benchmarks(const std::string& path, const std::string& tag) {
  const auto automatic = Model::load(path);
  // The rig at the default pruning threshold (Context::kDefaultRigThreshold) and unpruned (0).
  for (const float threshold : {Context::kDefaultRigThreshold, 0.0f}) {
    const std::string suffix = threshold > 0 ? "" : "/unpruned";
    benchmark::RegisterBenchmark((tag + "evaluate/" + kernel_label(automatic->correction_kernel()) + suffix).c_str(),
                                 [automatic, threshold](benchmark::State& state) {
      Context ctx(automatic);
      ctx.set_rig_threshold(threshold);
      ctx.set_identity(automatic->file().rig_neutral, automatic->file().rig_deltas);
      const auto w = frame_weights();
      for (auto _ : state) benchmark::DoNotOptimize(ctx.evaluate(w));
      state.counters["V"] = double(automatic->num_vertices());
      state.counters["K"] = double(automatic->num_corrections());
      state.counters["support"] = double(automatic->correction_support().size());
      state.counters["density"] = automatic->correction_density();
      state.counters["rig_density"] = ctx.rig_density();
      state.counters["prune_bound_mm"] = ctx.rig_prune_bound_mm();
    })->Unit(benchmark::kMillisecond);
  }
  // set_identity (IDPCA projection, rig pruning and blocking, hypernetwork) and set_material
  // (hypernetwork) with the automatic kernel; file_MB = the model file's size.
  benchmark::RegisterBenchmark((tag + "set_identity").c_str(), [automatic, path](benchmark::State& state) {
    Context ctx(automatic);
    for (auto _ : state) ctx.set_identity(automatic->file().rig_neutral, automatic->file().rig_deltas);
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f) {
      std::fseek(f, 0, SEEK_END);
      state.counters["file_MB"] = double(std::ftell(f)) / 1e6;
      std::fclose(f);
    }
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark((tag + "set_material").c_str(), [automatic](benchmark::State& state) {
    Context ctx(automatic);
    std::vector<double> p(ctx.material());
    for (auto _ : state) {
      p[0] *= 1.0 + 1e-6;
      ctx.set_material(p);
    }
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark((tag + "network").c_str(), [automatic](benchmark::State& state) {
    Context ctx(automatic);
    const auto w = frame_weights();
    for (auto _ : state) benchmark::DoNotOptimize(ctx.correction_coefficients(w.data()));
  })->Unit(benchmark::kMillisecond);
  std::vector<CorrectionKernel> kernels = {CorrectionKernel::dense, CorrectionKernel::support, CorrectionKernel::sparse};
  const bool int16_basis = automatic->file().corr_scale.size() > 0, bf16_basis = automatic->file().corr_bfloat16;
  if (int16_basis) kernels.insert(kernels.end(), {CorrectionKernel::support_i16, CorrectionKernel::fused_i16});
  if (bf16_basis) kernels.push_back(CorrectionKernel::fused_bf16);
  // evaluate() with every int16 kernel that automatic did not pick (the rig pruned by default)
  for (CorrectionKernel k : kernels) {
    if (!int16_basis || k == automatic->correction_kernel() ||
        (k != CorrectionKernel::support_i16 && k != CorrectionKernel::fused_i16))
      continue;
    const auto m = Model::load(path, k);
    benchmark::RegisterBenchmark((tag + "evaluate/" + kernel_label(k)).c_str(), [m](benchmark::State& state) {
      Context ctx(m);
      const auto w = frame_weights();
      for (auto _ : state) benchmark::DoNotOptimize(ctx.evaluate(w));
      state.counters["K"] = double(m->num_corrections());
    })->Unit(benchmark::kMillisecond);
  }
  for (CorrectionKernel k : kernels) {
    const auto m = k == automatic->correction_kernel() ? automatic : Model::load(path, k);
    benchmark::RegisterBenchmark((tag + "correction/" + kernel_label(k)).c_str(), [m](benchmark::State& state) {
      Context ctx(m);
      const auto w = frame_weights();
      std::vector<float> c(m->num_corrections());
      std::memcpy(c.data(), ctx.correction_coefficients(w.data()), c.size() * sizeof(float));
      std::vector<float> out(3 * m->num_vertices(), 0.0f);
      for (auto _ : state) {
        ctx.add_correction(c.data(), out.data());
        benchmark::DoNotOptimize(out.data());
      }
      state.counters["MB_read"] = m->correction_kernel() == CorrectionKernel::sparse
          ? 4e-6 * (double(m->correction_sparse().rows.size()) + double(m->correction_sparse().values.size()))
          : m->correction_kernel() == CorrectionKernel::support_i16 ? 2e-6 * double(m->correction_i16().size())
          : m->fused()                                              ? 2e-6 * double(m->correction_fused().q.size())
                                                                    : 4e-6 * double(m->correction_basis().size());
    })->Unit(benchmark::kMillisecond);
  }
  for (const float threshold : {Context::kDefaultRigThreshold, 0.0f}) {
    benchmark::RegisterBenchmark((tag + (threshold > 0 ? "rig/sparse" : "rig/sparse_unpruned")).c_str(),
                                 [automatic, threshold](benchmark::State& state) {
      Context ctx(automatic);
      ctx.set_rig_threshold(threshold);
      ctx.set_identity(automatic->file().rig_neutral, automatic->file().rig_deltas);
      const auto w = frame_weights();
      std::vector<float> out(3 * automatic->num_vertices());
      for (auto _ : state) {
        ctx.linear_rig_sparse(w.data(), out.data());
        benchmark::DoNotOptimize(out.data());
      }
      state.counters["density"] = ctx.rig_density();
      state.counters["prune_bound_mm"] = ctx.rig_prune_bound_mm();
    })->Unit(benchmark::kMillisecond);
  }
  // The rig alone in fused_i16's vertex-block layout (what evaluate() runs there, less U c).
  if (int16_basis || bf16_basis) {
    const auto fused = Model::load(path, bf16_basis ? CorrectionKernel::fused_bf16 : CorrectionKernel::fused_i16);
    benchmark::RegisterBenchmark((tag + "rig/blocked").c_str(), [fused](benchmark::State& state) {
      Context ctx(fused);
      const auto w = frame_weights();
      std::vector<float> out(3 * fused->num_vertices());
      for (auto _ : state) {
        ctx.linear_rig_blocked(w.data(), out.data());
        benchmark::DoNotOptimize(out.data());
      }
      state.counters["density"] = ctx.rig_density();
    })->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark((tag + "rig/dense").c_str(), [automatic](benchmark::State& state) {
    time_dense_rig(state, automatic->file());
  })->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  // --model=FILE.sdm is ours; everything else goes to Google Benchmark.
  // Several --model flags: each model's benchmarks are named model<i>/... in the order given.
  std::vector<char*> args;
  std::vector<std::string> models;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::strncmp(argv[i], "--model=", 8) == 0) models.push_back(argv[i] + 8);
    else args.push_back(argv[i]);
  }
  int n = int(args.size());
  for (std::size_t i = 0; i < models.size(); ++i) {
    try {
      std::printf("model%zu = %s\n", i, models[i].c_str());
      register_model_benchmarks(models[i], "model" + std::to_string(i) + "/");
    } catch (const Error& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  }
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
