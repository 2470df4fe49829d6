// The kernel calls: validate views, build the parameter struct, split the
// dispatch to the device's limits, and enqueue on the context's backend.
#include "umwelt/ops.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "backend.hpp"
#include "ops_support.hpp"
#include "umwelt/error.hpp"
#include "umwelt_abi.h"
#include "umwelt_conv3d.h"
#include "umwelt_elementwise.h"
#include "umwelt_gemm.h"
#include "umwelt_pool3d.h"
#include "umwelt_reduce.h"
#include "umwelt_scatter_add.h"
#include "umwelt_softmax.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;
using detail::Launch;

using namespace support;  // fail, u32, check_owner, check_dtype, launch

// A strided view squeezed to at most 4 dims (size-1 dims dropped, mergeable
// neighbours merged), with one stride list per operand.
struct Coalesced {
  Shape shape;
  std::vector<std::vector<std::size_t>> strides;
};

Coalesced coalesce(const Shape& shape, const std::vector<const Tensor*>& views) {
  Coalesced c;
  c.strides.resize(views.size());
  for (std::size_t d = 0; d < shape.size(); ++d) {
    if (shape[d] == 1) continue;
    bool merge = !c.shape.empty();
    for (std::size_t v = 0; merge && v < views.size(); ++v)
      merge = c.strides[v].back() == views[v]->strides()[d] * shape[d];
    if (merge) {
      c.shape.back() *= shape[d];
      for (std::size_t v = 0; v < views.size(); ++v) c.strides[v].back() = views[v]->strides()[d];
    } else {
      c.shape.push_back(shape[d]);
      for (std::size_t v = 0; v < views.size(); ++v) c.strides[v].push_back(views[v]->strides()[d]);
    }
  }
  return c;
}

