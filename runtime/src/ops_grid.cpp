// Host side of the grid family: validate the geometry, the channel and the
// dense block, clip fill boxes to the ROI, and enqueue one launch per call.
#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <string>

#include "backend.hpp"
#include "ops_support.hpp"
#include "umwelt/error.hpp"
#include "umwelt/grid_ops.hpp"
#include "umwelt_abi.h"
#include "umwelt_grid.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;

using support::fail;
using support::launch;
using support::u32;

std::string coord(const GridCoord& c) {
  std::string s = "(";
  for (std::size_t a = 0; a < 3; ++a) {
    s += std::to_string(c[a]);
    s += a < 2 ? ", " : ")";
  }
  return s;
}

void check_tensor(Context& ctx, const Tensor& t, const std::string& op, const char* name) {
  if (!t.buffer().valid()) fail(op, std::string(name) + " has no buffer");
  if (detail::Access::impl(t.buffer())->owner.get() != &detail::Access::impl(ctx))
    fail(op, std::string(name) + " " + t.describe() + " belongs to another context");
  if (!t.is_contiguous()) fail(op, std::string(name) + " " + t.describe() + " must be contiguous");
  if (t.offset() + t.numel() > std::numeric_limits<std::uint32_t>::max())
    fail(op, std::string(name) + " offset exceeds the 2^32 elements a kernel indexes");
}

abi::GridBoxParams geometry_params(Context& ctx, const GridGeometry& g, const Tensor& channel, const std::string& op) {
  const support::GridWords w = support::check_grid(g, op);
  check_tensor(ctx, channel, op, "channel");
  if (channel.numel() != g.storage_size())
    fail(op, "channel " + channel.describe() + " does not hold the grid's " + std::to_string(g.storage_size()) +
                 " storage elements");
  abi::GridBoxParams p{};
  p.grid_x = w.x;
  p.grid_y = w.y;
  p.grid_z = w.z;
  p.grid_off = static_cast<std::uint32_t>(channel.offset());
  return p;
}

// The box of a dense block: [D, H, W] or [1, D, H, W] -> extents (x, y, z).
std::array<std::uint32_t, 3> block_extent(const Tensor& t, const Tensor& channel,
                                          const std::string& op, const char* name) {
  const Shape& s = t.shape();
  if (!(s.size() == 3 || (s.size() == 4 && s[0] == 1)))
    fail(op, std::string(name) + " " + t.describe() + " is not [D, H, W] or [1, D, H, W]");
  if (t.dtype() != channel.dtype())
    fail(op, std::string(name) + " " + t.describe() + " and channel " + channel.describe() + " differ in dtype");
  const std::size_t k = s.size() - 3;
  for (std::size_t a = 0; a < 3; ++a)
    if (s[k + a] > std::numeric_limits<std::int32_t>::max())
      fail(op, std::string(name) + " " + t.describe() + " is too large");
  if (t.numel() > std::numeric_limits<std::uint32_t>::max())
    fail(op, std::string(name) + " " + t.describe() + " exceeds the 2^32 elements a kernel indexes");
  return {static_cast<std::uint32_t>(s[k + 2]), static_cast<std::uint32_t>(s[k + 1]),
          static_cast<std::uint32_t>(s[k])};
}

void check_lo(const GridCoord& lo, const std::array<std::uint32_t, 3>& ext, const std::string& op) {
  for (std::size_t a = 0; a < 3; ++a)
    if (std::int64_t{lo[a]} + ext[a] > std::numeric_limits<std::int32_t>::max())
      fail(op, "box at " + coord(lo) + " reaches past 2^31 voxels");
}

Event box_io(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const Tensor& dense,
             bool write) {
  const std::string op = write ? "grid_write" : "grid_read";
  abi::GridBoxParams p = geometry_params(ctx, geom, channel, op);
  check_tensor(ctx, dense, op, write ? "in" : "out");
  const auto ext = block_extent(dense, channel, op, write ? "in" : "out");
  check_lo(lo, ext, op);
  p.lo_x = lo[0];
  p.lo_y = lo[1];
  p.lo_z = lo[2];
  p.ext_x = ext[0];
  p.ext_y = ext[1];
  p.ext_z = ext[2];
  p.dense_off = static_cast<std::uint32_t>(dense.offset());
  if (dense.numel() == 0) return Event();
  return launch(ctx, op, {&channel.buffer(), &dense.buffer()}, p, u32(dense.numel(), op, "box voxels"));
}

}  // namespace

Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const GridCoord& hi,
                std::uint32_t value) {
  const std::string op = "grid_fill";
  abi::GridBoxParams p = geometry_params(ctx, geom, channel, op);
  std::array<std::int64_t, 3> a{}, b{};
  for (std::size_t i = 0; i < 3; ++i) {
    a[i] = std::clamp<std::int64_t>(lo[i], 0, geom.dims[i]);
    b[i] = std::clamp<std::int64_t>(hi[i], 0, geom.dims[i]);
    if (b[i] <= a[i]) return Event();  // empty after clipping
  }
  p.lo_x = static_cast<std::int32_t>(a[0]);
  p.lo_y = static_cast<std::int32_t>(a[1]);
  p.lo_z = static_cast<std::int32_t>(a[2]);
  p.ext_x = static_cast<std::uint32_t>(b[0] - a[0]);
  p.ext_y = static_cast<std::uint32_t>(b[1] - a[1]);
  p.ext_z = static_cast<std::uint32_t>(b[2] - a[2]);
  p.value = value;
  return launch(ctx, op, {&channel.buffer()}, p, u32(std::size_t{p.ext_x} * p.ext_y * p.ext_z, op, "box voxels"));
}

Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const GridCoord& hi,
                std::int32_t value) {
  return grid_fill(ctx, geom, channel, lo, hi, std::bit_cast<std::uint32_t>(value));
}

Event grid_fill(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const GridCoord& hi,
                float value) {
  return grid_fill(ctx, geom, channel, lo, hi, std::bit_cast<std::uint32_t>(value));
}

Event grid_read(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const Tensor& out) {
  return box_io(ctx, geom, channel, lo, out, false);
}

Event grid_write(Context& ctx, const GridGeometry& geom, const Tensor& channel, const GridCoord& lo, const Tensor& in) {
  return box_io(ctx, geom, channel, lo, in, true);
}

}  // namespace umwelt::ops
