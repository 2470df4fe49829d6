// CPU GEMM (see gemm.hpp) and the gemm family's CPU entry.
//
// Why hand-written rather than Eigen: the library is one portable x86-64
// binary, so Eigen's products would be compiled for SSE2 only; packed
// micro-kernels with per-ISA target attributes use AVX-512/AVX2 where the CPU
// has them, and oneTBB (not OpenMP) threads them inside the backend's arena.
//
// Blocking (Goto/BLIS style): A is packed once into slivers of MR rows per
// block of KC k-values; each task owns a block of C columns (and, when there
// are few of those, of rows), packs its part of B per k-block into slivers of
// NR columns and runs the MR x NR micro-kernel over them. Partial sums stay in
// C between k-blocks; bias, alpha/beta and the activation are applied in one
// pass over the task's block at the end while it is still in cache.
#include "gemm.hpp"

#include <immintrin.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_gemm.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

constexpr std::size_t kKC = 384;     // k-block: an A sliver (8 x 384, 12 KiB) stays in L1 while B slivers stream
constexpr std::size_t kNCMax = 256;  // columns per task at most: the packed B block (384 x 256) fits in L2

// c[MR x NR] (row stride ldc) = (accumulate ? c : 0) + a-sliver x b-sliver over kc.
using MicroFn = void (*)(std::size_t kc, const float* a, const float* b, float* c, std::size_t ldc, bool accumulate);

struct Micro {
  std::size_t mr, nr;
  MicroFn fn;
  const char* name;
};

__attribute__((target("avx512f"))) void micro_avx512(std::size_t kc, const float* a, const float* b, float* c,
                                                     std::size_t ldc, bool accumulate) {
  __m512 c0[8], c1[8];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) c0[i] = c1[i] = _mm512_setzero_ps();
  for (std::size_t k = 0; k < kc; ++k, a += 8, b += 32) {
    const __m512 b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16);
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) {
      const __m512 ai = _mm512_set1_ps(a[i]);
      c0[i] = _mm512_fmadd_ps(ai, b0, c0[i]);
      c1[i] = _mm512_fmadd_ps(ai, b1, c1[i]);
    }
  }
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) {
    float* row = c + std::size_t(i) * ldc;
    if (accumulate) {
      c0[i] = _mm512_add_ps(_mm512_loadu_ps(row), c0[i]);
      c1[i] = _mm512_add_ps(_mm512_loadu_ps(row + 16), c1[i]);
    }
    _mm512_storeu_ps(row, c0[i]);
    _mm512_storeu_ps(row + 16, c1[i]);
  }
}

__attribute__((target("avx2,fma"))) void micro_avx2(std::size_t kc, const float* a, const float* b, float* c,
                                                    std::size_t ldc, bool accumulate) {
  __m256 c0[6], c1[6];
#pragma GCC unroll 6
  for (int i = 0; i < 6; ++i) c0[i] = c1[i] = _mm256_setzero_ps();
  for (std::size_t k = 0; k < kc; ++k, a += 6, b += 16) {
    const __m256 b0 = _mm256_loadu_ps(b), b1 = _mm256_loadu_ps(b + 8);
#pragma GCC unroll 6
    for (int i = 0; i < 6; ++i) {
      const __m256 ai = _mm256_set1_ps(a[i]);
      c0[i] = _mm256_fmadd_ps(ai, b0, c0[i]);
      c1[i] = _mm256_fmadd_ps(ai, b1, c1[i]);
    }
  }
#pragma GCC unroll 6
  for (int i = 0; i < 6; ++i) {
    float* row = c + std::size_t(i) * ldc;
    if (accumulate) {
      c0[i] = _mm256_add_ps(_mm256_loadu_ps(row), c0[i]);
      c1[i] = _mm256_add_ps(_mm256_loadu_ps(row + 8), c1[i]);
    }
    _mm256_storeu_ps(row, c0[i]);
    _mm256_storeu_ps(row + 8, c1[i]);
  }
}

// Baseline x86-64 (or any CPU): plain loops the compiler vectorises with SSE.
void micro_portable(std::size_t kc, const float* a, const float* b, float* c, std::size_t ldc, bool accumulate) {
  float acc[4][8] = {};
  for (std::size_t k = 0; k < kc; ++k, a += 4, b += 8)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 8; ++j) acc[i][j] += a[i] * b[j];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 8; ++j) c[std::size_t(i) * ldc + j] = (accumulate ? c[std::size_t(i) * ldc + j] : 0.f) + acc[i][j];
}

