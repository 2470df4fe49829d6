// ONNX pooling: MaxPool (with Indices), MaxUnpool, AveragePool (1-3 spatial dims on the 3-D
// kernels), GlobalAveragePool.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"
#include "umwelt/unpool.hpp"

namespace umwelt::onnx {
namespace {

// The input of a pooling node (1-3 spatial dims) and its window attributes.
ops::Pool3dOptions pool_options(Importer& im, const Shape& xs) {
  if (xs.size() < 3 || xs.size() > 5) im.fail("input " + to_string(xs) + ": only 1-3 spatial dims are supported");
  const std::size_t dims = xs.size() - 2;
  const auto ks = im.attr_ints("kernel_shape");
  if (ks.size() != dims) im.fail("attribute `kernel_shape` must have " + std::to_string(dims) + " values");
  std::vector<std::size_t> kernel;
  for (auto k : ks) {
    if (k < 1 || k > 255) im.fail("attribute `kernel_shape` value " + std::to_string(k) + " is outside 1..255");
    kernel.push_back(static_cast<std::size_t>(k));
  }
  const Spatial s = spatial_attrs(im, dims, xs, kernel);
  ops::Pool3dOptions o;
  o.kernel = s.kernel;
  o.stride = s.stride;
  o.padding = s.pad_begin;
  o.padding_end = s.pad_end;
  o.dilation = s.dilation;
  return o;
}

// MaxPool / AveragePool on the 3-D kernels (1-3 spatial dims). MaxPool's
// Indices output is a second layer (maxpool_indices, u32) on the same input.
void build_pool(Importer& im, const NodeProto& n) {
  const bool max = n.op_type() == "MaxPool";
  const bool indices = max && n.output_size() > 1 && !n.output(1).empty();
  im.no_extra_outputs(indices ? 2 : 1);
  const ValueId x = im.in(0);
  const std::int64_t storage_order = im.attr_int("storage_order", 0);
  if (storage_order != 0 && storage_order != 1)
    im.fail("attribute `storage_order` = " + std::to_string(storage_order) + " is not 0 or 1");
  Layer l = im.layer(max ? "maxpool" : "avgpool");
  l.inputs = {x};
  l.pool = pool_options(im, im.graph.shape(x));
  l.pool.ceil_mode = im.attr_int("ceil_mode", 0) != 0;
  l.pool.count_include_pad = im.attr_int("count_include_pad", 0) != 0;
  if (indices) {
    Layer li = l;
    li.op = "maxpool_indices";
    li.name = l.name + "/indices";
    li.attributes["column_major"] = {double(storage_order)};
    im.define(1, im.graph.add(li));
  }
  im.define(0, im.graph.add(l));
}

// MaxUnpool: values X, u32 indices I (flat over the whole output), and an
// optional output_shape, which must be a constant.
void build_max_unpool(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0), idx = im.in(1);
  Layer l = im.layer("max_unpool");
  l.inputs = {x, idx};
  l.pool = pool_options(im, im.graph.shape(x));
  if (im.has_input(2)) {
    std::vector<double> shape;
    for (std::int64_t d : im.int_constant(2)) shape.push_back(double(d));
    l.attributes["output_shape"] = shape;
  }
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
                          "1-3 spatial dims; Indices output (INT64 as u32, flat over the whole input; "
                          "storage_order 0 or 1)"},
                         build_pool};
const OpEntry op_MaxUnpool{{"MaxUnpool",
                            9,
                            17,
                            {"kernel_shape", "pads", "strides"},
                            "1-3 spatial dims; I u32 (INT64 in the model); output_shape a constant; "
                            "colliding indices: the last wins; out-of-range ones are skipped"},
                           build_max_unpool};
const OpEntry op_AveragePool{{"AveragePool",
                              6,
                              17,
                              {"auto_pad", "ceil_mode", "count_include_pad", "kernel_shape", "pads", "strides"},
                              "1-3 spatial dims"},
                             build_pool};
const OpEntry op_GlobalAveragePool{{"GlobalAveragePool", 1, 17, {}, "[N, C, spatial...] -> [N, C, 1...]"},
                                   build_global_avgpool};

}  // namespace umwelt::onnx
