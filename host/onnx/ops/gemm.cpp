// ONNX Gemm and MatMul.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_gemm(Importer& im, const NodeProto&) {
  Layer l = im.layer("gemm");
  l.inputs = {im.in(0), im.in(1)};
  if (im.rank(l.inputs[0]) != 2 || im.rank(l.inputs[1]) != 2) im.fail("inputs A and B must be 2-D");
  l.alpha = im.attr_float("alpha", 1.f);
  l.beta = im.attr_float("beta", 1.f);
  l.trans_a = im.attr_int("transA", 0) != 0;
  l.trans_b = im.attr_int("transB", 0) != 0;
  if (im.has_input(2)) {
    const ValueId c = im.in(2);
    const Shape out = {im.graph.shape(l.inputs[0])[l.trans_a ? 1 : 0], im.graph.shape(l.inputs[1])[l.trans_b ? 0 : 1]};
    // Opset 6: without `broadcast`, C must have the output's shape.
    if (im.opset < 7 && im.attr_int("broadcast", 0) == 0 && im.graph.shape(c) != out)
      im.fail("input C " + to_string(im.graph.shape(c)) + " must be " + to_string(out) + " when `broadcast` is 0");
    l.inputs.push_back(c);
  } else if (im.opset < 11) {
    im.fail("input C is required before opset 11");
  }
  im.define(0, im.graph.add(l));
}

void build_matmul(Importer& im, const NodeProto&) {
  Layer l = im.layer("gemm");
  l.inputs = {im.in(0), im.in(1)};
  if (im.rank(l.inputs[0]) < 2 || im.rank(l.inputs[1]) < 2)
    im.fail("1-D operands are not supported (A and B must be at least 2-D)");
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_Gemm{{"Gemm",
                       6,
                       17,
                       {"alpha", "beta", "transA", "transB", "broadcast"},
                       "A, B 2-D; C broadcasts to the output (opset 6: `broadcast`)"},
                      build_gemm};
const OpEntry op_MatMul{{"MatMul",
                         1,
                         17,
                         {},
                         "A [..., M, K] @ B [K, N], or batched with equal leading dims (or a 2-D A); a following Add "
                         "of a constant becomes its bias"},
                        build_matmul};

}  // namespace umwelt::onnx