constexpr Micro kAvx512{8, 32, micro_avx512, "avx512 8x32"};
constexpr Micro kAvx2{6, 16, micro_avx2, "avx2 6x16"};
constexpr Micro kPortable{4, 8, micro_portable, "portable 4x8"};

const Micro* best_micro() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return &kAvx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return &kAvx2;
  return &kPortable;
}

std::atomic<const Micro*>& current_micro() {
  static std::atomic<const Micro*> m{best_micro()};
  return m;
}

// ---- packing -----------------------------------------------------------------
// Sliver s of A for k in [k0, k0 + kc): dst[k * mr + r] = A(s*mr + r, k0 + k), zero past M.
void pack_a(const float* A, std::ptrdiff_t rs, std::ptrdiff_t cs, std::size_t M, std::size_t s, std::size_t mr,
            std::size_t k0, std::size_t kc, float* dst) {
  for (std::size_t r = 0; r < mr; ++r) {
    const std::size_t i = s * mr + r;
    if (i >= M) {
      for (std::size_t k = 0; k < kc; ++k) dst[k * mr + r] = 0.f;
      continue;
    }
    const float* src = A + std::ptrdiff_t(i) * rs + std::ptrdiff_t(k0) * cs;
    for (std::size_t k = 0; k < kc; ++k) dst[k * mr + r] = src[std::ptrdiff_t(k) * cs];
  }
}

// Sliver of B starting at column j0: dst[k * nr + j] = B(k0 + k, j0 + j), zero past N.
void pack_b(const float* B, std::ptrdiff_t rs, std::ptrdiff_t cs, std::size_t N, std::size_t j0, std::size_t nr,
            std::size_t k0, std::size_t kc, float* dst) {
  const std::size_t cols = std::min(nr, N - j0);
  if (cs == 1) {  // rows of B contiguous: copy runs of nr
    for (std::size_t k = 0; k < kc; ++k) {
      const float* src = B + std::ptrdiff_t(k0 + k) * rs + std::ptrdiff_t(j0);
      float* d = dst + k * nr;
      std::copy(src, src + cols, d);
      std::fill(d + cols, d + nr, 0.f);
    }
    return;
  }
  for (std::size_t j = 0; j < nr; ++j) {  // columns contiguous (a transposed weight) or general
    if (j >= cols) {
      for (std::size_t k = 0; k < kc; ++k) dst[k * nr + j] = 0.f;
      continue;
    }
    const float* src = B + std::ptrdiff_t(k0) * rs + std::ptrdiff_t(j0 + j) * cs;
    for (std::size_t k = 0; k < kc; ++k) dst[k * nr + j] = src[std::ptrdiff_t(k) * rs];
  }
}

// ---- epilogue ------------------------------------------------------------------
float finish_value(float acc, std::size_t i, std::size_t j, const GemmEpilogue& e) {
  float v = e.alpha * acc;
  if (e.bias) v += e.beta * e.bias[std::ptrdiff_t(i) * e.bias_rs + std::ptrdiff_t(j) * e.bias_cs];
  return abi::umw_activate(e.act, v, e.slope);
}

bool trivial(const GemmEpilogue& e) { return e.alpha == 1.f && !e.bias && e.act == UMW_ACT_NONE; }

__attribute__((target_clones("avx512f", "avx2", "default")))
void finish_row(float* c, std::size_t n, float alpha, float beta, const float* bias, std::ptrdiff_t bias_cs,
                std::uint32_t act, float slope) {
  for (std::size_t j = 0; j < n; ++j) {
    float v = alpha * c[j];
    if (bias) v += beta * bias[std::ptrdiff_t(j) * bias_cs];
    c[j] = abi::umw_activate(act, v, slope);
  }
}

void finish_block(float* C, std::size_t ldc, std::size_t i0, std::size_t i1, std::size_t j0, std::size_t j1,
                  const GemmEpilogue& e) {
  if (trivial(e)) return;
  for (std::size_t i = i0; i < i1; ++i) {
    const float* bias = e.bias ? e.bias + std::ptrdiff_t(i) * e.bias_rs + std::ptrdiff_t(j0) * e.bias_cs : nullptr;
    finish_row(C + i * ldc + j0, j1 - j0, e.alpha, e.beta, bias, e.bias_cs, e.act, e.slope);
  }
}

