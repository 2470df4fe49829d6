#pragma once
// The grid kernel family: boxes of a dense ring-buffered grid channel (a
// contiguous 4-byte tensor of GridGeometry::storage_size() elements, layout in
// umwelt/grid.hpp). Boxes are in ROI voxel coordinates (x, y, z); dense
// blocks are [D, H, W] (z, y, x), optionally with a leading batch of 1.
// Contracts: docs/KERNELS.md ("grid").
#include <array>
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

using GridCoord = std::array<std::int32_t, 3>;  // ROI voxel (x, y, z); may lie outside the ROI

// Every voxel of the box [lo, hi) (clipped to the ROI; empty boxes do nothing)
// = value, written as its 32 bits whatever the channel's dtype.
UMWELT_API Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo,
                           const GridCoord& hi, std::uint32_t value);
UMWELT_API Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo,
                           const GridCoord& hi, std::int32_t value);
UMWELT_API Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo,
                           const GridCoord& hi, float value);

// out[z, y, x] = channel voxel lo + (x, y, z), 0 (all bits) where that voxel lies
// outside the ROI. out: contiguous, same dtype as the channel.
UMWELT_API Event grid_read(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo,
                           const Tensor& out);

// The inverse: channel voxel lo + (x, y, z) = in[z, y, x] where it lies inside
// the ROI; the rest of `in` is ignored.
UMWELT_API Event grid_write(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo,
                            const Tensor& in);

}  // namespace umwelt::ops