// Runs an element-wise entry over out's shape; operands already broadcast to it.
// More than 4 non-mergeable dims: the leading ones are looped here.
Event elementwise(Context& ctx, std::string_view entry, std::uint32_t op, const Tensor& out, const Tensor& a,
                  const Tensor* b, float alpha, float beta, const std::string& name) {
  std::vector<const Tensor*> views{&out, &a};
  if (b) views.push_back(b);
  Coalesced c = coalesce(out.shape(), views);
  while (c.shape.size() < 4) {
    c.shape.insert(c.shape.begin(), 1);
    for (auto& s : c.strides) s.insert(s.begin(), 0);
  }
  const std::size_t lead = c.shape.size() - 4;
  std::size_t outer = 1;
  for (std::size_t i = 0; i < lead; ++i) outer *= c.shape[i];
  const std::size_t inner = c.shape[lead] * c.shape[lead + 1] * c.shape[lead + 2] * c.shape[lead + 3];

  Event all;
  for (std::size_t o = 0; o < outer; ++o) {
    std::size_t rest = o;
    std::vector<std::size_t> base_off(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) base_off[v] = views[v]->offset();
    for (std::size_t i = lead; i-- > 0;) {
      const std::size_t coord = rest % c.shape[i];
      rest /= c.shape[i];
      for (std::size_t v = 0; v < views.size(); ++v) base_off[v] += coord * c.strides[v][i];
    }
    abi::ElementwiseParams p{};
    p.op = op;
    p.d1 = u32(c.shape[lead + 1], name, "dimension");
    p.d2 = u32(c.shape[lead + 2], name, "dimension");
    p.d3 = u32(c.shape[lead + 3], name, "dimension");
    auto fill_operand = [&](std::size_t v, abi::uint& off, abi::uint& s0, abi::uint& s1, abi::uint& s2, abi::uint& s3) {
      off = u32(base_off[v], name, "offset");
      s0 = u32(c.strides[v][lead], name, "stride");
      s1 = u32(c.strides[v][lead + 1], name, "stride");
      s2 = u32(c.strides[v][lead + 2], name, "stride");
      s3 = u32(c.strides[v][lead + 3], name, "stride");
    };
    fill_operand(0, p.out_off, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
    fill_operand(1, p.a_off, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
    if (b) fill_operand(2, p.b_off, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
    p.alpha = alpha;
    p.beta = beta;
    const std::uint32_t items = u32(inner, name, "element count");
    if (b)
      all.append(launch(ctx, entry, {&out.buffer(), &a.buffer(), &b->buffer()}, p, items));
    else
      all.append(launch(ctx, entry, {&out.buffer(), &a.buffer()}, p, items));
  }
  return all;
}

Tensor contiguous_f32(Context& ctx, const Tensor& in, Event& ev) {
  if (in.is_contiguous()) return in;
  Tensor tmp = ctx.tensor(DType::f32, in.shape());
  ev.append(copy(ctx, in, tmp));
  return tmp;
}
}  // namespace

Event fill_bits(Context& ctx, const Tensor& out, std::uint32_t bits) {
  const std::string name = "fill";
  check_owner(ctx, out, name, "out");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  abi::FillParams p{};
  p.out_off = u32(out.offset(), name, "offset");
  p.value_bits = bits;
  return launch(ctx, "fill", {&out.buffer()}, p, u32(out.numel(), name, "element count"));
}

Event fill(Context& ctx, const Tensor& out, double value) {
  const std::string name = "fill";
  auto refuse = [&](const char* why) {
    fail(name, "value " + std::to_string(value) + " for " + out.describe() + ": " + why);
  };
  switch (out.dtype()) {
    case DType::f32: {
      const float f = static_cast<float>(value);
      if (std::isfinite(value) && !std::isfinite(f)) refuse("beyond the range of f32");
      return fill_bits(ctx, out, std::bit_cast<std::uint32_t>(f));
    }
    case DType::i32:
      if (!(value >= -2147483648.0 && value <= 2147483647.0) || value != std::floor(value))
        refuse("not an integer in the range of i32");
      return fill_bits(ctx, out, static_cast<std::uint32_t>(static_cast<std::int32_t>(value)));
    case DType::u32:
      if (!(value >= 0.0 && value <= 4294967295.0) || value != std::floor(value))
        refuse("not an integer in the range of u32");
      return fill_bits(ctx, out, static_cast<std::uint32_t>(value));
  }
  fail(name, "unknown dtype of " + out.describe());
}

Event copy(Context& ctx, const Tensor& src, const Tensor& dst) {
  const std::string name = "copy";
  check_owner(ctx, src, name, "src");
  check_owner(ctx, dst, name, "dst");
  if (src.dtype() != dst.dtype()) fail(name, "src " + src.describe() + " and dst " + dst.describe() + " differ in dtype");
  if (src.numel() != dst.numel()) fail(name, "src " + src.describe() + " and dst " + dst.describe() + " differ in size");
  if (src.is_contiguous() && dst.is_contiguous()) {
    abi::CopyParams p{};
    p.in_off = u32(src.offset(), name, "offset");
    p.out_off = u32(dst.offset(), name, "offset");
    return launch(ctx, "copy", {&src.buffer(), &dst.buffer()}, p, u32(src.numel(), name, "element count"));
  }
  if (src.dtype() != DType::f32 || src.shape() != dst.shape())
    fail(name, "strided copies need f32 views of one shape, got " + src.describe() + " -> " + dst.describe());
  return elementwise(ctx, "unary", UMW_UNARY_IDENTITY, dst, src, nullptr, 1.f, 0.f, name);
}

static_assert(static_cast<std::uint32_t>(UnaryOp::hard_swish) + 1 == UMW_UNARY_COUNT, "UnaryOp and umwelt_abi.h differ");
static_assert(static_cast<std::uint32_t>(BinaryOp::prelu) + 1 == UMW_BINARY_COUNT, "BinaryOp and umwelt_abi.h differ");

Event unary(Context& ctx, UnaryOp op, const Tensor& in, const Tensor& out, float alpha, float beta) {
  const std::string name = "unary";
  check_owner(ctx, in, name, "in");
  check_owner(ctx, out, name, "out");
  check_dtype(in, {DType::f32}, name, "in");
  check_dtype(out, {DType::f32}, name, "out");
  return elementwise(ctx, "unary", static_cast<std::uint32_t>(op), out, in.broadcast_to(out.shape()), nullptr, alpha,
                     beta, name);
}

Event binary(Context& ctx, BinaryOp op, const Tensor& a, const Tensor& b, const Tensor& out) {
  const std::string name = "binary";
  check_owner(ctx, a, name, "a");
  check_owner(ctx, b, name, "b");
  check_owner(ctx, out, name, "out");
  for (const Tensor* t : {&a, &b, &out}) check_dtype(*t, {DType::f32}, name, "operand");
  if (broadcast_shapes(a.shape(), b.shape()) != out.shape())
    fail(name, "a " + a.describe() + " and b " + b.describe() + " broadcast to " +
                   to_string(broadcast_shapes(a.shape(), b.shape())) + ", not to out's " + to_string(out.shape()));
  const Tensor ab = a.broadcast_to(out.shape());
  const Tensor bb = b.broadcast_to(out.shape());
  return elementwise(ctx, "binary", static_cast<std::uint32_t>(op), out, ab, &bb, 0.f, 0.f, name);
}

namespace {
Event reduce_identity(Context& ctx, ReduceOp op, const Tensor& out) {
  if (op == ReduceOp::argmax) return fill(ctx, out, 0xffffffffu);
  return fill(ctx, out, op == ReduceOp::sum ? 0.f : -std::numeric_limits<float>::infinity());
}
void check_reduce_out(ReduceOp op, const Tensor& out, const std::string& name) {
  check_dtype(out, {op == ReduceOp::argmax ? DType::u32 : DType::f32}, name, "out");
}
}  // namespace

Event reduce(Context& ctx, ReduceOp op, const Tensor& in_view, const Tensor& out) {
  const std::string name = "reduce";
  check_owner(ctx, in_view, name, "in");
  check_owner(ctx, out, name, "out");
  check_dtype(in_view, {DType::f32}, name, "in");
  check_reduce_out(op, out, name);
  if (out.numel() != 1) fail(name, "out " + out.describe() + " must hold one element");
  if (in_view.numel() == 0) return reduce_identity(ctx, op, out);
  Event ev;
  const Tensor in = contiguous_f32(ctx, in_view, ev);
  const std::uint32_t n = u32(in.numel(), name, "element count");
  const std::uint32_t wg = ctx.work_group_size();
  const std::uint64_t per_group = std::uint64_t(wg) * UMW_REDUCE_ITEMS;

  // Pass k folds blocks of WG * ITEMS partials of pass k-1; the block layout
  // depends only on n and the work-group size, so results are repeatable.
  Buffer cur_val = in.buffer(), cur_idx = in.buffer();
  std::uint32_t cur_n = n, cur_off = u32(in.offset(), name, "offset");
  bool has_idx = false;
  while (true) {
    const std::uint32_t groups = static_cast<std::uint32_t>((cur_n + per_group - 1) / per_group);
    Buffer val = ctx.alloc(std::size_t(groups) * 4), idx = ctx.alloc(std::size_t(groups) * 4);
    abi::ReduceBlocksParams p{};
    p.op = static_cast<std::uint32_t>(op);
    p.n = cur_n;
    p.in_off = cur_off;
    p.has_idx = has_idx ? 1u : 0u;
    ev.append(launch(ctx, "reduce_blocks", {&cur_val, &cur_idx, &val, &idx}, p, groups * wg));
    cur_val = val;
    cur_idx = idx;
    cur_n = groups;
    cur_off = 0;
    has_idx = true;
    if (groups == 1) break;
  }
  const Buffer& result = op == ReduceOp::argmax ? cur_idx : cur_val;
  ev.append(copy(ctx, Tensor(result, out.dtype(), {1}), out.reshape({1})));
  return ev;
}

Event reduce_axis(Context& ctx, ReduceOp op, const Tensor& in_view, std::size_t axis, const Tensor& out) {
  const std::string name = "reduce_axis";
  check_owner(ctx, in_view, name, "in");
  check_owner(ctx, out, name, "out");
  check_dtype(in_view, {DType::f32}, name, "in");
  check_reduce_out(op, out, name);
  if (axis >= in_view.rank()) fail(name, "axis " + std::to_string(axis) + " is outside " + in_view.describe());
  Shape expect = in_view.shape();
  expect.erase(expect.begin() + static_cast<std::ptrdiff_t>(axis));
  if (out.shape() != expect || !out.is_contiguous())
    fail(name, "out " + out.describe() + " must be contiguous with shape " + to_string(expect));
  if (out.numel() == 0) return {};
  if (in_view.shape()[axis] == 0) return reduce_identity(ctx, op, out);
  Event ev;
  const Tensor in = contiguous_f32(ctx, in_view, ev);
  std::size_t outer = 1, inner = 1;
  for (std::size_t i = 0; i < axis; ++i) outer *= in.shape()[i];
  for (std::size_t i = axis + 1; i < in.rank(); ++i) inner *= in.shape()[i];
  const std::size_t len = in.shape()[axis];
  abi::ReduceAxisParams p{};
  p.op = static_cast<std::uint32_t>(op);
  p.inner = u32(inner, name, "inner size");
  p.len = u32(len, name, "axis length");
  p.in_off = u32(in.offset(), name, "offset");
  p.s_outer = u32(len * inner, name, "stride");
  p.s_axis = p.inner;
  p.s_inner = 1;
  p.out_off = u32(out.offset(), name, "offset");
  ev.append(launch(ctx, "reduce_axis", {&in.buffer(), &out.buffer(), &out.buffer()}, p,
                   u32(outer * inner, name, "output count")));
  return ev;
}

Event scatter_add(Context& ctx, const Tensor& indices, const Tensor& values, const Tensor& grid,
                  const Tensor& dropped) {
  const std::string name = "scatter_add";
  check_owner(ctx, indices, name, "indices");
  check_owner(ctx, grid, name, "grid");
  check_owner(ctx, dropped, name, "dropped");
  check_dtype(indices, {DType::u32, DType::i32}, name, "indices");
  check_dtype(grid, {DType::i32, DType::u32}, name, "grid");
  check_dtype(dropped, {DType::u32}, name, "dropped");
  const bool has_values = values.buffer().valid();
  if (has_values) {
    check_owner(ctx, values, name, "values");
    check_dtype(values, {DType::i32, DType::u32}, name, "values");
    if (values.numel() != indices.numel() || !values.is_contiguous())
      fail(name, "values " + values.describe() + " must be contiguous with one value per index " + indices.describe());
  }
  for (const Tensor* t : {&indices, &grid, &dropped})
    if (!t->is_contiguous()) fail(name, t->describe() + " must be contiguous");
  if (dropped.numel() < 1) fail(name, "dropped " + dropped.describe() + " must hold a counter");
  abi::ScatterAddParams p{};
  p.idx_off = u32(indices.offset(), name, "offset");
  p.val_off = has_values ? u32(values.offset(), name, "offset") : 0u;
  p.grid_off = u32(grid.offset(), name, "offset");
  p.grid_size = u32(grid.numel(), name, "grid size");
  p.has_values = has_values ? 1u : 0u;
  p.dropped_off = u32(dropped.offset(), name, "offset");
  const Buffer& vals = has_values ? values.buffer() : indices.buffer();
  return launch(ctx, "scatter_add", {&indices.buffer(), &vals, &grid.buffer(), &dropped.buffer()}, p,
                u32(indices.numel(), name, "index count"));
}

Shape conv3d_output_shape(const Shape& input, const Shape& weight, const Conv3dOptions& o) {
  const std::string name = "conv3d";
  if (input.size() != 5) fail(name, "input " + to_string(input) + " is not [N, C, D, H, W]");
  if (weight.size() != 5) fail(name, "weight " + to_string(weight) + " is not [K, C, kD, kH, kW]");
  const std::size_t g = o.groups;
  if (g < 1 || input[1] % g != 0 || weight[0] % g != 0)
    fail(name, "groups " + std::to_string(g) + " must divide the input channels " + std::to_string(input[1]) +
                   " and the output channels " + std::to_string(weight[0]));
  if (weight[1] * g != input[1])
    fail(name, "weight " + to_string(weight) + " expects " + std::to_string(weight[1] * g) + " input channels (" +
                   std::to_string(g) + " groups), input " + to_string(input) + " has " + std::to_string(input[1]));
  const std::array<std::uint32_t, 3> pad_end = o.padding_end.value_or(o.padding);
  Shape out = {input[0], weight[0], 0, 0, 0};
  for (std::size_t a = 0; a < 3; ++a) {
    const char* axis = a == 0 ? "d" : a == 1 ? "h" : "w";
    if (o.stride[a] < 1 || o.stride[a] > 255 || o.dilation[a] < 1 || o.dilation[a] > 255 || o.padding[a] > 255 ||
        pad_end[a] > 255)
      fail(name, std::string("stride, dilation (1..255) or padding (0..255) of axis ") + axis + " out of range");
    const std::int64_t span = std::int64_t(o.dilation[a]) * (std::int64_t(weight[2 + a]) - 1) + 1;
    const std::int64_t padded = std::int64_t(input[2 + a]) + std::int64_t(o.padding[a]) + std::int64_t(pad_end[a]);
    const std::int64_t room = padded - span;
    if (weight[2 + a] == 0 || room < 0)
      fail(name, std::string("kernel extent ") + std::to_string(span) + " along " + axis + " exceeds the padded input " +
                     std::to_string(padded));
    out[2 + a] = static_cast<std::size_t>(room / o.stride[a] + 1);
  }
  return out;
}

Event conv3d(Context& ctx, const Tensor& input, const Tensor& weight, const Tensor& bias, const Tensor& out,
             const Conv3dOptions& o) {
  const std::string name = "conv3d";
  check_owner(ctx, input, name, "input");
  check_owner(ctx, weight, name, "weight");
  check_owner(ctx, out, name, "out");
  const bool has_bias = bias.buffer().valid();
  std::vector<const Tensor*> all{&input, &weight, &out};
  if (has_bias) {
    check_owner(ctx, bias, name, "bias");
    all.push_back(&bias);
    if (bias.shape() != Shape{weight.shape().empty() ? 0 : weight.shape()[0]})
      fail(name, "bias " + bias.describe() + " must be [K] for weight " + weight.describe());
  }
  for (const Tensor* t : all) {
    check_dtype(*t, {DType::f32}, name, "operand");
    if (!t->is_contiguous()) fail(name, t->describe() + " must be contiguous");
  }
  const Shape expect = conv3d_output_shape(input.shape(), weight.shape(), o);
  if (out.shape() != expect) fail(name, "out " + out.describe() + " must be " + to_string(expect));
  abi::Conv3dParams p{};
  p.channels = u32(input.shape()[1], name, "channels");
  p.in_d = u32(input.shape()[2], name, "input depth");
  p.in_h = u32(input.shape()[3], name, "input height");
  p.in_w = u32(input.shape()[4], name, "input width");
  p.out_channels = u32(weight.shape()[0], name, "output channels");
  p.k_d = u32(weight.shape()[2], name, "kernel depth");
  p.k_h = u32(weight.shape()[3], name, "kernel height");
  p.k_w = u32(weight.shape()[4], name, "kernel width");
  p.out_d = u32(expect[2], name, "output depth");
  p.out_h = u32(expect[3], name, "output height");
  p.out_w = u32(expect[4], name, "output width");
  std::uint32_t* geo[3] = {&p.geo_d, &p.geo_h, &p.geo_w};
  for (std::size_t a = 0; a < 3; ++a) *geo[a] = o.stride[a] | (o.padding[a] << 8) | (o.dilation[a] << 16);
  p.in_off = u32(input.offset(), name, "offset");
  p.w_off = u32(weight.offset(), name, "offset");
  p.b_off = has_bias ? u32(bias.offset(), name, "offset") : 0u;
  p.out_off = u32(out.offset(), name, "offset");
  p.groups = o.groups;
  p.flags = (has_bias ? 1u : 0u) | (static_cast<std::uint32_t>(o.activation) << 8);
  p.slope = o.slope;
  const Buffer& b = has_bias ? bias.buffer() : weight.buffer();
  if (o.algorithm == Conv3dAlgorithm::direct)
    return launch(ctx, "conv3d_direct", {&input.buffer(), &weight.buffer(), &b, &out.buffer()}, p,
                  u32(out.numel(), name, "output count"));
  // conv3d_tiled: one item per block of UMW_CONV3D_TILE_K channels of a group
  // times UMW_CONV3D_TILE_W outputs along w.
  const std::size_t kg = expect[1] / o.groups, blocks = (kg + UMW_CONV3D_TILE_K - 1) / UMW_CONV3D_TILE_K;
  const std::size_t chunks = (expect[4] + UMW_CONV3D_TILE_W - 1) / UMW_CONV3D_TILE_W;
  return launch(ctx, "conv3d_tiled", {&input.buffer(), &weight.buffer(), &b, &out.buffer()}, p,
                u32(expect[0] * o.groups * blocks * expect[2] * expect[3] * chunks, name, "output count"));
}

Shape pool3d_output_shape(const Shape& input, const Pool3dOptions& o) {
  const std::string name = "pool3d";
  if (input.size() != 5) fail(name, "input " + to_string(input) + " is not [N, C, D, H, W]");
  Shape out = {input[0], input[1], 0, 0, 0};
  for (std::size_t a = 0; a < 3; ++a) {
    const std::string axis = a == 0 ? "d" : a == 1 ? "h" : "w";
    if (o.kernel[a] < 1 || o.kernel[a] > 255) fail(name, "kernel size of axis " + axis + " must be 1..255");
    if (o.stride[a] < 1 || o.stride[a] > 255) fail(name, "stride of axis " + axis + " must be 1..255");
    if (o.dilation[a] < 1 || o.dilation[a] > 255) fail(name, "dilation of axis " + axis + " must be 1..255");
    if (o.padding[a] > 255 || o.padding_end[a] > 255) fail(name, "padding of axis " + axis + " must be 0..255");
    const std::int64_t in = std::int64_t(input[2 + a]), stride = o.stride[a];
    const std::int64_t extent = std::int64_t(o.dilation[a]) * (o.kernel[a] - 1) + 1;
    const std::int64_t room = in + o.padding[a] + o.padding_end[a] - extent;
    if (room < 0)
      fail(name, "window extent " + std::to_string(extent) + " along " + axis + " exceeds the padded input " +
                     std::to_string(in + o.padding[a] + o.padding_end[a]));
    std::int64_t n = (room + (o.ceil_mode ? stride - 1 : 0)) / stride + 1;
    // PyTorch's ceil_mode rule: the last window must start inside the input
    // or the leading padding, never in the trailing padding alone.
    if (o.ceil_mode && (n - 1) * stride >= in + o.padding[a]) --n;
    out[2 + a] = static_cast<std::size_t>(n);
  }
  return out;
}

namespace {
Event pool3d_call(Context& ctx, const std::string& name, std::uint32_t op, const Tensor& input, const Tensor& out,
                  const Pool3dOptions& o) {
  check_owner(ctx, input, name, "input");
  check_owner(ctx, out, name, "out");
  check_dtype(input, {DType::f32}, name, "input");
  check_dtype(out, {DType::f32}, name, "out");
  if (!input.is_contiguous()) fail(name, "input " + input.describe() + " must be contiguous");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  const Shape expect = pool3d_output_shape(input.shape(), o);
  if (out.shape() != expect) fail(name, "out " + out.describe() + " must be " + to_string(expect));
  abi::Pool3dParams p{};
  p.op = op;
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
  u32(input.numel(), name, "input element count");
  p.in_off = u32(input.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  return launch(ctx, "pool3d", {&input.buffer(), &out.buffer()}, p, u32(out.numel(), name, "output count"));
}
}  // namespace

Event maxpool3d(Context& ctx, const Tensor& input, const Tensor& out, const Pool3dOptions& options) {
  return pool3d_call(ctx, "maxpool3d", UMW_POOL_MAX, input, out, options);
}

Event avgpool3d(Context& ctx, const Tensor& input, const Tensor& out, const Pool3dOptions& options) {
  return pool3d_call(ctx, "avgpool3d", options.count_include_pad ? UMW_POOL_AVG_INCLUDE_PAD : UMW_POOL_AVG, input,
                     out, options);
}

Event global_avgpool(Context& ctx, const Tensor& input_view, const Tensor& out) {
  const std::string name = "global_avgpool";
  check_owner(ctx, input_view, name, "input");
  check_owner(ctx, out, name, "out");
  check_dtype(input_view, {DType::f32}, name, "input");
  check_dtype(out, {DType::f32}, name, "out");
  const Shape& is = input_view.shape();
  if (is.size() < 2) fail(name, "input " + input_view.describe() + " is not [N, C, ...]");
  std::size_t spatial = 1;
  for (std::size_t i = 2; i < is.size(); ++i) spatial *= is[i];
  bool out_ok = out.rank() >= 2 && out.shape()[0] == is[0] && out.shape()[1] == is[1];
  for (std::size_t i = 2; out_ok && i < out.rank(); ++i) out_ok = out.shape()[i] == 1;
  if (!out_ok || !out.is_contiguous())
    fail(name, "out " + out.describe() + " must be contiguous [" + std::to_string(is[0]) + ", " +
                   std::to_string(is[1]) + "] or that with trailing 1s");
  if (out.numel() == 0) return {};
  if (spatial == 0) fail(name, "input " + input_view.describe() + " has no spatial elements to average");
  Event ev;
  const Tensor in = contiguous_f32(ctx, input_view, ev);
  abi::GlobalPoolParams p{};
  p.spatial = u32(spatial, name, "spatial size");
  u32(in.numel(), name, "input element count");
  p.in_off = u32(in.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  const std::uint64_t items = std::uint64_t(out.numel()) * ctx.work_group_size();
  ev.append(launch(ctx, "global_avgpool", {&in.buffer(), &out.buffer()}, p, u32(items, name, "N*C*work-group size")));
  return ev;
}

namespace {
// Largest element index a strided view reaches (0 for an empty view).
std::uint64_t last_index(const Tensor& t) {
  std::uint64_t at = t.offset();
  for (std::size_t d = 0; d < t.rank(); ++d) {
    if (t.shape()[d] == 0) return 0;
    at += std::uint64_t(t.shape()[d] - 1) * t.strides()[d];
  }
  return at;
}

// True when two views of one buffer may share elements (their index ranges intersect).
bool may_overlap(const Tensor& x, const Tensor& y) {
  if (detail::Access::impl(x.buffer()) != detail::Access::impl(y.buffer()) || x.numel() == 0 || y.numel() == 0)
    return false;
  return x.offset() <= last_index(y) && y.offset() <= last_index(x);
}
}  // namespace

Event gemm(Context& ctx, const Tensor& a, const Tensor& b, const Tensor& c, const Tensor& out, const GemmOptions& o) {
  const std::string name = "gemm";
  check_owner(ctx, a, name, "a");
  check_owner(ctx, b, name, "b");
  check_owner(ctx, out, name, "out");
  check_dtype(a, {DType::f32}, name, "a");
  check_dtype(b, {DType::f32}, name, "b");
  check_dtype(out, {DType::f32}, name, "out");
  if (a.rank() != 2 && a.rank() != 3) fail(name, "a " + a.describe() + " is not [M, K] or [B, M, K]");
  if (b.rank() != 2 && b.rank() != 3) fail(name, "b " + b.describe() + " is not [K, N] or [B, K, N]");
  const std::size_t M = a.shape()[a.rank() - 2], K = a.shape()[a.rank() - 1];
  const std::size_t N = b.shape()[b.rank() - 1];
  if (b.shape()[b.rank() - 2] != K)
    fail(name, "a " + a.describe() + " has K = " + std::to_string(K) + " columns but b " + b.describe() + " has " +
                   std::to_string(b.shape()[b.rank() - 2]) + " rows");
  const std::size_t ba = a.rank() == 3 ? a.shape()[0] : 1, bb = b.rank() == 3 ? b.shape()[0] : 1;
  if (ba != bb && ba != 1 && bb != 1)
    fail(name, "batch sizes of a " + a.describe() + " and b " + b.describe() + " differ and neither is 1");
  const std::size_t batch = std::max(ba, bb);
  const Shape expect = (a.rank() == 3 || b.rank() == 3) ? Shape{batch, M, N} : Shape{M, N};
  if (out.shape() != expect || !out.is_contiguous())
    fail(name, "out " + out.describe() + " must be contiguous with shape " + to_string(expect));
  if (!std::isfinite(o.alpha) || !std::isfinite(o.beta) || !std::isfinite(o.slope))
    fail(name, "alpha, beta and slope must be finite");
  const bool has_c = c.buffer().valid();
  Tensor cb;
  if (has_c) {
    check_owner(ctx, c, name, "c");
    check_dtype(c, {DType::f32}, name, "c");
    bool fits = c.rank() <= expect.size();
    for (std::size_t i = 0; fits && i < c.rank(); ++i) {
      const std::size_t want = expect[expect.size() - c.rank() + i];
      fits = c.shape()[i] == want || c.shape()[i] == 1;
    }
    if (!fits) fail(name, "c " + c.describe() + " does not broadcast to out's shape " + to_string(expect));
    cb = c.broadcast_to(expect);
  }
  if (out.numel() == 0) return {};
  // The CPU keeps partial sums in out, so an input sharing its memory would be
  // read after it was overwritten.
  for (const auto& [t, what] : {std::pair<const Tensor*, const char*>{&a, "a"}, {&b, "b"}, {&c, "c"}})
    if (t->buffer().valid() && may_overlap(out, *t))
      fail(name, "out " + out.describe() + " overlaps " + what + " " + t->describe());

  // Batch strides of 0 repeat a matrix that has no batch dim (or a batch of 1).
  auto batch_stride = [](const Tensor& t) -> std::size_t { return t.rank() == 3 && t.shape()[0] > 1 ? t.strides()[0] : 0; };
  for (const Tensor* t : std::initializer_list<const Tensor*>{&a, &b, &cb, &out})
    if (t->buffer().valid() && last_index(*t) > std::numeric_limits<std::uint32_t>::max())
      fail(name, t->describe() + " reaches past the 2^32 elements a kernel indexes");
  abi::GemmParams p{};
  p.m = u32(M, name, "M");
  p.n = u32(N, name, "N");
  p.k = u32(K, name, "K");
  p.a_off = u32(a.offset(), name, "offset");
  p.a_sb = u32(batch_stride(a), name, "stride");
  p.a_sm = u32(a.strides()[a.rank() - 2], name, "stride");
  p.a_sk = u32(a.strides()[a.rank() - 1], name, "stride");
  p.b_off = u32(b.offset(), name, "offset");
  p.b_sb = u32(batch_stride(b), name, "stride");
  p.b_sk = u32(b.strides()[b.rank() - 2], name, "stride");
  p.b_sn = u32(b.strides()[b.rank() - 1], name, "stride");
  if (has_c) {
    const std::size_t r = cb.rank();
    p.c_off = u32(cb.offset(), name, "offset");
    p.c_sb = r == 3 ? u32(cb.strides()[0], name, "stride") : 0u;
    p.c_sm = u32(cb.strides()[r - 2], name, "stride");
    p.c_sn = u32(cb.strides()[r - 1], name, "stride");
  }
  p.out_off = u32(out.offset(), name, "offset");
  p.has_c = has_c ? 1u : 0u;
  p.act = static_cast<std::uint32_t>(o.activation);
  p.alpha = o.alpha;
  p.beta = o.beta;
  p.slope = o.slope;
  const Buffer& cbuf = has_c ? cb.buffer() : out.buffer();
  // Thin products (fewer rows or columns than a quarter tile) would leave most
  // of a tile idle: one item per output instead. Else one work-group per
  // output tile per batch (tile geometry: umwelt_abi.h).
  const std::uint64_t wg = ctx.work_group_size(), tm = UMW_GEMM_TILE_M, tn = UMW_GEMM_TILE_N(wg);
  if (M * 4 < tm || N * 4 < tn)
    return launch(ctx, "gemm_small", {&a.buffer(), &b.buffer(), &cbuf, &out.buffer()}, p,
                  u32(out.numel(), name, "output count"));
  const std::uint64_t groups = std::uint64_t(batch) * ((M + tm - 1) / tm) * ((N + tn - 1) / tn);
  return launch(ctx, "gemm_tiled", {&a.buffer(), &b.buffer(), &cbuf, &out.buffer()}, p,
                u32(groups * wg, name, "work-item count"));
}

Event dense(Context& ctx, const Tensor& x, const Tensor& weight, const Tensor& bias, const Tensor& out,
            Activation activation, float slope) {
  const std::string name = "dense";
  check_owner(ctx, x, name, "x");
  check_owner(ctx, weight, name, "weight");
  if (x.rank() != 2) fail(name, "x " + x.describe() + " is not [M, K]");
  if (weight.rank() != 2) fail(name, "weight " + weight.describe() + " is not [N, K]");
  if (weight.shape()[1] != x.shape()[1])
    fail(name, "weight " + weight.describe() + " expects K = " + std::to_string(weight.shape()[1]) + " inputs, x " +
                   x.describe() + " has " + std::to_string(x.shape()[1]));
  if (bias.buffer().valid() && bias.shape() != Shape{weight.shape()[0]})
    fail(name, "bias " + bias.describe() + " must be [N] = [" + std::to_string(weight.shape()[0]) + "]");
  GemmOptions o;
  o.activation = activation;
  o.slope = slope;
  return gemm(ctx, x, weight.permute({1, 0}), bias, out, o);
}

Event softmax(Context& ctx, const Tensor& in, const Tensor& out, std::size_t axis, bool log) {
  const std::string name = log ? "log_softmax" : "softmax";
  check_owner(ctx, in, name, "in");
  check_owner(ctx, out, name, "out");
  check_dtype(in, {DType::f32}, name, "in");
  check_dtype(out, {DType::f32}, name, "out");
  if (!in.is_contiguous()) fail(name, "in " + in.describe() + " must be contiguous");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  if (out.shape() != in.shape()) fail(name, "out " + out.describe() + " must have in's shape " + to_string(in.shape()));
  if (axis >= in.rank()) fail(name, "axis " + std::to_string(axis) + " is outside " + in.describe());
  if (in.numel() == 0) return {};
  std::size_t outer = 1, inner = 1;
  for (std::size_t i = 0; i < axis; ++i) outer *= in.shape()[i];
  for (std::size_t i = axis + 1; i < in.rank(); ++i) inner *= in.shape()[i];
  abi::SoftmaxParams p{};
  p.len = u32(in.shape()[axis], name, "axis length");
  p.inner = u32(inner, name, "inner size");
  u32(in.numel(), name, "element count");
  p.in_off = u32(in.offset(), name, "offset");
  p.out_off = u32(out.offset(), name, "offset");
  p.log_out = log ? 1u : 0u;
  const std::uint64_t lines = std::uint64_t(outer) * inner, wg = ctx.work_group_size();
  // Long lines (a flattened tensor, len up to ~1e6) get a work-group each;
  // short ones (class scores) an item each. docs/KERNELS.md states the rule.
  if (p.len > 2 * wg)
    return launch(ctx, "softmax_wide", {&in.buffer(), &out.buffer()}, p, u32(lines * wg, name, "lines * work-group size"));
  return launch(ctx, "softmax", {&in.buffer(), &out.buffer()}, p, u32(lines, name, "line count"));
}

Event occupancy_input(Context& ctx, OccupancyModel model, const Tensor& grid, const Tensor& passes,
                      const Tensor& out) {
  const std::string name = "occupancy_input";
  check_owner(ctx, grid, name, "grid");
  check_owner(ctx, out, name, "out");
  check_dtype(out, {DType::f32}, name, "out");
  if (!out.is_contiguous()) fail(name, "out " + out.describe() + " must be contiguous");
  if (out.shape() != grid.shape())
    fail(name, "out " + out.describe() + " must have the grid's shape " + to_string(grid.shape()));
  const bool has_passes = passes.buffer().valid();
  std::uint32_t code = UMW_OCC_HIT;
  if (model == OccupancyModel::binary_logodds) {
    code = UMW_OCC_BINARY_LOGODDS;
    check_dtype(grid, {DType::f32}, name, "grid (f32 log-odds for binary_logodds)");
  } else {
    check_dtype(grid, {DType::u32}, name, "grid (u32 hit counts for density and hit)");
  }
  if (model == OccupancyModel::density) {
    code = UMW_OCC_DENSITY;
    if (!has_passes) fail(name, "passes must be given (u32 pass counts) for the density model");
    check_owner(ctx, passes, name, "passes");
    check_dtype(passes, {DType::u32}, name, "passes");
    if (passes.shape() != grid.shape())
      fail(name, "passes " + passes.describe() + " must have the grid's shape " + to_string(grid.shape()));
  } else if (has_passes) {
    fail(name, "passes " + passes.describe() + " is used only by the density model; pass an empty Tensor");
  }
  // The element-wise launcher coalesces the views; without passes the grid
  // stands in as the unused third operand.
  const Tensor& b = has_passes ? passes : grid;
  return elementwise(ctx, "occupancy_input", code, out, grid, &b, 0.f, 0.f, name);
}

}  // namespace umwelt::ops