// ---- thin shapes: memory-bound, no packing ---------------------------------------
// y[0, n) += s * x[0, n)
__attribute__((target_clones("avx512f", "avx2", "default")))
void axpy(float* __restrict y, const float* __restrict x, float s, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j) y[j] += s * x[j];
}

// sum x[k] * y[k] in 16 interleaved partial sums, then those in order.
__attribute__((target_clones("avx512f", "avx2", "default")))
float dot(const float* __restrict x, const float* __restrict y, std::size_t n) {
  float part[16] = {};
  std::size_t k = 0;
  for (; k + 16 <= n; k += 16)
    for (int l = 0; l < 16; ++l) part[l] += x[k + l] * y[k + l];
  for (int l = 0; k < n; ++k, ++l) part[l] += x[k] * y[k];
  float s = 0.f;
  for (float p : part) s += p;
  return s;
}

// Few rows, B rows contiguous: C rows accumulate scaled rows of B (B read once).
void gemm_few_rows(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs,
                   std::ptrdiff_t a_cs, const float* B, std::ptrdiff_t b_rs, float* C, std::size_t ldc,
                   const GemmEpilogue& e) {
  constexpr std::size_t chunk = 128;
  parallel_range(0, std::uint32_t((N + chunk - 1) / chunk), 1, [&](std::uint32_t c0, std::uint32_t c1) {
    for (std::size_t jc = c0; jc < c1; ++jc) {
      const std::size_t j0 = jc * chunk, n = std::min(chunk, N - j0);
      for (std::size_t i = 0; i < M; ++i) std::fill(C + i * ldc + j0, C + i * ldc + j0 + n, 0.f);
      for (std::size_t k = 0; k < K; ++k) {
        const float* row = B + std::ptrdiff_t(k) * b_rs + std::ptrdiff_t(j0);
        for (std::size_t i = 0; i < M; ++i)
          axpy(C + i * ldc + j0, row, A[std::ptrdiff_t(i) * a_rs + std::ptrdiff_t(k) * a_cs], n);
      }
      finish_block(C, ldc, 0, M, j0, j0 + n, e);
    }
  });
}

// Rows of A and columns of B contiguous, few outputs along one side: one dot product per output.
void gemm_dots(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs, const float* B,
               std::ptrdiff_t b_cs, float* C, std::size_t ldc, const GemmEpilogue& e) {
  const std::size_t total = M * N;
  const std::uint32_t grain = std::uint32_t(std::max<std::size_t>(1, 65536 / std::max<std::size_t>(K, 1)));
  parallel_range(0, std::uint32_t(total), grain, [&](std::uint32_t o0, std::uint32_t o1) {
    for (std::size_t o = o0; o < o1; ++o) {
      const std::size_t i = o / N, j = o % N;
      const float s = dot(A + std::ptrdiff_t(i) * a_rs, B + std::ptrdiff_t(j) * b_cs, K);
      C[i * ldc + j] = finish_value(s, i, j, e);
    }
  });
}

