// ONNX BatchNormalization (inference).
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <cmath>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_batchnorm(Importer& im, const NodeProto&) {
  im.no_extra_outputs(1);
  if (im.attr_int("is_test", 1) == 0 && im.opset < 7) im.fail("attribute `is_test` = 0 (training) is not supported");
  if (im.attr_int("spatial", 1) != 1) im.fail("attribute `spatial` = 0 is not supported");
  if (im.attr_int("training_mode", 0) != 0) im.fail("attribute `training_mode` = 1 is not supported");
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  if (xs.size() < 2) im.fail("input must be [N, C, ...]");
  const std::size_t c = xs[1];
  const char* names[] = {"scale", "B", "mean", "var"};
  bool all_constant = true;
  for (int i = 1; i <= 4; ++i) {
    const ValueId v = im.in(i);
    all_constant = all_constant && im.graph.is_constant(v);
    if (im.graph.shape(v) != Shape{c})
      im.fail(std::string("input `") + names[i - 1] + "` " + to_string(im.graph.shape(v)) + " must be [" +
              std::to_string(c) + "]");
  }
  const float eps = im.attr_float("epsilon", 1e-5f);
  Shape cs(xs.size() - 1, 1);  // [C, 1, ...]: a per-channel operand broadcast over N and space
  cs[0] = c;
  if (!all_constant) {
    // Statistics known only at run time: y = (x - mean) * (scale / sqrt(var + eps)) + B.
    auto unary = [&](ops::UnaryOp op, ValueId v, float alpha, float beta) {
      Layer l = im.layer("unary");
      l.unary = op;
      l.alpha = alpha;
      l.beta = beta;
      l.inputs = {v};
      return im.graph.add(l);
    };
    auto binary = [&](ops::BinaryOp op, ValueId a, ValueId b) {
      Layer l = im.layer("binary");
      l.binary = op;
      l.inputs = {a, b};
      return im.graph.add(l);
    };
    const ValueId inv_std = unary(ops::UnaryOp::rsqrt, unary(ops::UnaryOp::scale_shift, im.in(4), 1.f, eps), 1.f, 0.f);
    const ValueId gain = im.graph.reshape(binary(ops::BinaryOp::mul, im.in(1), inv_std), cs);
    const ValueId centred = binary(ops::BinaryOp::sub, x, im.graph.reshape(im.in(3), cs));
    im.define(0, binary(ops::BinaryOp::add, binary(ops::BinaryOp::mul, centred, gain), im.graph.reshape(im.in(2), cs)));
    return;
  }
  std::vector<std::vector<float>> p;  // copies: adding constants may move the graph's storage
  for (int i = 1; i <= 4; ++i) p.push_back(im.graph.constant_data(im.in(i)).data);
  // y = x * scale + shift, per channel.
  std::vector<float> scale(c), shift(c);
  for (std::size_t k = 0; k < c; ++k) {
    scale[k] = p[0][k] / std::sqrt(p[3][k] + eps);
    shift[k] = p[1][k] - p[2][k] * scale[k];
  }
  // One batch_norm layer; nn::fold_batch_norm later folds it into a conv before it
  // (its only reader): w' = w * scale[k], b' = b * scale[k] + shift[k].
  const std::string name = im.layer("batch_norm").name;
  Layer l = im.layer("batch_norm");
  l.inputs = {x, im.graph.constant(name + ".scale", {cs, scale}), im.graph.constant(name + ".shift", {cs, shift})};
  im.define(0, im.graph.add(l));
}

}  // namespace

const OpEntry op_BatchNormalization{
    {"BatchNormalization",
     6,
     17,
     {"epsilon", "momentum", "is_test", "spatial", "training_mode"},
     "constant statistics: folded into a preceding Conv, else a per-channel scale and shift; run-time "
     "statistics: (x - mean) * scale / sqrt(var + eps) + B as element-wise layers; spatial 1"},
    build_batchnorm};

}  // namespace umwelt::onnx
