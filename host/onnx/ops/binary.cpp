// ONNX Add, Sub, Mul, Div (opset 6 legacy broadcasting), Max and Min (variadic).
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_binary(Importer& im, const NodeProto& n) {
  ValueId a = im.in(0), b = im.in(1);
  if (im.opset < 7) {
    // Legacy broadcasting: with broadcast=1, B aligns with A at `axis` (default: trailing).
    if (im.attr_int("broadcast", 0) != 0) {
      const std::size_t ra = im.rank(a), rb = im.rank(b);
      if (rb > ra) im.fail("input B has a higher rank than A under `broadcast`");
      const auto* ax = im.attr("axis");
      if (ax) {
        const std::size_t at = im.axis(im.attr_int("axis", 0), ra, "axis", true);
        if (at + rb > ra) im.fail("attribute `axis` places B past the end of A");
        Shape s = im.graph.shape(b);
        s.insert(s.end(), ra - at - rb, 1);
        b = im.graph.reshape(b, s);
      }
    } else if (im.graph.shape(a) != im.graph.shape(b)) {
      im.fail("inputs differ in shape and `broadcast` is 0");
    }
  }
  // A MatMul read only by an Add of a constant gets it as its bias (nn::fuse_matmul_bias).
  Layer l = im.layer("binary");
  const std::string& t = n.op_type();
  l.binary = t == "Add"   ? ops::BinaryOp::add
             : t == "Sub" ? ops::BinaryOp::sub
             : t == "Mul" ? ops::BinaryOp::mul
                          : ops::BinaryOp::div;
  l.inputs = {a, b};
  im.define(0, im.graph.add(l));
}

// Max / Min of 1..n inputs, folded left to right (NumPy broadcasting from opset
// 8; before, the inputs share one shape). NaN in any input gives NaN.
void build_extremum(Importer& im, const NodeProto& n) {
  ValueId acc = im.in(0);
  const int count = n.input_size();
  for (int i = 1; i < count; ++i) {
    const ValueId b = im.in(i);
    if (im.opset < 8 && im.graph.shape(b) != im.graph.shape(acc))
      im.fail("inputs differ in shape (broadcasting needs opset 8)");
    Layer l = im.layer("binary");
    if (i + 1 < count) l.name.append(1, '/').append(std::to_string(i));  // one layer per extra input
    l.binary = n.op_type() == "Max" ? ops::BinaryOp::max : ops::BinaryOp::min;
    l.inputs = {acc, b};
    acc = im.graph.add(l);
  }
  im.define(0, acc);  // one input: the input itself, as Identity
}

}  // namespace

const OpEntry op_Add{{"Add", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};
const OpEntry op_Mul{{"Mul", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};
const OpEntry op_Sub{{"Sub", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};
const OpEntry op_Div{{"Div", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};
const OpEntry op_Max{{"Max", 6, 17, {}, "1 or more inputs; NumPy broadcasting from opset 8; NaN propagates"},
                     build_extremum};
const OpEntry op_Min{{"Min", 6, 17, {}, "1 or more inputs; NumPy broadcasting from opset 8; NaN propagates"},
                     build_extremum};

}  // namespace umwelt::onnx