// ---- the packed path ----------------------------------------------------------------
// pack(k0, kc, j0, dst) fills the nr-column sliver of B at column j0 for k in [k0, k0 + kc).
template <class PackSliver>
void gemm_packed(const Micro& mk, std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs,
                 std::ptrdiff_t a_cs, const PackSliver& pack, float* C, std::size_t ldc, const GemmEpilogue& e) {
  const std::size_t mr = mk.mr, nr = mk.nr;
  const std::size_t slivers_m = (M + mr - 1) / mr, mp = slivers_m * mr;
  // k-blocks of at most kKC, equal in size, so no short block pays the micro-kernel's C traffic for little work.
  const std::size_t blocks_k = (K + kKC - 1) / kKC, kb = (K + blocks_k - 1) / blocks_k;

  // A packed once, shared by all tasks: k-block p starts at p*kb*mp, sliver s at s*mr*kc.
  auto apk = std::make_unique_for_overwrite<float[]>(mp * K);
  parallel_range(0, std::uint32_t(blocks_k * slivers_m), 1, [&](std::uint32_t t0, std::uint32_t t1) {
    for (std::size_t t = t0; t < t1; ++t) {
      const std::size_t p = t / slivers_m, s = t % slivers_m, k0 = p * kb, kc = std::min(kb, K - k0);
      pack_a(A, a_rs, a_cs, M, s, mr, k0, kc, apk.get() + k0 * mp + s * mr * kc);
    }
  });

  // Tasks: column blocks of up to kNCMax, narrower (down to nr) and split by
  // rows too when that is needed to give every thread a few tasks.
  const std::size_t want = 4 * std::size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
  const std::size_t slivers_n = (N + nr - 1) / nr;
  const std::size_t nc_slivers = std::clamp<std::size_t>(slivers_n / want, 1, kNCMax / nr);
  const std::size_t tiles_n = (slivers_n + nc_slivers - 1) / nc_slivers;
  const std::size_t tiles_m = std::min(slivers_m, std::max<std::size_t>(1, want / tiles_n));
  const std::size_t mc_slivers = (slivers_m + tiles_m - 1) / tiles_m;

  parallel_range(0, std::uint32_t(tiles_m * tiles_n), 1, [&](std::uint32_t t0, std::uint32_t t1) {
    auto bpk = std::make_unique_for_overwrite<float[]>(nc_slivers * nr * kKC);
    float tmp[8 * 32];  // an edge tile (mr * nr <= 256)
    for (std::size_t t = t0; t < t1; ++t) {
      const std::size_t s0 = (t / tiles_n) * mc_slivers, s1 = std::min(slivers_m, s0 + mc_slivers);
      const std::size_t n0 = (t % tiles_n) * nc_slivers * nr, n1 = std::min(N, n0 + nc_slivers * nr);
      if (s0 >= s1) continue;
      const std::size_t bsl = (n1 - n0 + nr - 1) / nr;
      for (std::size_t p = 0; p < blocks_k; ++p) {
        const std::size_t k0 = p * kb, kc = std::min(kb, K - k0);
        for (std::size_t q = 0; q < bsl; ++q) pack(k0, kc, n0 + q * nr, bpk.get() + q * nr * kc);
        for (std::size_t q = 0; q < bsl; ++q) {
          const std::size_t j0 = n0 + q * nr, cols = std::min(nr, N - j0);
          const float* bq = bpk.get() + q * nr * kc;
          for (std::size_t s = s0; s < s1; ++s) {
            const std::size_t i0 = s * mr, rows = std::min(mr, M - i0);
            const float* as = apk.get() + k0 * mp + s * mr * kc;
            float* c = C + i0 * ldc + j0;
            if (rows == mr && cols == nr) {
              mk.fn(kc, as, bq, c, ldc, p > 0);
              continue;
            }
            mk.fn(kc, as, bq, tmp, nr, false);
            for (std::size_t r = 0; r < rows; ++r)
              for (std::size_t j = 0; j < cols; ++j) c[r * ldc + j] = (p > 0 ? c[r * ldc + j] : 0.f) + tmp[r * nr + j];
          }
        }
      }
      finish_block(C, ldc, s0 * mr, std::min(M, s1 * mr), n0, n1, e);
    }
  });
}

}  // namespace

const char* sgemm_kernel_name() { return current_micro().load()->name; }

