// ONNX Conv: 1-3 spatial dims on the 3-D kernel.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <algorithm>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_conv(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0), w = im.in(1);
  const Shape xs = im.graph.shape(x), ws = im.graph.shape(w);
  if (xs.size() < 3 || xs.size() > 5 || ws.size() != xs.size())
    im.fail("input " + to_string(xs) + " / weight " + to_string(ws) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2;
  const auto ks = im.attr_ints("kernel_shape");
  if (!ks.empty() && !std::equal(ks.begin(), ks.end(), ws.begin() + 2, ws.end(),
                                 [](std::int64_t a, std::size_t b) { return a == std::int64_t(b); }))
    im.fail("attribute `kernel_shape` does not match the weight " + to_string(ws));
  const std::int64_t group = im.attr_int("group", 1);
  if (group < 1 || ws[0] % std::uint64_t(group) || xs[1] != ws[1] * std::uint64_t(group))
    im.fail("attribute `group` = " + std::to_string(group) + " does not fit input " + to_string(xs) + " and weight " +
            to_string(ws));
  Spatial s = spatial_attrs(im, dims, xs, {ws.begin() + 2, ws.end()});
  Layer l = im.layer("conv");
  l.inputs = {x, w};
  if (im.has_input(2)) l.inputs.push_back(im.in(2));
  l.conv.stride = s.stride;
  l.conv.padding = s.pad_begin;
  l.conv.padding_end = s.pad_end;
  l.conv.dilation = s.dilation;
  l.conv.groups = static_cast<std::uint32_t>(group);
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_Conv{{"Conv",
                       6,
                       17,
                       {"auto_pad", "dilations", "group", "kernel_shape", "pads", "strides"},
                       "1-3 spatial dims; groups; pads, auto_pad (NOTSET, VALID, SAME_UPPER, SAME_LOWER)"},
                      build_conv};

}  // namespace umwelt::onnx
