// ONNX ArgMax: the reduce family's argmax along one axis (u32 indices; INT64 in
// the model). Its support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_argmax(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  // The kernel keeps the first maximum; the last one is not implemented.
  if (im.attr_int("select_last_index", 0) != 0) im.fail("attribute `select_last_index` = 1 is not supported");
  Layer l = im.layer("argmax");
  l.inputs = {x};
  l.axis = im.axis(im.attr_int("axis", 0), im.rank(x), "axis", im.opset >= 11);
  l.attributes["keepdims"] = {double(im.attr_int("keepdims", 1) != 0)};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_ArgMax{{"ArgMax",
                         1,
                         17,
                         {"axis", "keepdims", "select_last_index"},
                         "INT64 output as u32; the first maximum (select_last_index 0); NaN counts as the maximum"},
                        build_argmax};

}  // namespace umwelt::onnx
