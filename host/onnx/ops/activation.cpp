// ONNX activations: PRelu, Relu, LeakyRelu.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

// PRelu: slope broadcast to x (opset 7+: unidirectional NumPy broadcasting).
void build_prelu(Importer& im, const NodeProto&) {
  Layer l = im.layer("binary");
  l.binary = ops::BinaryOp::prelu;
  l.inputs = {im.in(0), im.in(1)};
  const Shape xs = im.graph.shape(l.inputs[0]), ss = im.graph.shape(l.inputs[1]);
  // Before opset 7 a 1-D slope of size C is per channel (how old PyTorch exports use it).
  if (im.opset < 7 && ss.size() == 1 && xs.size() > 2 && ss[0] == xs[1] && ss[0] != xs.back()) {
    Shape per_channel(xs.size() - 1, 1);
    per_channel[0] = ss[0];
    l.inputs[1] = im.graph.reshape(l.inputs[1], per_channel);
  }
  if (broadcast_shapes(im.graph.shape(l.inputs[0]), im.graph.shape(l.inputs[1])) != im.graph.shape(l.inputs[0]))
    im.fail("slope " + to_string(im.graph.shape(l.inputs[1])) + " does not broadcast to the input " +
            to_string(im.graph.shape(l.inputs[0])));
  im.define(0, im.graph.add(l));
}

// Relu / LeakyRelu: a unary layer (nn::fuse_activations later moves it into the
// conv or gemm that feeds it when nothing else reads that).
void build_activation(Importer& im, const NodeProto& n) {
  const ValueId x = im.in(0);
  const bool leaky = n.op_type() == "LeakyRelu";
  const float slope = leaky ? im.attr_float("alpha", 0.01f) : 0.f;
  Layer l = im.layer("unary");
  l.inputs = {x};
  l.unary = leaky ? ops::UnaryOp::leaky_relu : ops::UnaryOp::relu;
  l.alpha = leaky ? slope : 1.f;
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_PRelu{
    {"PRelu", 6, 17, {}, "slope broadcasts to the input (NumPy rules; opset 6: a [C] slope is per channel)"},
    build_prelu};
const OpEntry op_Relu{{"Relu", 6, 17, {}, "fused into a preceding Conv/Gemm when it is the only reader"},
                      build_activation};
const OpEntry op_LeakyRelu{
    {"LeakyRelu", 6, 17, {"alpha"}, "fused into a preceding Conv/Gemm when it is the only reader"}, build_activation};

}  // namespace umwelt::onnx
