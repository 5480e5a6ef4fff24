// The int16 tile product shared by the support_i16 and fused_i16 kernels (src/infer/src/fused.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace softdeca::infer::detail {

/// A tile holds K int16 vectors of R rows (R a multiple of 8) in chunks of kI16ChunkRows rows
/// (the last chunk the remaining R % 64): chunk after chunk, and within a chunk of w rows its K
/// vectors one after the other, so that one chunk's sums stay in registers while its K vectors
/// stream past in storage order.
inline constexpr std::size_t kI16ChunkRows = 64;

/// Where q_k(i), row i of vector k, lies in a tile of K vectors and R rows.
inline std::size_t i16_tile_index(std::size_t k, std::size_t i, std::size_t K, std::size_t R) {
  const std::size_t first = i / kI16ChunkRows * kI16ChunkRows, w = std::min(kI16ChunkRows, R - first);
  return first * K + k * w + (i - first);
}

/// y_i = sum_k a_k q_k(i) for i < R (R a multiple of 8) in the layout above: per chunk, its
/// (up to 64) sums in eight 8-wide registers over all K vectors, written once. An AVX2 + FMA
/// version where the CPU has both (picked once at run time under GCC/Clang on x86-64), the
/// portable loop elsewhere.
void i16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y);

/// The same sums for a bfloat16 tile (R a multiple of 16; q_k(i) the upper 16 bits of a float32
/// whose lower 16 bits are zero): the fused_bf16 kernel's product.
void bf16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y);

}  // namespace softdeca::infer::detail
