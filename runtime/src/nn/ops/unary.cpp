// unary: out = op(x) (ops::unary with the layer's alpha / beta).
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Unary final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    return in[0];
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::unary(ctx, l.unary, in[0], out, l.alpha, l.beta);
  }
};

}  // namespace

const Op& op_unary() {
  static const Unary op;
  return op;
}

}  // namespace umwelt::nn::detail
