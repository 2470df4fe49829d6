// lrn: local response normalisation across channels (ops::lrn). Attributes:
// size (required), alpha (1e-4), beta (0.75), bias (1), before (the channels of
// the window before c; default ONNX's floor((size - 1) / 2)).
#include "umwelt/lrn.hpp"

#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

ops::LrnOptions options(const Layer& l) {
  ops::LrnOptions o;
  if (!l.attributes.count("size")) fail(l.name, "needs attribute `size`");
  o.size = static_cast<std::uint32_t>(int_attribute(l, "size", 1, 1, 65535));
  o.alpha = static_cast<float>(attribute(l, "alpha", 1e-4));
  o.beta = static_cast<float>(attribute(l, "beta", 0.75));
  o.bias = static_cast<float>(attribute(l, "bias", 1.0));
  if (l.attributes.count("before"))
    o.before = static_cast<std::uint32_t>(int_attribute(l, "before", 0, 0, std::int64_t(o.size) - 1));
  if (!(o.alpha >= 0.f) || std::isinf(o.alpha)) fail(l.name, "alpha must be finite and >= 0");
  if (!(o.bias > 0.f) || std::isinf(o.bias)) fail(l.name, "bias must be finite and > 0");
  if (!std::isfinite(o.beta)) fail(l.name, "beta must be finite");
  return o;
}

class Lrn final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    if (in[0].size() < 2) fail(l.name, "input " + to_string(in[0]) + " is not [N, C, ...]");
    options(l);
    return in[0];
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::lrn(ctx, in[0], out, options(l));
  }
};

}  // namespace

const Op& op_lrn() {
  static const Lrn op;
  return op;
}

}  // namespace umwelt::nn::detail
