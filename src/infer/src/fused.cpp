// The fused_i16 kernel: the linear rig and the int16 correction in one pass over blocks of
// FusedCorrection::kBlockVertices consecutive vertices. Per block b (vertices first .. first+n):
//   x_v = base_v + sum_s w_s D_sv + sum_k a_k q_kv,   a_k = scale_k c_k
// the block's 3n output floats are written from the base, then updated in L1 by the block's rig
// rows (shape after shape) and by its correction rows (one dense int16 tile, K vectors), so each
// output vertex leaves the cache once instead of once per kernel.
#include <algorithm>
#include <cmath>

#include "softdeca/infer/rig.hpp"

#include "i16_tiles.hpp"

namespace softdeca::infer {

namespace {

constexpr std::uint32_t kB = FusedCorrection::kBlockVertices;

// y_i = sum_k a_k q_k(i), i < R (R a multiple of 8): four vectors per pass over y (in L1), each
// value read once in storage order.
inline __attribute__((always_inline)) void tile_sums_body(const std::int16_t* q, const float* a, std::size_t K,
                                                          std::size_t R, float* y) {
  std::fill(y, y + R, 0.0f);
  std::size_t k = 0;
  for (; k + 4 <= K; k += 4) {
    const float a0 = a[k], a1 = a[k + 1], a2 = a[k + 2], a3 = a[k + 3];
    const std::int16_t *q0 = q + k * R, *q1 = q0 + R, *q2 = q1 + R, *q3 = q2 + R;
    for (std::size_t i = 0; i < R; ++i)
      y[i] += a0 * float(q0[i]) + a1 * float(q1[i]) + a2 * float(q2[i]) + a3 * float(q3[i]);
  }
  for (; k < K; ++k) {
    const float ak = a[k];
    const std::int16_t* qk = q + k * R;
    for (std::size_t i = 0; i < R; ++i) y[i] += ak * float(qk[i]);
  }
}

void tile_sums_default(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  tile_sums_body(q, a, K, R, y);
}

using TileSums = void (*)(const std::int16_t*, const float*, std::size_t, std::size_t, float*);

#if defined(__GNUC__) && defined(__x86_64__)
// 8-wide int16 -> float conversion and fused multiply-adds where the CPU has both (chosen once at
// run time; the default path elsewhere).
__attribute__((target("avx2,fma"))) void tile_sums_avx2_fma(const std::int16_t* q, const float* a, std::size_t K,
                                                            std::size_t R, float* y) {
  tile_sums_body(q, a, K, R, y);
}
TileSums pick_tile_sums() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? tile_sums_avx2_fma : tile_sums_default;
}
#else
TileSums pick_tile_sums() { return tile_sums_default; }
#endif

const TileSums tile_sums = pick_tile_sums();

}  // namespace

void detail::i16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  tile_sums(q, a, K, R, y);
}

void FusedCorrection::assign(const MatrixXfR& basis, const Eigen::VectorXf& scale,
                             const std::vector<std::uint32_t>& support, std::uint32_t V) {
  const std::size_t K = std::size_t(basis.rows()), blocks = (V + kB - 1) / kB;
  q_start.assign(1, 0);
  local_start.assign(1, 0);
  local.clear();
  q.clear();
  auto s = support.begin();
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::uint32_t first = std::uint32_t(b * kB), end = std::min<std::uint32_t>(first + kB, V);
    const auto block_begin = s;
    while (s != support.end() && *s < end) local.push_back(std::uint16_t(*s++ - first));
    const std::size_t n = std::size_t(s - block_begin), R = (3 * n + 7) / 8 * 8;
    const std::size_t at = q.size();
    q.resize(at + K * R, 0);
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t i = 0; i < 3 * n; ++i) {
        const Eigen::Index col = 3 * Eigen::Index(block_begin[std::ptrdiff_t(i / 3)]) + Eigen::Index(i % 3);
        q[at + k * R + i] = static_cast<std::int16_t>(std::nearbyint(basis(Eigen::Index(k), col) / scale[Eigen::Index(k)]));
      }
    q_start.push_back(std::uint32_t(q.size()));
    local_start.push_back(std::uint32_t(local.size()));
  }
}

