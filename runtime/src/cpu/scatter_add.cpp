// CPU implementation of scatter_add: relaxed 32-bit atomic adds. Integer
// addition commutes, so the grid is the same for any thread order.
#include <atomic>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_scatter_add.h"

namespace umwelt::detail::cpu {

void scatter_add(const CpuCall& c) {
  const auto& p = params<umwelt::abi::ScatterAddParams>(c);
  const auto* idx = buffer<const std::uint32_t>(c, 0) + p.idx_off;
  const auto* val = buffer<const std::uint32_t>(c, 1) + p.val_off;
  auto* grid = buffer<std::uint32_t>(c, 2) + p.grid_off;
  auto* dropped = buffer<std::uint32_t>(c, 3) + p.dropped_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    std::uint32_t lost = 0;
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint32_t cell = idx[i];
      if (cell >= p.grid_size) {
        ++lost;
        continue;
      }
      std::atomic_ref<std::uint32_t>(grid[cell]).fetch_add(p.has_values ? val[i] : 1u, std::memory_order_relaxed);
    }
    if (lost) std::atomic_ref<std::uint32_t>(*dropped).fetch_add(lost, std::memory_order_relaxed);
  });
}

}  // namespace umwelt::detail::cpu
