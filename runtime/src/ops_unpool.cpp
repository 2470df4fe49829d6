// Host side of the unpool family: argument checks and parameter structs. The
// rules the kernels follow: kernels/shared/umwelt_unpool.h, docs/KERNELS.md.
#include "umwelt/unpool.hpp"

#include <algorithm>

#include "ops_support.hpp"
#include "umwelt_unpool.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;
using namespace support;

void check_view(Context& ctx, const Tensor& t, DType dtype, const std::string& name, const char* what) {
  check_owner(ctx, t, name, what);
  check_dtype(t, {dtype}, name, what);
  if (!t.is_contiguous()) fail(name, std::string(what) + " " + t.describe() + " must be contiguous");
}

// Contiguous views sharing elements of one buffer.
bool overlap(const Tensor& a, const Tensor& b) {
  if (detail::Access::impl(a.buffer()) != detail::Access::impl(b.buffer()) || a.numel() == 0 || b.numel() == 0)
    return false;
  return a.offset() < b.offset() + b.numel() && b.offset() < a.offset() + a.numel();
}
}  // namespace

Event maxpool3d_indices(Context& ctx, const Tensor& input, const Tensor& out, const Tensor& indices,
                        const Pool3dOptions& o, IndexOrder order) {
  const std::string name = "maxpool3d_indices";
  check_view(ctx, input, DType::f32, name, "input");
  const bool values = out.buffer().valid();
  if (values) check_view(ctx, out, DType::f32, name, "out");
  check_view(ctx, indices, DType::u32, name, "indices");
  const Shape expect = pool3d_output_shape(input.shape(), o);
  if (values && out.shape() != expect) fail(name, "out " + out.describe() + " must be " + to_string(expect));
  if (indices.shape() != expect) fail(name, "indices " + indices.describe() + " must be " + to_string(expect));
  if (values && overlap(out, indices)) fail(name, "indices " + indices.describe() + " overlaps out " + out.describe());
  abi::MaxPoolIndicesParams p{};
  p.op = (order == IndexOrder::column_major ? UMW_INDEX_COLUMN_MAJOR : UMW_INDEX_ROW_MAJOR) |
         (values ? 0u : UMW_INDEX_NO_VALUES);
  p.in_d = u32(input.shape()[2], name, "input depth");
  p.in_h = u32(input.shape()[3], name, "input height");
  p.in_w = u32(input.shape()[4], name, "input width");
  p.out_d = u32(expect[2], name, "output depth");
  p.out_h = u32(expect[3], name, "output height");
  p.out_w = u32(expect[4], name, "output width");
  p.k_d = o.kernel[0];
  p.k_h = o.kernel[1];
  p.k_w = o.kernel[2];
  std::uint32_t* geo[3] = {&p.geo_d, &p.geo_h, &p.geo_w};
  for (std::size_t a = 0; a < 3; ++a) *geo[a] = o.stride[a] | (o.padding[a] << 8) | (o.dilation[a] << 16);
  p.end_d = o.padding_end[0];
  p.end_h = o.padding_end[1];
  p.end_w = o.padding_end[2];
  // Every index, and 0xffffffff for "no tap", must stay apart.
  if (input.numel() >= UMW_NO_INDEX)
    fail(name, "input " + input.describe() + " has more elements than a u32 index can name");
  p.in_off = u32(input.offset(), name, "offset");
  p.out_off = values ? u32(out.offset(), name, "offset") : 0u;
  p.idx_off = u32(indices.offset(), name, "offset");
  // Without values the indices' buffer stands in for out's (never written).
  const Buffer& ob = values ? out.buffer() : indices.buffer();
  return launch(ctx, "maxpool_indices", {&input.buffer(), &ob, &indices.buffer()}, p,
                u32(indices.numel(), name, "output count"));
}

