// CPU implementation of occupancy_input: rows of the innermost dimension of
// the (coalesced, at most 4-D) view, each voxel through the ABI's arithmetic.
#include <algorithm>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_occupancy_input.h"

namespace umwelt::detail::cpu {
namespace {
// One row; the model is fixed per row, so each case is a plain loop that
// vectorises (the row is usually contiguous: a patch row of the grid).
__attribute__((target_clones("avx512f", "avx2", "default")))
void occupancy_row(std::uint32_t model, float* __restrict o, const std::uint32_t* __restrict g,
                   const std::uint32_t* __restrict q, std::uint32_t n, std::uint32_t so, std::uint32_t sg,
                   std::uint32_t sq) {
  namespace abi = umwelt::abi;
  if (model == UMW_OCC_DENSITY) {
    for (std::uint32_t k = 0; k < n; ++k) o[std::size_t(k) * so] = abi::umw_occupancy(UMW_OCC_DENSITY, g[std::size_t(k) * sg], q[std::size_t(k) * sq]);
  } else if (model == UMW_OCC_HIT) {
    for (std::uint32_t k = 0; k < n; ++k) o[std::size_t(k) * so] = abi::umw_occupancy(UMW_OCC_HIT, g[std::size_t(k) * sg], 0u);
  } else {
    for (std::uint32_t k = 0; k < n; ++k) o[std::size_t(k) * so] = abi::umw_occupancy(UMW_OCC_BINARY_LOGODDS, g[std::size_t(k) * sg], 0u);
  }
}
}  // namespace

void occupancy_input(const CpuCall& c) {
  namespace abi = umwelt::abi;
  const auto& p = params<abi::ElementwiseParams>(c);
  auto* out = buffer<float>(c, 0);
  const auto* grid = buffer<const std::uint32_t>(c, 1);
  const auto* passes = buffer<const std::uint32_t>(c, 2);
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e;) {
      const std::uint32_t row_end = static_cast<std::uint32_t>(std::min<std::uint64_t>(e, (std::uint64_t(i) / p.d3 + 1) * p.d3));
      float* o = out + p.out_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
      const std::uint32_t* g = grid + p.a_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
      const std::uint32_t* q = passes + p.b_off + abi::umw_offset4(i, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
      occupancy_row(p.op, o, g, q, row_end - i, p.out_s3, p.a_s3, p.b_s3);
      i = row_end;
    }
  });
}

}  // namespace umwelt::detail::cpu
