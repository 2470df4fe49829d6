// ONNX activations: PRelu, Relu, LeakyRelu, Sigmoid, Tanh, HardSigmoid, HardSwish, Clip.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <algorithm>
#include <limits>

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

// Sigmoid, Tanh, HardSigmoid (alpha, beta), HardSwish: one unary layer each.
void build_unary(Importer& im, const NodeProto& n) {
  Layer l = im.layer("unary");
  l.inputs = {im.in(0)};
  const std::string& t = n.op_type();
  l.unary = t == "Sigmoid"       ? ops::UnaryOp::sigmoid
            : t == "Tanh"        ? ops::UnaryOp::tanh
            : t == "HardSigmoid" ? ops::UnaryOp::hard_sigmoid
                                 : ops::UnaryOp::hard_swish;
  if (t == "HardSigmoid") {
    l.alpha = im.attr_float("alpha", 0.2f);
    l.beta = im.attr_float("beta", 0.5f);
  }
  im.define(0, im.graph.add(l));
}

// Clip: bounds from attributes (opset < 11) or optional scalar inputs. Constant
// bounds make one clamp; bounds given at run time a binary max, then a min (as
// ONNX defines it: min(max(x, lo), hi), so lo > hi gives hi).
void build_clip(Importer& im, const NodeProto&) {
  ValueId x = im.in(0);
  const float lowest = -std::numeric_limits<float>::max(), highest = std::numeric_limits<float>::max();
  if (im.opset < 11) {
    float lo = im.attr_float("min", lowest), hi = im.attr_float("max", highest);
    Layer l = im.layer("unary");
    l.unary = ops::UnaryOp::clamp;
    l.inputs = {x};
    l.alpha = std::min(lo, hi);
    l.beta = hi;
    im.define(0, im.graph.add(l));
    return;
  }
  std::array<ValueId, 2> bound{};
  std::array<bool, 2> given{}, constant{};
  std::array<float, 2> value{lowest, highest};
  for (int i = 0; i < 2; ++i) {
    if (!im.has_input(i + 1)) continue;
    given[i] = true;
    bound[i] = im.in(i + 1);
    if (checked_numel(im.graph.shape(bound[i])) != 1)
      im.fail(std::string(i ? "max " : "min ") + to_string(im.graph.shape(bound[i])) + " is not a scalar");
    constant[i] = im.graph.is_constant(bound[i]);
    if (constant[i]) value[i] = im.graph.constant_data(bound[i]).data[0];
  }
  if ((!given[0] || constant[0]) && (!given[1] || constant[1])) {
    Layer l = im.layer("unary");
    l.unary = ops::UnaryOp::clamp;
    l.inputs = {x};
    l.alpha = std::min(value[0], value[1]);
    l.beta = value[1];
    im.define(0, im.graph.add(l));
    return;
  }
  for (int i = 0; i < 2; ++i) {
    if (!given[i]) continue;
    Layer l = im.layer("binary");
    if (i == 0 && given[1]) l.name += "/min";  // two layers of one node
    l.binary = i == 0 ? ops::BinaryOp::max : ops::BinaryOp::min;
    l.inputs = {x, bound[i]};
    x = im.graph.add(l);
  }
  im.define(0, x);
}

}  // namespace

const OpEntry op_Sigmoid{{"Sigmoid", 6, 17, {}, "1 / (1 + exp(-x))"}, build_unary};
const OpEntry op_Tanh{{"Tanh", 6, 17, {}, ""}, build_unary};
const OpEntry op_HardSigmoid{{"HardSigmoid", 6, 17, {"alpha", "beta"}, ""}, build_unary};
const OpEntry op_HardSwish{{"HardSwish", 14, 17, {}, ""}, build_unary};
const OpEntry op_Clip{{"Clip", 6, 17, {"min", "max"},
                       "min/max attributes (opset < 11) or scalar inputs; constant bounds are one clamp"},
                      build_clip};

const OpEntry op_PRelu{
    {"PRelu", 6, 17, {}, "slope broadcasts to the input (NumPy rules; opset 6: a [C] slope is per channel)"},
    build_prelu};
const OpEntry op_Relu{{"Relu", 6, 17, {}, "fused into a preceding Conv/Gemm when it is the only reader"},
                      build_activation};
const OpEntry op_LeakyRelu{
    {"LeakyRelu", 6, 17, {"alpha"}, "fused into a preceding Conv/Gemm when it is the only reader"}, build_activation};

}  // namespace umwelt::onnx
