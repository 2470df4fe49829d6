// CPU implementation of the reduce family. The block layout is the devices':
// work-group g folds elements [g * WG * ITEMS, (g+1) * WG * ITEMS), so the
// number of passes and partials is the same on every backend.
#include <algorithm>
#include <limits>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_reduce.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// The devices' order exactly (kernels/reduce.cl): lane l of WG folds elements
// l, l + WG, ... l + 15 WG of the block, then lanes pair up in a halving tree.
// Both loops run across lanes, so they vectorise; and the sum equals the
// OpenCL and Vulkan results bit for bit.
__attribute__((target_clones("avx512f", "avx2", "default")))
float sum_block(const float* __restrict x, std::uint32_t n, std::uint32_t wg, float* __restrict lanes) {
  for (std::size_t l = 0; l < wg; ++l) lanes[l] = 0.f;
  for (std::uint32_t k = 0; k < UMW_REDUCE_ITEMS; ++k) {
    const std::uint32_t first = k * wg;
    if (first >= n) break;
    const std::size_t m = std::min(wg, n - first);
    const float* __restrict row = x + first;  // pointer + size_t index: provably contiguous, so it vectorises
    for (std::size_t l = 0; l < m; ++l) lanes[l] += row[l];
  }
  for (std::uint32_t s = wg / 2; s > 0; s >>= 1)
    for (std::size_t l = 0; l < s; ++l) lanes[l] = lanes[l] + lanes[l + s];
  return lanes[0];
}
}  // namespace

void reduce_blocks(const CpuCall& c) {
  const auto& p = params<abi::ReduceBlocksParams>(c);
  const auto* in_val = buffer<const float>(c, 0) + p.in_off;
  const auto* in_idx = buffer<const std::uint32_t>(c, 1) + p.in_off;
  auto* out_val = buffer<float>(c, 2);
  auto* out_idx = buffer<std::uint32_t>(c, 3);
  const std::uint64_t per_group = std::uint64_t(c.work_group_size) * UMW_REDUCE_ITEMS;
  const std::uint32_t g0 = c.begin / c.work_group_size;
  const std::uint32_t g1 = (c.end + c.work_group_size - 1) / c.work_group_size;
  // Tasks of at least 64k elements: one block alone is too little work per task.
  const std::uint32_t grain = static_cast<std::uint32_t>(std::max<std::uint64_t>(1, 65536 / per_group));
  parallel_range(g0, g1, grain, [&](std::uint32_t b, std::uint32_t e) {
    std::vector<float> lanes(c.work_group_size);
    for (std::uint32_t g = b; g < e; ++g) {
      const std::uint32_t lo = static_cast<std::uint32_t>(std::min<std::uint64_t>(p.n, g * per_group));
      const std::uint32_t hi = static_cast<std::uint32_t>(std::min<std::uint64_t>(p.n, (g + 1) * per_group));
      if (p.op == UMW_REDUCE_SUM) {
        out_val[g] = sum_block(in_val + lo, hi - lo, c.work_group_size, lanes.data());
        out_idx[g] = 0;
      } else if (p.op == UMW_REDUCE_MAX) {
        float m = -std::numeric_limits<float>::infinity();
        for (std::uint32_t i = lo; i < hi; ++i) m = abi::umw_max_nan(m, in_val[i]);
        out_val[g] = m;
        out_idx[g] = 0;
      } else {
        float best = -std::numeric_limits<float>::infinity();
        std::uint32_t best_i = UMW_NO_INDEX;
        for (std::uint32_t i = lo; i < hi; ++i) {
          const std::uint32_t idx = p.has_idx ? in_idx[i] : i;
          if (abi::umw_argmax_take(in_val[i], idx, best, best_i)) {
            best = in_val[i];
            best_i = idx;
          }
        }
        out_val[g] = best;
        out_idx[g] = best_i;
      }
    }
  });
}

void reduce_axis(const CpuCall& c) {
  const auto& p = params<abi::ReduceAxisParams>(c);
  const auto* in = buffer<const float>(c, 0) + p.in_off;
  auto* out_val = buffer<float>(c, 1) + p.out_off;
  auto* out_idx = buffer<std::uint32_t>(c, 2) + p.out_off;
  const std::uint32_t grain = std::max<std::uint32_t>(1, kGrainElements / std::max<std::uint32_t>(p.len, 1));
  parallel_range(c.begin, c.end, grain, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t o = b; o < e; ++o) {
      const float* x = in + (o / p.inner) * p.s_outer + (o % p.inner) * p.s_inner;
      if (p.op == UMW_REDUCE_SUM) {
        float s = 0.f;
        for (std::uint32_t k = 0; k < p.len; ++k) s += x[k * p.s_axis];
        out_val[o] = s;
      } else if (p.op == UMW_REDUCE_MAX) {
        float m = -std::numeric_limits<float>::infinity();
        for (std::uint32_t k = 0; k < p.len; ++k) m = abi::umw_max_nan(m, x[k * p.s_axis]);
        out_val[o] = m;
      } else {
        float best = x[0];
        std::uint32_t best_k = 0;
        for (std::uint32_t k = 1; k < p.len; ++k)
          if (abi::umw_argmax_better(x[k * p.s_axis], k, best, best_k)) {
            best = x[k * p.s_axis];
            best_k = k;
          }
        out_idx[o] = best_k;
      }
    }
  });
}

}  // namespace umwelt::detail::cpu
