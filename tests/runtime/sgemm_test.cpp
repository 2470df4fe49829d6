// cpu::sgemm, the CPU GEMM other CPU kernels call directly, with each of its
// micro-kernels this CPU can run (the conformance suite only sees the best
// one), against the naive reference; tolerance as for the gemm family.
#include <gtest/gtest.h>

#include <array>

#include "cpu/gemm.hpp"
#include "reference/naive.hpp"
#include "support/compare.hpp"
#include "umwelt_abi.h"

namespace umwelt::test {
namespace {
using detail::cpu::GemmEpilogue;

struct Case {
  std::size_t M, N, K;
  bool a_t, b_t;  // stored transposed
  int bias;       // 0 none, 1 per row, 2 per column
  std::uint32_t act;
};

void check(const Case& c, const char* kernel) {
  const std::size_t lda = (c.a_t ? c.M : c.K) + 3, ldb = (c.b_t ? c.K : c.N) + 1, ldc = c.N + 2;
  auto a = random_floats((c.a_t ? c.K : c.M) * lda + 1, 1, -1.f, 1.f);
  auto b = random_floats((c.b_t ? c.N : c.K) * ldb + 1, 2, -1.f, 1.f);
  auto bias = random_floats(std::max(c.M, c.N), 3, -1.f, 1.f);
  std::vector<float> out(c.M * ldc, std::numeric_limits<float>::quiet_NaN());
  const std::ptrdiff_t a_rs = c.a_t ? 1 : std::ptrdiff_t(lda), a_cs = c.a_t ? std::ptrdiff_t(lda) : 1;
  const std::ptrdiff_t b_rs = c.b_t ? 1 : std::ptrdiff_t(ldb), b_cs = c.b_t ? std::ptrdiff_t(ldb) : 1;
  GemmEpilogue e = c.bias == 1   ? GemmEpilogue::row_bias(bias.data(), c.act, 0.1f)
                   : c.bias == 2 ? GemmEpilogue::col_bias(bias.data(), c.act, 0.1f)
                                 : GemmEpilogue{1.5f, 0.f, nullptr, 0, 0, c.act, 0.1f};
  detail::cpu::sgemm(c.M, c.N, c.K, a.data(), a_rs, a_cs, b.data(), b_rs, b_cs, out.data(), ldc, e);

  const naive::MatView na{&a, 0, {0, std::size_t(a_rs), std::size_t(a_cs)}};
  const naive::MatView nb{&b, 0, {0, std::size_t(b_rs), std::size_t(b_cs)}};
  const naive::MatView nc{&bias, 0, {0, c.bias == 1 ? 1u : 0u, c.bias == 2 ? 1u : 0u}};
  const auto ref = naive::gemm(1, c.M, c.N, c.K, na, nb, c.bias ? &nc : nullptr, e.alpha, e.beta, int(c.act), 0.1);
  std::vector<float> got(c.M * c.N);
  std::vector<double> bound(got.size());
  for (std::size_t i = 0; i < c.M; ++i)
    for (std::size_t j = 0; j < c.N; ++j) {
      got[i * c.N + j] = out[i * ldc + j];
      bound[i * c.N + j] = double(c.K + 4) * kEps32 * ref.abs_sum[i * c.N + j];
    }
  EXPECT_TRUE(all_within(got, ref.out, bound)) << kernel << " " << c.M << "x" << c.N << "x" << c.K << " a_t " << c.a_t
                                               << " b_t " << c.b_t << " bias " << c.bias;
  // The padding between rows of C is never written.
  for (std::size_t i = 0; i < c.M; ++i)
    for (std::size_t j = c.N; j < ldc; ++j) ASSERT_TRUE(std::isnan(out[i * ldc + j])) << kernel << ": wrote past N";
}

TEST(Sgemm, EveryMicroKernelMatchesTheReference) {
  const Case cases[] = {
      {1, 1, 1, false, false, 0, UMW_ACT_NONE},
      {5, 7, 3, false, false, 1, UMW_ACT_RELU},
      {33, 65, 500, false, false, 2, UMW_ACT_LEAKY_RELU},  // edges of every micro-tile, two k-blocks
      {64, 1000, 864, false, false, 1, UMW_ACT_LEAKY_RELU}, // conv-shaped: out channels x positions, C * k^3
      {32, 257, 343, true, false, 1, UMW_ACT_NONE},
      {17, 40, 1001, false, true, 2, UMW_ACT_RELU},          // transposed weight, three k-blocks, the last shorter
      {100, 64, 1000, true, true, 0, UMW_ACT_NONE},
      {2, 300, 50, false, false, 2, UMW_ACT_NONE},  // few rows: axpy path
      {3, 100, 80, false, true, 2, UMW_ACT_RELU},   // few rows, columns contiguous: dot path
      {200, 2, 80, false, true, 1, UMW_ACT_NONE},   // few columns: dot path
      {200, 2, 80, true, false, 1, UMW_ACT_NONE},   // few columns, strided: packed path
      {9, 11, 0, false, false, 1, UMW_ACT_RELU},    // K = 0
  };
  int ran = 0;
  for (const char* kernel : {"avx512", "avx2", "portable"}) {
    if (!detail::cpu::sgemm_use_kernel(kernel)) continue;
    ++ran;
    for (const auto& c : cases) check(c, kernel);
  }
  detail::cpu::sgemm_use_kernel("best");
  EXPECT_GE(ran, 1);  // the portable kernel runs everywhere
}

TEST(Sgemm, CallerPackedBAndRowChunksMatchTheStridedForm) {
  // B given only through a packing callback (the implicit-GEMM form), and M * K
  // large enough that A is packed in two row chunks (M = 700, K = 6000).
  for (const auto& mnk : {std::array<std::size_t, 3>{45, 77, 300}, std::array<std::size_t, 3>{700, 20, 6000}}) {
    const std::size_t M = mnk[0], N = mnk[1], K = mnk[2];  // named, not bound: clang 14 cannot capture bindings
    auto a = random_floats(M * K, 5, -1.f, 1.f), b = random_floats(K * N, 6, -1.f, 1.f);
    auto bias = random_floats(M, 7, -1.f, 1.f);
    std::vector<float> out(M * N, std::numeric_limits<float>::quiet_NaN());
    auto pack = [&](std::size_t k0, std::size_t kc, std::size_t j0, std::size_t cols, std::size_t nr, float* dst) {
      for (std::size_t k = 0; k < kc; ++k)
        for (std::size_t j = 0; j < cols; ++j) dst[k * nr + j] = b[(k0 + k) * N + j0 + j];
    };
    const auto e = GemmEpilogue::row_bias(bias.data(), UMW_ACT_RELU);
    detail::cpu::sgemm(M, N, K, a.data(), std::ptrdiff_t(K), 1, pack, out.data(), N, e);
    const naive::MatView na{&a, 0, {0, K, 1}}, nb{&b, 0, {0, N, 1}}, nc{&bias, 0, {0, 1, 0}};
    const auto ref = naive::gemm(1, M, N, K, na, nb, &nc, 1, 1, 1, 0);
    std::vector<double> bound(out.size());
    for (std::size_t i = 0; i < bound.size(); ++i) bound[i] = double(K + 4) * kEps32 * ref.abs_sum[i];
    EXPECT_TRUE(all_within(out, ref.out, bound)) << M << "x" << N << "x" << K;
    std::vector<float> strided(M * N);
    detail::cpu::sgemm(M, N, K, a.data(), K, b.data(), N, strided.data(), N, e);
    EXPECT_TRUE(all_same(out, strided)) << "the two forms pack the same slivers, so they agree bit for bit";
  }
}

}  // namespace
}  // namespace umwelt::test
