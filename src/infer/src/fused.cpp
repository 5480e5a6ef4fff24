// The fused_i16 kernel: the linear rig and the int16 correction in one pass over blocks of
// FusedCorrection::kBlockVertices consecutive vertices. Per block b (vertices first .. first+n):
//   x_v = base_v + sum_s w_s D_sv + sum_k a_k q_kv,   a_k = scale_k c_k
// the block's 3n output floats are written from the base, then updated in L1 by the block's rig
// rows (shape after shape) and by its correction rows (one dense int16 tile, K vectors), so each
// output vertex leaves the cache once instead of once per kernel. fused_bf16 is the same pass
// with a bfloat16 tile (a_k = c_k; each value a float32 with zero lower 16 bits).
#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "softdeca/infer/rig.hpp"

#include "i16_tiles.hpp"

namespace softdeca::infer {

namespace {

constexpr std::uint32_t kB = FusedCorrection::kBlockVertices;

// y_i = sum_k a_k v(q_k(i)), i < R, the chunked layout of i16_tiles.hpp: per chunk of w rows,
// y_first..first+w = sum_k a_k v(q_k), each vector's w values read once in storage order; v the
// stored 16 bits' value (int16 or bfloat16). Portable version (the compiler vectorises the inner
// loop as it can).
template <class Value>
void chunked_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y, Value v) {
  for (std::size_t first = 0; first < R; first += detail::kI16ChunkRows) {
    const std::size_t w = std::min(detail::kI16ChunkRows, R - first);
    float* yc = y + first;
    std::fill(yc, yc + w, 0.0f);
    for (std::size_t k = 0; k < K; ++k, q += w)
      for (std::size_t i = 0; i < w; ++i) yc[i] += a[k] * v(q[i]);
  }
}

// bfloat16 b (16 bits) is the float32 with bits b << 16.
inline float bf16_value(std::int16_t b) {
  const std::uint32_t u = std::uint32_t(std::uint16_t(b)) << 16;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// An int16 tile (R a multiple of 8): y = sum_k a_k q_k.
void tile_sums_default(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  chunked_tile_sums(q, a, K, R, y, [](std::int16_t x) { return float(x); });
}

// A bfloat16 tile (R a multiple of 16): y = sum_k c_k b_k.
void bf16_tile_sums_default(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  chunked_tile_sums(q, a, K, R, y, bf16_value);
}

using TileSums = void (*)(const std::int16_t*, const float*, std::size_t, std::size_t, float*);

#if defined(__GNUC__) && defined(__x86_64__)
// One chunk of 8 N rows: N 8-wide sums s_n held in registers over all K vectors,
//   s_n += a_k * float(q_k(8n .. 8n+7))   (sign-extend 8 int16, convert, one FMA),
// so per 8 multiply-adds one load and no load or store of y; the former version (four vectors
// per pass over y in L1) spent a load and a store of y per 32 multiply-adds and was slower
// (docs/inference-model-format.md, "Speed of evaluate()").
template <int N>
__attribute__((target("avx2,fma"), always_inline)) inline void chunk_sums_avx2(const std::int16_t* q, const float* a,
                                                                             std::size_t K, float* y) {
  __m256 s[N];
#pragma GCC unroll 8
  for (int n = 0; n < N; ++n) s[n] = _mm256_setzero_ps();
  for (std::size_t k = 0; k < K; ++k, q += 8 * N) {
    const __m256 ak = _mm256_broadcast_ss(a + k);
#pragma GCC unroll 8
    for (int n = 0; n < N; ++n) {
      const __m128i q16 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(q + 8 * n));
      s[n] = _mm256_fmadd_ps(ak, _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(q16)), s[n]);
    }
  }
#pragma GCC unroll 8
  for (int n = 0; n < N; ++n) _mm256_storeu_ps(y + 8 * n, s[n]);
}