Shape max_unpool3d_output_shape(const Shape& input, const Pool3dOptions& o) {
  const std::string name = "max_unpool3d";
  if (input.size() != 5) fail(name, "input " + to_string(input) + " is not [N, C, D, H, W]");
  Shape out = {input[0], input[1], 0, 0, 0};
  for (std::size_t a = 0; a < 3; ++a) {
    const std::string axis = a == 0 ? "d" : a == 1 ? "h" : "w";
    if (o.kernel[a] < 1 || o.kernel[a] > 255) fail(name, "kernel size of axis " + axis + " must be 1..255");
    if (o.stride[a] < 1 || o.stride[a] > 255) fail(name, "stride of axis " + axis + " must be 1..255");
    if (o.dilation[a] != 1) fail(name, "dilation of axis " + axis + " must be 1 (unpooling has none)");
    if (o.padding[a] > 255 || o.padding_end[a] > 255) fail(name, "padding of axis " + axis + " must be 0..255");
    if (input[2 + a] == 0) fail(name, "input " + to_string(input) + " is empty along " + axis);
    const std::int64_t n = std::int64_t(input[2 + a] - 1) * o.stride[a] + o.kernel[a] - o.padding[a] - o.padding_end[a];
    if (n < 1) fail(name, "the unpooled size along " + axis + " is " + std::to_string(n) + " (padding too large)");
    out[2 + a] = static_cast<std::size_t>(n);
  }
  return out;
}

Event max_unpool3d(Context& ctx, const Tensor& input, const Tensor& indices, const Tensor& out,
                   const Shape& index_shape) {
  const std::string name = "max_unpool3d";
  check_view(ctx, input, DType::f32, name, "input");
  check_view(ctx, indices, DType::u32, name, "indices");
  check_view(ctx, out, DType::f32, name, "out");
  if (indices.shape() != input.shape())
    fail(name, "indices " + indices.describe() + " must have input's shape " + to_string(input.shape()));
  if (input.rank() < 2 || out.rank() != input.rank() || out.shape()[0] != input.shape()[0] ||
      out.shape()[1] != input.shape()[1])
    fail(name, "out " + out.describe() + " must have input's rank and leading dims [N, C] of " + input.describe());
  // out is zeroed and then holds the claims while indices and input are read.
  if (overlap(out, input)) fail(name, "out " + out.describe() + " overlaps input " + input.describe());
  if (overlap(out, indices)) fail(name, "out " + out.describe() + " overlaps indices " + indices.describe());
  // j + 1 must fit a u32 claim.
  if (input.numel() >= UMW_NO_INDEX) fail(name, "input " + input.describe() + " has too many elements to claim with u32");
  // The grid the indices count in, as [N*C, d, h, w] like out.
  const Shape& grid = index_shape.empty() ? out.shape() : index_shape;
  if (grid.size() != out.rank() || grid[0] != out.shape()[0] || grid[1] != out.shape()[1] ||
      std::find(grid.begin(), grid.end(), std::size_t(0)) != grid.end())
    fail(name, "index_shape " + to_string(grid) + " must have out's rank, its [N, C] and no zero dim");
  auto spatial = [&](const Shape& s, std::size_t from_end) {
    return from_end < s.size() - 2 ? s[s.size() - 1 - from_end] : std::size_t(1);
  };
  if (out.rank() > 5) fail(name, "out " + out.describe() + " has more than 3 spatial dims");
  abi::UnpoolParams p{};
  p.out_size = u32(out.numel(), name, "output count");
  p.idx_size = u32(std::size_t(grid[0]) * grid[1] * spatial(grid, 0) * spatial(grid, 1) * spatial(grid, 2), name,
                   "index grid size");
  p.g_w = u32(spatial(grid, 0), name, "index grid width");
  p.g_h = u32(spatial(grid, 1), name, "index grid height");
  p.g_d = u32(spatial(grid, 2), name, "index grid depth");
  p.out_w = u32(spatial(out.shape(), 0), name, "output width");
  p.out_h = u32(spatial(out.shape(), 1), name, "output height");
  p.out_d = u32(spatial(out.shape(), 2), name, "output depth");
  p.in_off = u32(input.offset(), name, "offset");
  p.idx_off = u32(indices.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  Event ev = fill_bits(ctx, out, 0u);
  if (out.numel() == 0) return ev;
  ev.append(launch(ctx, "unpool_claim", {&indices.buffer(), &out.buffer()}, p, u32(input.numel(), name, "input count")));
  ev.append(launch(ctx, "unpool_gather", {&input.buffer(), &out.buffer()}, p, p.out_size));
  return ev;
}

}  // namespace umwelt::ops
