// The int16 tile product shared by the support_i16 and fused_i16 kernels (src/infer/src/fused.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

namespace softdeca::infer::detail {

/// y_i = sum_k a_k q_k(i) for i < R (R a multiple of 8), q_k(i) = q[k * R + i]: y stays in L1, q
/// is read once in storage order, four vectors per pass. An AVX2 + FMA version where the CPU has
/// both (picked once at run time under GCC/Clang on x86-64), the portable loop elsewhere.
void i16_tile_sums(const std::int16_t* q, const float* a, std::size_t K, std::size_t R, float* y);

}  // namespace softdeca::infer::detail
