// Host side of the conv_transpose family: argument checks, the output size and
// the parameter struct. The rule the kernels follow: kernels/shared/umwelt_conv_transpose.h.
#include "umwelt/conv_transpose.hpp"

#include <string>

#include "ops_support.hpp"
#include "umwelt_conv_transpose.h"

namespace umwelt::ops {
namespace {
namespace abi = umwelt::abi;
using namespace support;
}  // namespace

Shape conv_transpose_output_shape(const Shape& input, const Shape& weight, const ConvTransposeOptions& o) {
  const std::string name = "conv_transpose";
  if (input.size() != 5) fail(name, "input " + to_string(input) + " is not [N, C, D, H, W]");
  if (weight.size() != 5) fail(name, "weight " + to_string(weight) + " is not [C, K / groups, kD, kH, kW]");
  const std::size_t g = o.groups;
  if (g < 1 || input[1] % g != 0)
    fail(name, "groups " + std::to_string(g) + " must divide the input channels " + std::to_string(input[1]));
  if (weight[0] != input[1])
    fail(name, "weight " + to_string(weight) + " expects " + std::to_string(weight[0]) + " input channels, input " +
                   to_string(input) + " has " + std::to_string(input[1]));
  if (weight[1] == 0) fail(name, "weight " + to_string(weight) + " has no output channels");
  const std::array<std::uint32_t, 3> pad_end = o.padding_end.value_or(o.padding);
  Shape out = {input[0], weight[1] * g, 0, 0, 0};
  for (std::size_t a = 0; a < 3; ++a) {
    const char* axis = a == 0 ? "d" : a == 1 ? "h" : "w";
    if (o.stride[a] < 1 || o.stride[a] > 255 || o.dilation[a] < 1 || o.dilation[a] > 255)
      fail(name, std::string("stride or dilation of axis ") + axis + " must be 1..255");
    if (o.padding[a] > 255 || pad_end[a] > 255 || o.output_padding[a] > 255)
      fail(name, std::string("padding, padding_end or output_padding of axis ") + axis + " must be 0..255");
    if (input[2 + a] == 0 || weight[2 + a] == 0)
      fail(name, std::string("input ") + to_string(input) + " or weight " + to_string(weight) + " is empty along " +
                     axis);
    const std::int64_t full = (std::int64_t(input[2 + a]) - 1) * o.stride[a] +
                              std::int64_t(o.dilation[a]) * (std::int64_t(weight[2 + a]) - 1) + 1 +
                              o.output_padding[a];
    const std::int64_t n = full - o.padding[a] - pad_end[a];
    if (n < 1)
      fail(name, std::string("padding ") + std::to_string(o.padding[a]) + " + " + std::to_string(pad_end[a]) +
                     " along " + axis + " leaves no output of the " + std::to_string(full) + " a full transposed " +
                     "convolution gives");
    out[2 + a] = static_cast<std::size_t>(n);
  }
  return out;
}

Event conv_transpose(Context& ctx, const Tensor& input, const Tensor& weight, const Tensor& bias, const Tensor& out,
                     const ConvTransposeOptions& o) {
  const std::string name = "conv_transpose";
  check_owner(ctx, input, name, "input");
  check_owner(ctx, weight, name, "weight");
  check_owner(ctx, out, name, "out");
  const bool has_bias = bias.buffer().valid();
  const Shape expect = conv_transpose_output_shape(input.shape(), weight.shape(), o);
  std::vector<std::pair<const Tensor*, const char*>> all{{&input, "input"}, {&weight, "weight"}, {&out, "out"}};
  if (has_bias) {
    check_owner(ctx, bias, name, "bias");
    all.push_back({&bias, "bias"});
    if (bias.shape() != Shape{expect[1]})
      fail(name, "bias " + bias.describe() + " must be [" + std::to_string(expect[1]) + "] (the output channels)");
  }
  for (const auto& [t, what] : all) {
    check_dtype(*t, {DType::f32}, name, what);
    if (!t->is_contiguous()) fail(name, std::string(what) + " " + t->describe() + " must be contiguous");
  }
  if (out.shape() != expect) fail(name, "out " + out.describe() + " must be " + to_string(expect));
  abi::ConvTransposeParams p{};
  p.channels = u32(input.shape()[1], name, "channels");
  p.in_d = u32(input.shape()[2], name, "input depth");
  p.in_h = u32(input.shape()[3], name, "input height");
  p.in_w = u32(input.shape()[4], name, "input width");
  p.out_channels = u32(expect[1], name, "output channels");
  p.k_d = u32(weight.shape()[2], name, "kernel depth");
  p.k_h = u32(weight.shape()[3], name, "kernel height");
  p.k_w = u32(weight.shape()[4], name, "kernel width");
  p.out_d = u32(expect[2], name, "output depth");
  p.out_h = u32(expect[3], name, "output height");
  p.out_w = u32(expect[4], name, "output width");
  std::uint32_t* geo[3] = {&p.geo_d, &p.geo_h, &p.geo_w};
  for (std::size_t a = 0; a < 3; ++a) *geo[a] = o.stride[a] | (o.padding[a] << 8) | (o.dilation[a] << 16);
  // The kernels index the input, weight and output with 32-bit offsets.
  u32(input.offset() + input.numel(), name, "input extent");
  u32(weight.offset() + weight.numel(), name, "weight extent");
  u32(out.offset() + out.numel(), name, "output extent");
  p.in_off = u32(input.offset(), name, "offset");
  p.w_off = u32(weight.offset(), name, "offset");
  p.b_off = has_bias ? u32(bias.offset(), name, "offset") : 0u;
  p.out_off = u32(out.offset(), name, "offset");
  p.groups = o.groups;
  p.flags = (has_bias ? 1u : 0u) | (static_cast<std::uint32_t>(o.activation) << 8);
  p.slope = o.slope;
  const Buffer& b = has_bias ? bias.buffer() : weight.buffer();
  return launch(ctx, "conv_transpose", {&input.buffer(), &weight.buffer(), &b, &out.buffer()}, p,
                u32(out.numel(), name, "output count"));
}

}  // namespace umwelt::ops
