// ONNX Add and Mul, with opset 6 legacy broadcasting.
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
  l.binary = n.op_type() == "Add" ? ops::BinaryOp::add : ops::BinaryOp::mul;
  l.inputs = {a, b};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_Add{{"Add", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};
const OpEntry op_Mul{{"Mul", 6, 17, {"broadcast", "axis"}, "NumPy broadcasting; opset 6 legacy `broadcast`/`axis`"},
                     build_binary};

}  // namespace umwelt::onnx