__attribute__((target("avx2,fma"))) void tile_sums_avx2_fma(const std::int16_t* q, const float* a, std::size_t K,
                                                            std::size_t R, float* y) {
  for (std::size_t first = 0; first < R; first += detail::kI16ChunkRows) {
    const std::size_t w = std::min(detail::kI16ChunkRows, R - first);
    switch (w / 8) {
      case 8: chunk_sums_avx2<8>(q, a, K, y + first); break;
      case 7: chunk_sums_avx2<7>(q, a, K, y + first); break;
      case 6: chunk_sums_avx2<6>(q, a, K, y + first); break;
      case 5: chunk_sums_avx2<5>(q, a, K, y + first); break;
      case 4: chunk_sums_avx2<4>(q, a, K, y + first); break;
      case 3: chunk_sums_avx2<3>(q, a, K, y + first); break;
      case 2: chunk_sums_avx2<2>(q, a, K, y + first); break;
      default: chunk_sums_avx2<1>(q, a, K, y + first); break;
    }
    q += K * w;
  }
}
// One bfloat16 chunk of 16 M rows: 16 values per load become two 8-wide floats by interleaving
// zero low halves in (unpacklo/hi_epi16: rows 0-3, 8-11 and 4-7, 12-15 of the 16), one FMA each;
// the lanes are put back in row order once per chunk. Per 8 multiply-adds: half a load, one
// shuffle, one FMA (the int16 chunk: a load, a sign extension and a conversion).
template <int M>
__attribute__((target("avx2,fma"), always_inline)) inline void chunk_sums_bf16_avx2(const std::int16_t* q,
                                                                                  const float* a, std::size_t K,
                                                                                  float* y) {
  const __m256i zero = _mm256_setzero_si256();
  __m256 lo[M], hi[M];
#pragma GCC unroll 4
  for (int m = 0; m < M; ++m) lo[m] = hi[m] = _mm256_setzero_ps();
  for (std::size_t k = 0; k < K; ++k, q += 16 * M) {
    const __m256 ak = _mm256_broadcast_ss(a + k);
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) {
      const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q + 16 * m));
      lo[m] = _mm256_fmadd_ps(ak, _mm256_castsi256_ps(_mm256_unpacklo_epi16(zero, b)), lo[m]);
      hi[m] = _mm256_fmadd_ps(ak, _mm256_castsi256_ps(_mm256_unpackhi_epi16(zero, b)), hi[m]);
    }
  }
#pragma GCC unroll 4
  for (int m = 0; m < M; ++m) {
    _mm256_storeu_ps(y + 16 * m, _mm256_permute2f128_ps(lo[m], hi[m], 0x20));
    _mm256_storeu_ps(y + 16 * m + 8, _mm256_permute2f128_ps(lo[m], hi[m], 0x31));
  }
}

__attribute__((target("avx2,fma"))) void bf16_tile_sums_avx2_fma(const std::int16_t* q, const float* a,
                                                                 std::size_t K, std::size_t R, float* y) {
  for (std::size_t first = 0; first < R; first += detail::kI16ChunkRows) {
    const std::size_t w = std::min(detail::kI16ChunkRows, R - first);
    switch (w / 16) {
      case 4: chunk_sums_bf16_avx2<4>(q, a, K, y + first); break;
      case 3: chunk_sums_bf16_avx2<3>(q, a, K, y + first); break;
      case 2: chunk_sums_bf16_avx2<2>(q, a, K, y + first); break;
      default: chunk_sums_bf16_avx2<1>(q, a, K, y + first); break;
    }
    q += K * w;
  }
}

bool has_avx2_fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
TileSums pick_tile_sums() { return has_avx2_fma() ? tile_sums_avx2_fma : tile_sums_default; }
TileSums pick_bf16_tile_sums() { return has_avx2_fma() ? bf16_tile_sums_avx2_fma : bf16_tile_sums_default; }
#else
TileSums pick_tile_sums() { return tile_sums_default; }
TileSums pick_bf16_tile_sums() { return bf16_tile_sums_default; }
#endif

const TileSums tile_sums = pick_tile_sums();
const TileSums bf16_sums = pick_bf16_tile_sums();

// The upper 16 bits of a bfloat16 value (a float32 whose lower 16 bits are zero).
std::int16_t bf16_bits(float value) {
  std::uint32_t u;
  std::memcpy(&u, &value, 4);
  return static_cast<std::int16_t>(std::uint16_t(u >> 16));
}

