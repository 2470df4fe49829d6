// CPU implementation of the grid family: boxes of a ring-buffered,
// brick-major dense grid. Every row of a box (fixed y, z) has the same x
// layout, so the row's runs — stretches inside the ROI that stay in one brick
// row and do not cross the ring seam — are worked out once per call; each row
// then costs two table reads (the y and z parts of its storage offset), which
// matters for a 1-voxel x slab: a box of one-voxel rows, what scrolling along
// x clears.
#include <algorithm>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_ray.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

enum class BoxOp { fill, read, write };

struct Run {
  std::uint32_t k;    // first x of the run in the box
  std::uint32_t off;  // its storage offset from the row's base (brick x = 0, voxel x = 0)
  std::uint32_t len;
};

template <BoxOp op>
void grid_box(const CpuCall& c) {
  const auto& p = params<abi::GridBoxParams>(c);
  std::uint32_t* grid = buffer<std::uint32_t>(c, 0) + p.grid_off;
  std::uint32_t* dense = op == BoxOp::fill ? nullptr : buffer<std::uint32_t>(c, 1) + p.dense_off;
  const std::uint32_t brick_shift = 6u + p.bz_shift;
  // The part of a row inside the ROI, [k_lo, k_hi), and its runs.
  const std::int64_t vx0 = p.lo_x;
  const std::uint32_t k_lo = static_cast<std::uint32_t>(std::clamp<std::int64_t>(-vx0, 0, p.ext_x));
  const std::uint32_t k_hi =
      static_cast<std::uint32_t>(std::clamp<std::int64_t>(std::int64_t{p.dim_x} - vx0, k_lo, p.ext_x));
  std::vector<Run> runs;
  for (std::uint32_t k = k_lo; k < k_hi;) {
    const std::uint32_t px = abi::umw_grid_wrap(static_cast<std::uint32_t>(vx0 + k), p.ring_x, p.dim_x);
    const std::uint32_t len = std::min({k_hi - k, 8u - (px & 7u), p.dim_x - px});
    runs.push_back({k, ((px >> 3) << brick_shift) + (px & 7u), len});
    k += len;
  }
  // Storage offset of each row's y and z part (kOut: outside the ROI), once
  // per call: a row then costs two table reads.
  constexpr std::uint32_t kOut = 0xffffffffu;
  std::vector<std::uint32_t> ytab(p.ext_y), ztab(p.ext_z);
  for (std::uint32_t y = 0; y < p.ext_y; ++y) {
    const std::int64_t v = std::int64_t{p.lo_y} + y;
    ytab[y] = v < 0 || v >= p.dim_y ? kOut
                                    : abi::umw_grid_index(0, abi::umw_grid_wrap(static_cast<std::uint32_t>(v), p.ring_y, p.dim_y),
                                                          0, p.nbx, p.nby, p.bz_shift);
  }
  for (std::uint32_t z = 0; z < p.ext_z; ++z) {
    const std::int64_t v = std::int64_t{p.lo_z} + z;
    ztab[z] = v < 0 || v >= p.dim_z ? kOut
                                    : abi::umw_grid_index(0, 0, abi::umw_grid_wrap(static_cast<std::uint32_t>(v), p.ring_z, p.dim_z),
                                                          p.nbx, p.nby, p.bz_shift);
  }
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    // Row (y, z) of the first item; later rows follow by counting.
    std::uint32_t x0 = b % p.ext_x;
    std::uint32_t y = (b / p.ext_x) % p.ext_y, z = (b / p.ext_x) / p.ext_y;
    for (std::uint32_t i = b; i < e;) {
      const std::uint32_t n = std::min<std::uint32_t>(p.ext_x - x0, e - i);
      const std::uint32_t x1 = x0 + n;  // this chunk covers x in [x0, x1) of the row
      std::uint32_t* row_dense = op == BoxOp::fill ? nullptr : dense + (i - x0);
      if (ytab[y] != kOut && ztab[z] != kOut) {
        std::uint32_t* row = grid + (ytab[y] + ztab[z]);  // the y and z parts occupy disjoint bits
        if (x0 == 0 && x1 == p.ext_x && runs.size() == 1) {  // a whole row in one run (x slabs)
          std::uint32_t* cell = row + runs[0].off;
          if constexpr (op == BoxOp::fill) std::fill(cell, cell + runs[0].len, p.value);
          if constexpr (op == BoxOp::read) {
            std::fill(row_dense, row_dense + x1, 0u);
            std::copy(cell, cell + runs[0].len, row_dense + runs[0].k);
          }
          if constexpr (op == BoxOp::write) std::copy(row_dense + runs[0].k, row_dense + runs[0].k + runs[0].len, cell);
        } else {
          if constexpr (op == BoxOp::read) {
            std::fill(row_dense + x0, row_dense + std::max(x0, std::min(x1, k_lo)), 0u);
            std::fill(row_dense + std::min(x1, std::max(x0, k_hi)), row_dense + x1, 0u);
          }
          for (const Run& r : runs) {
            const std::uint32_t a = std::max(r.k, x0), z1 = std::min(r.k + r.len, x1);
            if (a >= z1) continue;
            std::uint32_t* cell = row + r.off + (a - r.k);
            if constexpr (op == BoxOp::fill) std::fill(cell, cell + (z1 - a), p.value);
            if constexpr (op == BoxOp::read) std::copy(cell, cell + (z1 - a), row_dense + a);
            if constexpr (op == BoxOp::write) std::copy(row_dense + a, row_dense + z1, cell);
          }
        }
      } else if constexpr (op == BoxOp::read) {
        std::fill(row_dense + x0, row_dense + x1, 0u);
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
