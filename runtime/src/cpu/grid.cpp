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
    // Row (y, z) of the first item; later rows follow by counting, with no
    // division per row (a 1-voxel x slab is one item per row).
    std::uint32_t x0 = b % p.ext_x;
    std::uint32_t y = (b / p.ext_x) % p.ext_y, z = (b / p.ext_x) / p.ext_y;
    const std::uint32_t brick_shift = 6u + p.bz_shift;
    for (std::uint32_t i = b; i < e;) {
      const std::uint32_t n = std::min<std::uint32_t>(p.ext_x - x0, e - i);
      const std::int64_t vy = std::int64_t{p.lo_y} + y, vz = std::int64_t{p.lo_z} + z;
      const bool row_in = vy >= 0 && vz >= 0 && vy < p.dim_y && vz < p.dim_z;
      if (row_in) {
        const std::uint32_t py = abi::umw_grid_wrap(static_cast<std::uint32_t>(vy), p.ring_y, p.dim_y);
        const std::uint32_t pz = abi::umw_grid_wrap(static_cast<std::uint32_t>(vz), p.ring_z, p.dim_z);
        const std::uint32_t row_base = abi::umw_grid_index(0, py, pz, p.nbx, p.nby, p.bz_shift);
        // The part of the row inside the ROI, [k_lo, k_hi), in runs that
        // stay inside one brick row and do not cross the ring seam.
        const std::int64_t vx0 = std::int64_t{p.lo_x} + x0;
        const std::uint32_t k_lo = static_cast<std::uint32_t>(std::clamp<std::int64_t>(-vx0, 0, n));
        const std::uint32_t k_hi = static_cast<std::uint32_t>(std::clamp<std::int64_t>(std::int64_t{p.dim_x} - vx0, k_lo, n));
        if constexpr (op == BoxOp::read) {
          std::fill(dense + i, dense + i + k_lo, 0u);
          std::fill(dense + i + k_hi, dense + i + n, 0u);
        }
        for (std::uint32_t k = k_lo; k < k_hi;) {
          const std::uint32_t px = abi::umw_grid_wrap(static_cast<std::uint32_t>(vx0 + k), p.ring_x, p.dim_x);
          const std::uint32_t run = std::min({k_hi - k, 8u - (px & 7u), p.dim_x - px});
          std::uint32_t* cell = grid + row_base + ((px >> 3) << brick_shift) + (px & 7u);
          if constexpr (op == BoxOp::fill) std::fill(cell, cell + run, p.value);
          if constexpr (op == BoxOp::read) std::copy(cell, cell + run, dense + i + k);
          if constexpr (op == BoxOp::write) std::copy(dense + i + k, dense + i + k + run, cell);
          k += run;
        }
      } else if constexpr (op == BoxOp::read) {
        std::fill(dense + i, dense + i + n, 0u);
      }
      i += n;
      x0 = 0;
      if (++y == p.ext_y) {
        y = 0;
        ++z;
      }
    }
  });
}
}  // namespace

void grid_fill(const CpuCall& c) { grid_box<BoxOp::fill>(c); }
void grid_read(const CpuCall& c) { grid_box<BoxOp::read>(c); }
void grid_write(const CpuCall& c) { grid_box<BoxOp::write>(c); }

}  // namespace umwelt::detail::cpu
