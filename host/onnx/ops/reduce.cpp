// ONNX ReduceMean, ReduceMax, ReduceSum (an nn `reduce` layer on the reduce
// family's reduce_axis). Each op's support-table row (docs/ONNX.md) is defined
// beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_reduce(Importer& im, const NodeProto& n) {
  const ValueId x = im.in(0);
  const std::string& t = n.op_type();
  // ReduceSum takes axes as an input from opset 13 (the others from 18).
  const bool axes_input = t == "ReduceSum" && im.opset >= 13;
  std::vector<std::int64_t> axes;
  if (axes_input) {
    if (im.has_input(1)) axes = im.int_constant(1);
  } else {
    axes = im.attr_ints("axes");
  }
  if (axes.empty() && axes_input && im.attr_int("noop_with_empty_axes", 0) != 0) {
    im.define(0, x);  // no axes: the input unchanged
    return;
  }
  std::vector<double> at;
  for (std::int64_t a : axes) at.push_back(double(im.axis(a, im.rank(x), "axes", true)));
  Layer l = im.layer("reduce");
  l.inputs = {x};
  const double op = t == "ReduceSum" ? 0 : t == "ReduceMax" ? 1 : 2;
  l.attributes = {{"op", {op}}, {"axes", at}, {"keepdims", {double(im.attr_int("keepdims", 1) != 0)}}};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_ReduceMean{{"ReduceMean", 1, 17, {"axes", "keepdims"},
                             "the reduced axes (of size > 1) must be neighbours; sum, then a scale by 1 / count"},
                            build_reduce};
const OpEntry op_ReduceMax{{"ReduceMax", 1, 17, {"axes", "keepdims"}, "as ReduceMean; NaN propagates"},
                           build_reduce};
const OpEntry op_ReduceSum{{"ReduceSum", 1, 17, {"axes", "keepdims", "noop_with_empty_axes"},
                            "as ReduceMean; axes an input from opset 13, which must be a constant"},
                           build_reduce};

}  // namespace umwelt::onnx
