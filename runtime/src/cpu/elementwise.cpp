// CPU implementation of the elementwise family (fill, copy, unary, binary).
// Rows of the innermost dimension are the unit of work: a contiguous row runs
// through a loop the compiler vectorises, cloned per ISA (AVX2, AVX-512) and
// chosen at load time, so one binary is portable and fast where the CPU allows.
#include <algorithm>
#include <cstring>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_elementwise.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

#define UMW_CPU_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))

// One row: out[i*so] = op(a[i*sa], b[i*sb]). The op is fixed per row, so each
// case below is a plain loop that vectorises for unit (or zero) strides.
UMW_CPU_CLONES
void binary_row(std::uint32_t op, float* out, const float* a, const float* b, std::uint32_t n, std::uint32_t so,
                std::uint32_t sa, std::uint32_t sb) {
  if (so == 1 && sa == 1 && sb == 1) {
    switch (op) {
      case UMW_BINARY_ADD: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] + b[i]; return;
      case UMW_BINARY_SUB: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] - b[i]; return;
      case UMW_BINARY_MUL: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] * b[i]; return;
      case UMW_BINARY_DIV: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] / b[i]; return;
      default: break;
    }
  }
  if (so == 1 && sa == 1 && sb == 0) {
    const float bv = b[0];
    switch (op) {
      case UMW_BINARY_ADD: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] + bv; return;
      case UMW_BINARY_MUL: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] * bv; return;
      // PReLU with a per-channel slope: the slope is constant along a row.
      case UMW_BINARY_PRELU: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] >= 0.f ? a[i] : a[i] * bv; return;
      default: break;
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) out[i * so] = abi::umw_binary(op, a[i * sa], b[i * sb]);
}

UMW_CPU_CLONES
void unary_row(std::uint32_t op, float* out, const float* a, std::uint32_t n, std::uint32_t so, std::uint32_t sa,
               float alpha, float beta) {
  if (so == 1 && sa == 1) {
    switch (op) {
      case UMW_UNARY_SCALE_SHIFT: for (std::uint32_t i = 0; i < n; ++i) out[i] = alpha * a[i] + beta; return;
      case UMW_UNARY_IDENTITY: std::memcpy(out, a, std::size_t(n) * 4); return;
      case UMW_UNARY_LEAKY_RELU: for (std::uint32_t i = 0; i < n; ++i) out[i] = a[i] >= 0.f ? a[i] : alpha * a[i]; return;
      default: break;
    }
  }
  for (std::uint32_t i = 0; i < n; ++i) out[i * so] = abi::umw_unary(op, a[i * sa], alpha, beta);
}

// Walks [begin, end) of a 4-D elementwise launch in chunks of about
// kGrainElements, each split at row ends, so one long row (the contiguous
// case) is shared by all threads as well as many short ones.
template <class RowFn>
void for_rows(const abi::ElementwiseParams& p, std::uint32_t begin, std::uint32_t end, RowFn&& row) {
  const std::uint32_t d3 = p.d3;
  parallel_range(begin, end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e;) {
      const std::uint32_t row_end = static_cast<std::uint32_t>(std::min<std::uint64_t>(e, (std::uint64_t(i) / d3 + 1) * d3));
      row(i, row_end - i);
      i = row_end;
    }
  });
}
}  // namespace

void fill(const CpuCall& c) {
  const auto& p = params<abi::FillParams>(c);
  auto* out = buffer<std::uint32_t>(c, 0) + p.out_off;
  parallel_range(c.begin, c.end, kGrainElements * 4, [&](std::uint32_t b, std::uint32_t e) {
    std::fill(out + b, out + e, p.value_bits);
  });
}

void copy(const CpuCall& c) {
  const auto& p = params<abi::CopyParams>(c);
  const auto* in = buffer<const std::uint32_t>(c, 0) + p.in_off;
  auto* out = buffer<std::uint32_t>(c, 1) + p.out_off;
  parallel_range(c.begin, c.end, kGrainElements * 4, [&](std::uint32_t b, std::uint32_t e) {
    std::memmove(out + b, in + b, std::size_t(e - b) * 4);
  });
}

void unary(const CpuCall& c) {
  const auto& p = params<abi::ElementwiseParams>(c);
  auto* out = buffer<float>(c, 0);
  const auto* a = buffer<const float>(c, 1);
  for_rows(p, c.begin, c.end, [&](std::uint32_t i, std::uint32_t n) {
    const std::uint32_t oo = p.out_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
    const std::uint32_t ao = p.a_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
    unary_row(p.op, out + oo, a + ao, n, p.out_s3, p.a_s3, p.alpha, p.beta);
  });
}

void binary(const CpuCall& c) {
  const auto& p = params<abi::ElementwiseParams>(c);
  auto* out = buffer<float>(c, 0);
  const auto* a = buffer<const float>(c, 1);
  const auto* b = buffer<const float>(c, 2);
  for_rows(p, c.begin, c.end, [&](std::uint32_t i, std::uint32_t n) {
    const std::uint32_t oo = p.out_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
    const std::uint32_t ao = p.a_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
    const std::uint32_t bo = p.b_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
    binary_row(p.op, out + oo, a + ao, b + bo, n, p.out_s3, p.a_s3, p.b_s3);
  });
}

}  // namespace umwelt::detail::cpu