// x_v += y_(3j .. 3j+2) for the block's j-th support vertex v = local[j], j < m. Four vertices
// at a time, all their loads before their stores (x and y never overlap, which the compiler
// cannot know): per vertex an 8-byte add of x, y and a 4-byte add of z, the same float additions
// as three scalar ones. Measured on the K = 43 model (17,037 support vertices in 49 blocks, the
// scatter alone, pinned, CPU time): 0.022 ms against 0.038 ms for one vertex after the other.
inline void add_scattered(const float* __restrict y, const std::uint16_t* __restrict local, std::uint32_t m,
                          float* __restrict x) {
  std::uint32_t j = 0;
#if defined(__SSE2__)
  for (; j + 4 <= m; j += 4, y += 12) {
    float* xv[4];
    __m128 xy[4], z[4];
    for (int t = 0; t < 4; ++t) {
      xv[t] = x + 3 * std::size_t(local[j + t]);
      const __m128 yv = _mm_loadu_ps(y + 3 * t);  // reads one float past vertex j + 3: y has spare room
      xy[t] = _mm_add_ps(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(xv[t])), yv);
      z[t] = _mm_add_ss(_mm_load_ss(xv[t] + 2), _mm_movehl_ps(yv, yv));
    }
    for (int t = 0; t < 4; ++t) {
      _mm_storel_pi(reinterpret_cast<__m64*>(xv[t]), xy[t]);
      _mm_store_ss(xv[t] + 2, z[t]);
    }
  }
#endif
  for (; j < m; ++j, y += 3) {
    float* v = x + 3 * std::size_t(local[j]);
    v[0] += y[0];
    v[1] += y[1];
    v[2] += y[2];
  }
}

}  // namespace

void detail::i16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  tile_sums(q, a, K, R, y);
}

void detail::bf16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y) {
  bf16_sums(q, a, K, R, y);
}

void FusedCorrection::assign(const MatrixXfR& basis, const Eigen::VectorXf& scale,
                             const std::vector<std::uint32_t>& support, std::uint32_t V) {
  const std::size_t K = std::size_t(basis.rows()), blocks = (V + kB - 1) / kB;
  bf16 = scale.size() == 0;
  const std::size_t pad = bf16 ? 16 : 8;  // a bfloat16 load takes 16 rows
  q_start.assign(1, 0);
  local_start.assign(1, 0);
  local.clear();
  q.clear();
  auto s = support.begin();
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::uint32_t first = std::uint32_t(b * kB), end = std::min<std::uint32_t>(first + kB, V);
    const auto block_begin = s;
    while (s != support.end() && *s < end) local.push_back(std::uint16_t(*s++ - first));
    const std::size_t n = std::size_t(s - block_begin), R = (3 * n + pad - 1) / pad * pad;
    const std::size_t at = q.size();
    q.resize(at + K * R, 0);
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t i = 0; i < 3 * n; ++i) {
        const Eigen::Index col = 3 * Eigen::Index(block_begin[std::ptrdiff_t(i / 3)]) + Eigen::Index(i % 3);
        q[at + detail::i16_tile_index(k, i, K, R)] = bf16 ? bf16_bits(basis(Eigen::Index(k), col)) : static_cast<std::int16_t>(std::nearbyint(basis(Eigen::Index(k), col) / scale[Eigen::Index(k)]));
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
  const TileSums sums = fc.bf16 ? bf16_sums : tile_sums;
  float y[3 * kB + 16];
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
    sums(fc.q.data() + fc.q_start[b], a, K, R, y);
    const std::uint32_t j0 = fc.local_start[b], m = fc.local_start[b + 1] - j0;
    if (m == n) {  // every vertex of the block in the support: rows in order
      for (std::size_t i = 0; i < 3ull * n; ++i) x[i] += y[i];
    } else {
      add_scattered(y, fc.local.data() + j0, m, x);
    }
  }
}

void Context::add_correction_fused(const float* c, float* out) const {
  const FusedCorrection& fc = model_->correction_fused();
  const std::size_t K = model_->num_corrections();
  const float* scale = model_->file().corr_scale.data();
  float* a = support_values_.data();
  for (std::size_t k = 0; k < K; ++k) a[k] = fc.bf16 ? c[k] : scale[k] * c[k];
  const TileSums sums = fc.bf16 ? bf16_sums : tile_sums;
  float y[3 * kB + 16];
  for (std::size_t b = 0; b < fc.num_blocks(); ++b) {
    const std::size_t R = fc.rows(b, K);
    if (R == 0) continue;
    sums(fc.q.data() + fc.q_start[b], a, K, R, y);
    add_scattered(y, fc.local.data() + fc.local_start[b], fc.local_start[b + 1] - fc.local_start[b],
                  out + 3ull * b * kB);
  }
}

void Context::linear_rig_blocked(const float* weights, float* out) const {
  if (model_->correction_kernel() != CorrectionKernel::fused_i16 && model_->correction_kernel() != CorrectionKernel::fused_bf16)
    throw Error("linear_rig_blocked", "", "kernel",
                "not fused_i16 or fused_bf16 (the blocked rig exists for those models only)");
  fused_pass(weights, nullptr, out);
}

}  // namespace softdeca::infer