void FusedRig::assign(const VertexRowColumns& rig, std::uint32_t V) {
  const std::size_t blocks = (V + kB - 1) / kB, S = rig.num_columns();
  // per shape, a cursor into its (ascending) rows: block b takes the rows below its end
  std::vector<std::uint32_t> cursor(rig.start.begin(), rig.start.end() - 1);
  run_start.assign(1, 0);
  run_shape.clear();
  run_first.assign(1, 0);
  local.clear();
  values.clear();
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::uint32_t first = std::uint32_t(b * kB), end = std::min<std::uint32_t>(first + kB, V);
    for (std::size_t sh = 0; sh < S; ++sh) {
      std::uint32_t& e = cursor[sh];
      if (e >= rig.start[sh + 1] || rig.rows[e] >= end) continue;
      for (; e < rig.start[sh + 1] && rig.rows[e] < end; ++e) {
        local.push_back(std::uint16_t(rig.rows[e] - first));
        values.insert(values.end(), rig.values.begin() + 3 * std::ptrdiff_t(e), rig.values.begin() + 3 * std::ptrdiff_t(e) + 3);
      }
      run_shape.push_back(std::uint8_t(sh));
      run_first.push_back(std::uint32_t(local.size()));
    }
    run_start.push_back(std::uint32_t(run_shape.size()));
  }
}

void Context::fused_pass(const float* weights, const float* a, float* out) const {
  const FusedCorrection& fc = model_->correction_fused();
  const std::uint32_t V = model_->num_vertices();
  const std::size_t K = model_->num_corrections();
  const FusedRig& rig = rig_fused_;
  float y[3 * kB];
  for (std::size_t b = 0; b < fc.num_blocks(); ++b) {
    const std::uint32_t first = std::uint32_t(b * kB), n = std::min<std::uint32_t>(kB, V - first);
    float* x = out + 3ull * first;
    std::copy(base_.data() + 3 * std::ptrdiff_t(first), base_.data() + 3 * std::ptrdiff_t(first + n), x);
    if (weights)
      for (std::uint32_t r = rig.run_start[b]; r < rig.run_start[b + 1]; ++r) {
        const float w = weights[rig.run_shape[r]];
        if (w == 0.0f) continue;
        for (std::uint32_t e = rig.run_first[r]; e < rig.run_first[r + 1]; ++e) {
          float* xv = x + 3 * rig.local[e];
          const float* d = rig.values.data() + 3ull * e;
          xv[0] += w * d[0];
          xv[1] += w * d[1];
          xv[2] += w * d[2];
        }
      }
    const std::size_t R = fc.rows(b, K);
    if (!a || R == 0) continue;
    tile_sums(fc.q.data() + fc.q_start[b], a, K, R, y);
    const std::uint32_t j0 = fc.local_start[b], m = fc.local_start[b + 1] - j0;
    if (m == n) {  // every vertex of the block in the support: rows in order
      for (std::size_t i = 0; i < 3ull * n; ++i) x[i] += y[i];
    } else {
      for (std::uint32_t j = 0; j < m; ++j) {
        float* xv = x + 3 * fc.local[j0 + j];
        xv[0] += y[3 * j];
        xv[1] += y[3 * j + 1];
        xv[2] += y[3 * j + 2];
      }
    }
  }
}

void Context::add_correction_fused(const float* c, float* out) const {
  const FusedCorrection& fc = model_->correction_fused();
  const std::size_t K = model_->num_corrections();
  const float* scale = model_->file().corr_scale.data();
  float* a = support_values_.data();
  for (std::size_t k = 0; k < K; ++k) a[k] = scale[k] * c[k];
  float y[3 * kB];
  for (std::size_t b = 0; b < fc.num_blocks(); ++b) {
    const std::size_t R = fc.rows(b, K);
    if (R == 0) continue;
    tile_sums(fc.q.data() + fc.q_start[b], a, K, R, y);
    float* x = out + 3ull * b * kB;
    for (std::uint32_t j = 0, j0 = fc.local_start[b]; j0 + j < fc.local_start[b + 1]; ++j) {
      float* xv = x + 3 * fc.local[j0 + j];
      xv[0] += y[3 * j];
      xv[1] += y[3 * j + 1];
      xv[2] += y[3 * j + 2];
    }
  }
}

void Context::linear_rig_blocked(const float* weights, float* out) const {
  if (model_->correction_kernel() != CorrectionKernel::fused_i16)
    throw Error("linear_rig_blocked", "", "kernel", "not fused_i16 (the blocked rig exists for fused_i16 models only)");
  fused_pass(weights, nullptr, out);
}

}  // namespace softdeca::infer