// A call already running keeps the kernel it loaded; any choice is correct.
bool sgemm_use_kernel(std::string_view name) {
  __builtin_cpu_init();
  if (name == "avx512" && __builtin_cpu_supports("avx512f")) return current_micro() = &kAvx512, true;
  if (name == "avx2" && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    return current_micro() = &kAvx2, true;
  if (name == "portable") return current_micro() = &kPortable, true;
  if (name == "best") return current_micro() = best_micro(), true;
  return false;
}

namespace {
// Products whose packed A would exceed kPackedAMax floats run in row chunks,
// so the packed copy stays bounded (16 MiB) whatever M is.
constexpr std::size_t kPackedAMax = std::size_t(1) << 22;

template <class PackSliver>
void gemm_rows_in_chunks(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs,
                         std::ptrdiff_t a_cs, const PackSliver& pack, float* C, std::size_t ldc,
                         const GemmEpilogue& e) {
  const Micro& mk = *current_micro().load();
  const std::size_t rows = std::max(mk.mr, kPackedAMax / K / mk.mr * mk.mr);
  for (std::size_t i0 = 0; i0 < M; i0 += rows) {
    GemmEpilogue ei = e;
    if (e.bias) ei.bias = e.bias + std::ptrdiff_t(i0) * e.bias_rs;
    gemm_packed(mk, std::min(rows, M - i0), N, K, A + std::ptrdiff_t(i0) * a_rs, a_rs, a_cs, pack, C + i0 * ldc, ldc,
                ei);
  }
}

void zero_output(std::size_t M, std::size_t N, float* C, std::size_t ldc, const GemmEpilogue& e) {
  for (std::size_t i = 0; i < M; ++i)
    for (std::size_t j = 0; j < N; ++j) C[i * ldc + j] = finish_value(0.f, i, j, e);
}
}  // namespace

void sgemm(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs, std::ptrdiff_t a_cs,
           const float* B, std::ptrdiff_t b_rs, std::ptrdiff_t b_cs, float* C, std::size_t ldc,
           const GemmEpilogue& e) {
  if (M == 0 || N == 0) return;
  if (K == 0) return zero_output(M, N, C, ldc, e);  // an empty sum: act(alpha * 0 + beta * bias)
  constexpr std::size_t thin = 3;  // below this the packed tiles would mostly hold padding
  if (M <= thin && b_cs == 1) return gemm_few_rows(M, N, K, A, a_rs, a_cs, B, b_rs, C, ldc, e);
  if ((M <= thin || N <= thin) && a_cs == 1 && b_rs == 1) return gemm_dots(M, N, K, A, a_rs, B, b_cs, C, ldc, e);
  const std::size_t nr = current_micro().load()->nr;
  auto pack = [&](std::size_t k0, std::size_t kc, std::size_t j0, float* dst) {
    pack_b(B, b_rs, b_cs, N, j0, nr, k0, kc, dst);
  };
  gemm_rows_in_chunks(M, N, K, A, a_rs, a_cs, pack, C, ldc, e);
}

void sgemm(std::size_t M, std::size_t N, std::size_t K, const float* A, std::ptrdiff_t a_rs, std::ptrdiff_t a_cs,
           const PackB& pack_b_sliver, float* C, std::size_t ldc, const GemmEpilogue& e) {
  if (M == 0 || N == 0) return;
  if (K == 0) return zero_output(M, N, C, ldc, e);
  const std::size_t nr = current_micro().load()->nr;
  auto pack = [&](std::size_t k0, std::size_t kc, std::size_t j0, float* dst) {
    const std::size_t cols = std::min(nr, N - j0);
    pack_b_sliver(k0, kc, j0, cols, nr, dst);
    if (cols < nr)
      for (std::size_t k = 0; k < kc; ++k) std::fill(dst + k * nr + cols, dst + (k + 1) * nr, 0.f);
  };
  gemm_rows_in_chunks(M, N, K, A, a_rs, a_cs, pack, C, ldc, e);
}

// ---- the gemm family's CPU entries -----------------------------------------------------
namespace {
// Both entries run the whole launch as `batches` calls of sgemm (whose
// blocking is the CPU's own); they differ only in how items count a batch.
void run_batches(const CpuCall& c, std::uint64_t items_per_batch) {
  const auto& p = params<abi::GemmParams>(c);
  if (c.begin != 0 || c.end != p.items || items_per_batch == 0)
    throw std::runtime_error("gemm expects its whole launch in one dispatch");
  const std::uint32_t batches = std::uint32_t(p.items / items_per_batch);
  const float* a = buffer<const float>(c, 0) + p.a_off;
  const float* b = buffer<const float>(c, 1) + p.b_off;
  const float* bias = buffer<const float>(c, 2) + p.c_off;
  float* out = buffer<float>(c, 3) + p.out_off;
  auto one = [&](std::size_t i) {
    GemmEpilogue e{p.alpha, p.beta, nullptr, p.c_sm, p.c_sn, p.act, p.slope};
    if (p.has_c) e.bias = bias + i * p.c_sb;
    sgemm(p.m, p.n, p.k, a + i * p.a_sb, p.a_sm, p.a_sk, b + i * p.b_sb, p.b_sk, p.b_sn,
          out + i * std::size_t(p.m) * p.n, p.n, e);
  };
  // Small products gain nothing from splitting one; run the batch in parallel instead.
  if (batches > 1 && std::uint64_t(p.m) * p.n * p.k < (1u << 18))
    parallel_range(0, batches, 1, [&](std::uint32_t b0, std::uint32_t b1) {
      for (std::uint32_t i = b0; i < b1; ++i) one(i);
    });
  else
    for (std::uint32_t i = 0; i < batches; ++i) one(i);
}
}  // namespace

void gemm_tiled(const CpuCall& c) {
  const auto& p = params<abi::GemmParams>(c);
  run_batches(c, std::uint64_t(UMW_GEMM_TILES(p.m, p.n, c.work_group_size)) * c.work_group_size);
}

void gemm_small(const CpuCall& c) {
  const auto& p = params<abi::GemmParams>(c);
  run_batches(c, std::uint64_t(p.m) * p.n);
}

}  // namespace umwelt::detail::cpu
