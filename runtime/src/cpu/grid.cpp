// CPU implementation of the grid family: boxes of a ring-buffered,
// brick-major dense grid. Every row of a box (fixed y, z) has the same x
// layout, so the row's runs — stretches inside the ROI that stay in one brick
// row and do not cross the ring seam — are worked out once per call; each row
// then costs two table reads (the y and z parts of its storage offset), and
// whole rows are walked in tiles of 8 x 8 rows, brick by brick. Both matter
// for a 1-voxel x slab (what scrolling along x clears): a box of one-voxel rows
// that touches every cache line of the bricks it cuts.
#include <algorithm>
#include <vector>

#include "parallel.hpp"
#include "umwelt_grid.h"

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
  const std::uint32_t dim_x = abi::umw_grid_dim(p.grid_x), dim_y = abi::umw_grid_dim(p.grid_y),
                      dim_z = abi::umw_grid_dim(p.grid_z);
  const std::uint32_t ring_x = abi::umw_grid_ring(p.grid_x), ring_y = abi::umw_grid_ring(p.grid_y),
                      ring_z = abi::umw_grid_ring(p.grid_z);
  const std::uint32_t nbx = abi::umw_grid_bricks(dim_x), nby = abi::umw_grid_bricks(dim_y);
  const std::uint32_t bz_shift = abi::umw_grid_bz_shift(p.grid_z);
  const std::uint32_t brick_shift = 6u + bz_shift;
  // The part of a row inside the ROI, [k_lo, k_hi), and its runs.
  const std::int64_t vx0 = p.lo_x;
  const std::uint32_t k_lo = static_cast<std::uint32_t>(std::clamp<std::int64_t>(-vx0, 0, p.ext_x));
  const std::uint32_t k_hi =
      static_cast<std::uint32_t>(std::clamp<std::int64_t>(std::int64_t{dim_x} - vx0, k_lo, p.ext_x));
  std::vector<Run> runs;
  for (std::uint32_t k = k_lo; k < k_hi;) {
    const std::uint32_t px = abi::umw_grid_wrap(static_cast<std::uint32_t>(vx0 + k), ring_x, dim_x);
    const std::uint32_t len = std::min({k_hi - k, 8u - (px & 7u), dim_x - px});
    runs.push_back({k, ((px >> 3) << brick_shift) + (px & 7u), len});
    k += len;
  }
  // Storage offset of each row's y and z part (kOut: outside the ROI), once
  // per call: a row then costs two table reads.
  constexpr std::uint32_t kOut = 0xffffffffu;
  std::vector<std::uint32_t> ytab(p.ext_y), ztab(p.ext_z);
  for (std::uint32_t y = 0; y < p.ext_y; ++y) {
    const std::int64_t v = std::int64_t{p.lo_y} + y;
    ytab[y] = v < 0 || v >= dim_y ? kOut
                                    : abi::umw_grid_index(0, abi::umw_grid_wrap(static_cast<std::uint32_t>(v), ring_y, dim_y),
                                                          0, nbx, nby, bz_shift);
  }
  for (std::uint32_t z = 0; z < p.ext_z; ++z) {
    const std::int64_t v = std::int64_t{p.lo_z} + z;
    ztab[z] = v < 0 || v >= dim_z ? kOut
                                    : abi::umw_grid_index(0, 0, abi::umw_grid_wrap(static_cast<std::uint32_t>(v), ring_z, dim_z),
                                                          nbx, nby, bz_shift);
  }
  // One row (y, z) of the box, x in [x0, x1).
  auto do_row = [&](std::uint32_t y, std::uint32_t z, std::uint32_t x0, std::uint32_t x1) {
    std::uint32_t* row_dense =
        op == BoxOp::fill ? nullptr : dense + (std::size_t{z} * p.ext_y + y) * p.ext_x;
    if (ytab[y] == kOut || ztab[z] == kOut) {
      if constexpr (op == BoxOp::read) std::fill(row_dense + x0, row_dense + x1, 0u);
      return;
    }
    std::uint32_t* row = grid + (ytab[y] + ztab[z]);  // the y and z parts occupy disjoint bits
    if (x0 == 0 && x1 == p.ext_x && runs.size() == 1) {  // a whole row in one run (x slabs)
      std::uint32_t* cell = row + runs[0].off;
      if constexpr (op == BoxOp::fill) std::fill(cell, cell + runs[0].len, p.value);
      if constexpr (op == BoxOp::read) {
        std::fill(row_dense, row_dense + x1, 0u);
        std::copy(cell, cell + runs[0].len, row_dense + runs[0].k);
      }
      if constexpr (op == BoxOp::write) std::copy(row_dense + runs[0].k, row_dense + runs[0].k + runs[0].len, cell);
      return;
    }
    if constexpr (op == BoxOp::read) {
      std::fill(row_dense + x0, row_dense + std::max(x0, std::min(x1, k_lo)), 0u);
      std::fill(row_dense + std::min(x1, std::max(x0, k_hi)), row_dense + x1, 0u);
    }
    for (const Run& r : runs) {
      const std::uint32_t s0 = std::max(r.k, x0), s1 = std::min(r.k + r.len, x1);
      if (s0 >= s1) continue;
      std::uint32_t* cell = row + r.off + (s0 - r.k);
      if constexpr (op == BoxOp::fill) std::fill(cell, cell + (s1 - s0), p.value);
      if constexpr (op == BoxOp::read) std::copy(cell, cell + (s1 - s0), row_dense + s0);
      if constexpr (op == BoxOp::write) std::copy(row_dense + s0, row_dense + s1, cell);
    }
  };
  // Items [b, e) row by row (the partial rows at the ends of this dispatch).
  auto do_items = [&](std::uint32_t b, std::uint32_t e) {
    std::uint32_t x0 = b % p.ext_x;
    std::uint32_t y = (b / p.ext_x) % p.ext_y, z = (b / p.ext_x) / p.ext_y;
    for (std::uint32_t i = b; i < e;) {
      const std::uint32_t n = std::min<std::uint32_t>(p.ext_x - x0, e - i);
      do_row(y, z, x0, x0 + n);
      i += n;
      x0 = 0;
      if (++y == p.ext_y) {
        y = 0;
        ++z;
      }
    }
  };
  // Whole rows [r0, r1) (row r = z * ext_y + y) in tiles of 8 x 8 rows, so a
  // task walks a brick's lines in order instead of one line of each of a row
  // of bricks (what makes a 1-voxel x slab prefetch well).
  const std::uint64_t r0 = (std::uint64_t{c.begin} + p.ext_x - 1) / p.ext_x, r1 = c.end / p.ext_x;
  if (r0 >= r1) {
    do_items(c.begin, c.end);
    return;
  }
  do_items(c.begin, static_cast<std::uint32_t>(r0 * p.ext_x));
  const std::uint32_t ty = (p.ext_y + 7) / 8;
  const std::uint32_t tz0 = static_cast<std::uint32_t>(r0 / p.ext_y / 8), tz1 = static_cast<std::uint32_t>((r1 - 1) / p.ext_y / 8 + 1);
  const std::uint32_t grain = std::max<std::uint32_t>(1, kGrainElements / (64u * p.ext_x));
  parallel_range(tz0 * ty, tz1 * ty, grain, [&](std::uint32_t t0, std::uint32_t t1) {
    for (std::uint32_t t = t0; t < t1; ++t) {
      const std::uint32_t zb = t / ty * 8, yb = t % ty * 8;
      for (std::uint32_t z = zb; z < std::min(zb + 8, p.ext_z); ++z)
        for (std::uint32_t y = yb; y < std::min(yb + 8, p.ext_y); ++y) {
          const std::uint64_t r = std::uint64_t{z} * p.ext_y + y;
          if (r >= r0 && r < r1) do_row(y, z, 0, p.ext_x);
        }
    }
  });
  do_items(static_cast<std::uint32_t>(r1 * p.ext_x), c.end);
}
}  // namespace

void grid_fill(const CpuCall& c) { grid_box<BoxOp::fill>(c); }
void grid_read(const CpuCall& c) { grid_box<BoxOp::read>(c); }
void grid_write(const CpuCall& c) { grid_box<BoxOp::write>(c); }

}  // namespace umwelt::detail::cpu
