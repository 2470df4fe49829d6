// ONNX ConvTranspose: 1-3 spatial dims on the 3-D kernel. Its padding rules
// differ from Conv's: with output_shape (or auto_pad SAME_*, whose output is
// input * stride) the pads follow from the shape asked for.
#include <algorithm>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_conv_transpose(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0), w = im.in(1);
  const Shape xs = im.graph.shape(x), ws = im.graph.shape(w);
  if (xs.size() < 3 || xs.size() > 5 || ws.size() != xs.size())
    im.fail("input " + to_string(xs) + " / weight " + to_string(ws) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2, lead = 3 - dims;
  const auto ks = im.attr_ints("kernel_shape");
  if (!ks.empty() && !std::equal(ks.begin(), ks.end(), ws.begin() + 2, ws.end(),
                                 [](std::int64_t a, std::size_t b) { return a == std::int64_t(b); }))
    im.fail("attribute `kernel_shape` does not match the weight " + to_string(ws));
  const std::int64_t group = im.attr_int("group", 1);
  if (group < 1 || xs[1] % std::uint64_t(group) || xs[1] != ws[0])
    im.fail("attribute `group` = " + std::to_string(group) + " does not fit input " + to_string(xs) + " and weight " +
            to_string(ws) + " ([C, M / group, kernel...])");
  // strides, dilations and explicit pads as for Conv (auto_pad is redone below).
  Spatial s = spatial_attrs(im, dims, xs, {ws.begin() + 2, ws.end()});
  std::array<std::uint32_t, 3> out_pad{0, 0, 0};
  const auto op = im.attr_ints("output_padding");
  if (!op.empty() && op.size() != dims)
    im.fail("attribute `output_padding` has " + std::to_string(op.size()) + " values, expected " +
            std::to_string(dims));
  for (std::size_t i = 0; i < op.size(); ++i) {
    if (op[i] < 0 || op[i] > 255)
      im.fail("attribute `output_padding` value " + std::to_string(op[i]) + " is outside 0..255");
    out_pad[lead + i] = static_cast<std::uint32_t>(op[i]);
  }
  // output_shape: spatial sizes (a full [N, C, ...] shape is accepted too).
  std::vector<std::int64_t> shape = im.attr_ints("output_shape");
  if (shape.size() == dims + 2) shape.erase(shape.begin(), shape.begin() + 2);
  if (!shape.empty() && shape.size() != dims)
    im.fail("attribute `output_shape` has " + std::to_string(shape.size()) + " values, expected " +
            std::to_string(dims));
  const std::string auto_pad = im.attr_string("auto_pad", "NOTSET");
  const bool same = auto_pad == "SAME_UPPER" || auto_pad == "SAME_LOWER";
  if (shape.empty() && same)
    for (std::size_t i = 0; i < dims; ++i) shape.push_back(std::int64_t(xs[2 + i]) * s.stride[lead + i]);
  for (std::size_t i = 0; i < shape.size(); ++i) {
    const std::size_t a = lead + i;
    if (shape[i] < 1) im.fail("attribute `output_shape` value " + std::to_string(shape[i]) + " is not positive");
    const std::int64_t total = std::int64_t(s.stride[a]) * (std::int64_t(xs[2 + i]) - 1) + out_pad[a] +
                               std::int64_t(s.dilation[a]) * (std::int64_t(s.kernel[a]) - 1) + 1 - shape[i];
    if (total < 0) {
      // A larger output than the full one: zeros (and the bias) after it, as
      // output_padding gives.
      if (out_pad[a] - total > 255) im.fail("attribute `output_shape` asks for more than 255 extra outputs");
      out_pad[a] = static_cast<std::uint32_t>(out_pad[a] - total);
      s.pad_begin[a] = s.pad_end[a] = 0;
      continue;
    }
    if (total > 510) im.fail("attribute `output_shape` needs padding beyond 255");
    const auto small = static_cast<std::uint32_t>(total / 2), large = static_cast<std::uint32_t>(total - total / 2);
    // SAME_UPPER puts the odd one at the end; NOTSET and SAME_LOWER at the start.
    s.pad_begin[a] = auto_pad == "SAME_UPPER" ? small : large;
    s.pad_end[a] = auto_pad == "SAME_UPPER" ? large : small;
  }
  Layer l = im.layer("conv_transpose");
  l.inputs = {x, w};
  if (im.has_input(2)) l.inputs.push_back(im.in(2));
  l.conv_transpose.stride = s.stride;
  l.conv_transpose.padding = s.pad_begin;
  l.conv_transpose.padding_end = s.pad_end;
  l.conv_transpose.output_padding = out_pad;
  l.conv_transpose.dilation = s.dilation;
  l.conv_transpose.groups = static_cast<std::uint32_t>(group);
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_ConvTranspose{
    {"ConvTranspose",
     1,
     17,
     {"auto_pad", "dilations", "group", "kernel_shape", "output_padding", "output_shape", "pads", "strides"},
     "1-3 spatial dims; groups; pads, output_padding, output_shape, auto_pad (NOTSET, VALID, SAME_UPPER, SAME_LOWER)"},
    build_conv_transpose};

}  // namespace umwelt::onnx
