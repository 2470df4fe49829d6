// ONNX pooling: MaxPool, AveragePool (1-3 spatial dims on the 3-D kernels), GlobalAveragePool.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

// MaxPool / AveragePool on the 3-D kernels (1-3 spatial dims).
void build_pool(Importer& im, const NodeProto& n) {
  const bool max = n.op_type() == "MaxPool";
  im.no_extra_outputs(1);  // MaxPool's Indices output is not supported
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.size() < 3 || xs.size() > 5) im.fail("input " + to_string(xs) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2;
  const auto ks = im.attr_ints("kernel_shape");
  if (ks.size() != dims) im.fail("attribute `kernel_shape` must have " + std::to_string(dims) + " values");
  std::vector<std::size_t> kernel;
  for (auto k : ks) {
    if (k < 1 || k > 255) im.fail("attribute `kernel_shape` value " + std::to_string(k) + " is outside 1..255");
    kernel.push_back(static_cast<std::size_t>(k));
  }
  if (im.attr_int("storage_order", 0) != 0) im.fail("attribute `storage_order` = 1 is not supported");
  const Spatial s = spatial_attrs(im, dims, xs, kernel);
  Layer l = im.layer(max ? "maxpool" : "avgpool");
  l.inputs = {x};
  l.pool.kernel = s.kernel;
  l.pool.stride = s.stride;
  l.pool.padding = s.pad_begin;
  l.pool.padding_end = s.pad_end;
  l.pool.dilation = s.dilation;
  l.pool.ceil_mode = im.attr_int("ceil_mode", 0) != 0;
  l.pool.count_include_pad = im.attr_int("count_include_pad", 0) != 0;
  im.define(0, im.graph.add(l));
}

void build_global_avgpool(Importer& im, const NodeProto&) {
  Layer l = im.layer("global_avgpool");
  l.inputs = {im.in(0)};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_MaxPool{{"MaxPool",
                          6,
                          17,
                          {"auto_pad", "ceil_mode", "dilations", "kernel_shape", "pads", "storage_order", "strides"},
                          "1-3 spatial dims; no Indices output; storage_order 0"},
                         build_pool};
const OpEntry op_AveragePool{{"AveragePool",
                              6,
                              17,
                              {"auto_pad", "ceil_mode", "count_include_pad", "kernel_shape", "pads", "strides"},
                              "1-3 spatial dims"},
                             build_pool};
const OpEntry op_GlobalAveragePool{{"GlobalAveragePool", 1, 17, {}, "[N, C, spatial...] -> [N, C, 1...]"},
                                   build_global_avgpool};

}  // namespace umwelt::onnx
