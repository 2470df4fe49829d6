// ONNX Pad (an nn `pad` layer: a fill and strided copies, no kernel of its own).
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_pad(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  const std::string mode = im.attr_string("mode", "constant");
  const int code = mode == "constant" ? 0 : mode == "edge" ? 1 : mode == "reflect" ? 2 : -1;
  if (code < 0) im.fail("attribute `mode` = `" + mode + "` is not supported (constant, edge, reflect)");
  std::vector<std::int64_t> pads;
  float value = 0.f;
  if (im.opset < 11) {
    if (!im.attr("pads")) im.fail("attribute `pads` is required");
    pads = im.attr_ints("pads");
    value = im.attr_float("value", 0.f);
  } else {
    pads = im.int_constant(1);  // fails naming the input when it is not a load-time constant
    if (im.has_input(2)) {
      if (!im.is_load_constant(2)) im.fail("input 2 `constant_value` must be a constant (initializer or Constant)");
      const ValueId v = im.in(2);
      if (checked_numel(im.graph.shape(v)) != 1) im.fail("input `constant_value` is not a scalar");
      value = im.graph.constant_data(v).data[0];
    }
    if (im.has_input(3)) im.fail("input 3 `axes` (opset 18) is not supported");
  }
  if (pads.size() != 2 * im.rank(x))
    im.fail("pads has " + std::to_string(pads.size()) + " values; rank " + std::to_string(im.rank(x)) + " takes " +
            std::to_string(2 * im.rank(x)));
  Layer l = im.layer("pad");
  l.inputs = {x};
  std::vector<double> p(pads.begin(), pads.end());
  l.attributes = {{"pads", p}, {"value", {value}}, {"mode", {double(code)}}};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_Pad{{"Pad", 2, 17, {"mode", "pads", "value"},
                      "modes constant, edge, reflect (edge / reflect: pads >= 0, reflect pads below the axis "
                      "length); negative pads crop; pads a constant (an input from opset 11), constant_value a "
                      "constant scalar"},
                     build_pad};

}  // namespace umwelt::onnx
