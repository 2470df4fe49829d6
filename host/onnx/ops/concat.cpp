// ONNX Concat.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_concat(Importer& im, const NodeProto& n) {
  Layer l = im.layer("concat");
  for (int i = 0; i < n.input_size(); ++i) l.inputs.push_back(im.in(i));
  if (l.inputs.empty()) im.fail("has no inputs");
  if (!im.attr("axis") && im.opset >= 4) im.fail("attribute `axis` is required");
  l.axis = im.axis(im.attr_int("axis", 1), im.rank(l.inputs[0]), "axis", im.opset >= 11);
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_Concat{{"Concat", 6, 17, {"axis"}, "any axis"}, build_concat};

}  // namespace umwelt::onnx
