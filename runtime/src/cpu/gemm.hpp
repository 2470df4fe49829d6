#pragma once
// The CPU single-precision GEMM, for the gemm family and for any CPU kernel
// that reduces to a matrix product (im2col / implicit-GEMM convolution).
//
//   C[i][j] = act(alpha * sum_k A(i, k) * B(k, j) + beta * bias(i, j))
//
// A(i, k) = A[i * a_rs + k * a_cs] and B(k, j) = B[k * b_rs + j * b_cs]: any
// strides, so transposes need no copy. C is row-major with leading dimension
// ldc and must not overlap A, B or the bias. It parallelises with oneTBB in
// the caller's task arena (inside a CPU kernel: the backend's arena of
// UMWELT_THREADS threads).
//
// Packed micro-kernels for AVX-512 (8x32), AVX2+FMA (6x16) and a portable 4x8
// version, chosen once at run time (one portable binary). Each output sums its
// K products in k order within equal blocks of at most 384, the block sums in order:
// |C - exact| <= (K + 4) * eps * (|alpha| sum|a b| + |beta bias|) before act.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string_view>

#include "umwelt/export.hpp"

namespace umwelt::detail::cpu {

struct GemmEpilogue {
  float alpha = 1.f, beta = 0.f;
  // Added as beta * bias[i * bias_rs + j * bias_cs]; a stride 0 broadcasts
  // (per-row bias: rs = 1, cs = 0; per-column bias: rs = 0, cs = 1). nullptr: none.
  const float* bias = nullptr;
  std::ptrdiff_t bias_rs = 0, bias_cs = 0;
  std::uint32_t act = 0;  // UMW_ACT_* of umwelt_abi.h
  float slope = 0.01f;    // of leaky relu

  static GemmEpilogue row_bias(const float* b, std::uint32_t act = 0, float slope = 0.01f) {
    return {1.f, 1.f, b, 1, 0, act, slope};
  }
  static GemmEpilogue col_bias(const float* b, std::uint32_t act = 0, float slope = 0.01f) {
    return {1.f, 1.f, b, 0, 1, act, slope};
  }
};

UMWELT_INTERNAL_API void sgemm(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs,
                               std::ptrdiff_t a_cs, const float* B, std::ptrdiff_t b_rs, std::ptrdiff_t b_cs, float* C,
                               std::size_t ldc, const GemmEpilogue& epilogue = {});

// B supplied by the caller, for products whose B is never stored (implicit-GEMM
// convolution packs straight from the input volume). pack(k0, kc, j0, cols, nr,
// dst) writes dst[k * nr + j] = B(k0 + k, j0 + j) for k < kc, j < cols (cols <=
// nr; the rest of each row is zeroed for it). Called concurrently from several
// threads, for disjoint dst.
using PackB = std::function<void(std::size_t k0, std::size_t kc, std::size_t j0, std::size_t cols, std::size_t nr,
                                 float* dst)>;
UMWELT_INTERNAL_API void sgemm(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs,
                               std::ptrdiff_t a_cs, const PackB& pack_b, float* C, std::size_t ldc,
                               const GemmEpilogue& epilogue = {});

// Row-major convenience form: A [M, K] with leading dimension lda, B [K, N] with ldb.
inline void sgemm(std::size_t M, std::size_t N, std::size_t K, const float* A, std::size_t lda, const float* B,
                  std::size_t ldb, float* C, std::size_t ldc, const GemmEpilogue& epilogue = {}) {
  sgemm(M, N, K, A, std::ptrdiff_t(lda), 1, B, std::ptrdiff_t(ldb), 1, C, ldc, epilogue);
}

// The micro-kernel in use: "avx512 8x32", "avx2 6x16" or "portable 4x8".
UMWELT_INTERNAL_API const char* sgemm_kernel_name();
// For tests and benchmarks: use the named micro-kernel ("avx512", "avx2",
// "portable", or "best") from now on; false when this CPU lacks it.
UMWELT_INTERNAL_API bool sgemm_use_kernel(std::string_view name);

}  // namespace umwelt::detail::cpu
