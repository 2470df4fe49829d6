// CPU implementation of the grid family: boxes of a ring-buffered,
// brick-major dense grid, walked row by row (x runs) so that the ring wrap and
// the brick index are worked out once per row rather than per voxel.
#include <algorithm>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_ray.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

enum class BoxOp { fill, read, write };

template <BoxOp op>
void grid_box(const CpuCall& c) {
  const auto& p = params<abi::GridBoxParams>(c);
  std::uint32_t* grid = buffer<std::uint32_t>(c, 0) + p.grid_off;
  std::uint32_t* dense = op == BoxOp::fill ? nullptr : buffer<std::uint32_t>(c, 1) + p.dense_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e;) {
      // Row (y, z) of item i and the part of it in [i, e).
      const std::uint32_t x0 = i % p.ext_x, row = i / p.ext_x;
      const std::uint32_t y = row % p.ext_y, z = row / p.ext_y;
      const std::uint32_t n = std::min<std::uint32_t>(p.ext_x - x0, e - i);
      const std::int64_t vy = std::int64_t{p.lo_y} + y, vz = std::int64_t{p.lo_z} + z;
      const bool row_in = vy >= 0 && vz >= 0 && vy < p.dim_y && vz < p.dim_z;
      if (!row_in) {
        if constexpr (op == BoxOp::read) std::fill(dense + i, dense + i + n, 0u);
        i += n;
        continue;
      }
      const std::uint32_t py = abi::umw_grid_wrap(static_cast<std::uint32_t>(vy), p.ring_y, p.dim_y);
      const std::uint32_t pz = abi::umw_grid_wrap(static_cast<std::uint32_t>(vz), p.ring_z, p.dim_z);
      const std::uint32_t row_base = abi::umw_grid_index(0, py, pz, p.nbx, p.nby, p.bz_shift);
      const std::uint32_t brick_shift = 6u + p.bz_shift;
      for (std::uint32_t k = 0; k < n; ++k) {
        const std::int64_t vx = std::int64_t{p.lo_x} + x0 + k;
        const bool in = vx >= 0 && vx < p.dim_x;
        if (!in) {
          if constexpr (op == BoxOp::read) dense[i + k] = 0u;
          continue;
        }
        const std::uint32_t px = abi::umw_grid_wrap(static_cast<std::uint32_t>(vx), p.ring_x, p.dim_x);
        const std::uint32_t cell = row_base + ((px >> 3) << brick_shift) + (px & 7u);
        if constexpr (op == BoxOp::fill) grid[cell] = p.value;
        if constexpr (op == BoxOp::read) dense[i + k] = grid[cell];
        if constexpr (op == BoxOp::write) grid[cell] = dense[i + k];
      }
      i += n;
    }
  });
}
}  // namespace

void grid_fill(const CpuCall& c) { grid_box<BoxOp::fill>(c); }
void grid_read(const CpuCall& c) { grid_box<BoxOp::read>(c); }
void grid_write(const CpuCall& c) { grid_box<BoxOp::write>(c); }

}  // namespace umwelt::detail::cpu
