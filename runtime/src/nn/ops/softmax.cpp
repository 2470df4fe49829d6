// softmax: over `axis` (log_softmax with `log`).
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Softmax final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    if (l.axis >= in[0].size()) fail(l.name, "softmax axis " + std::to_string(l.axis) + " out of range");
    return in[0];
  }
  // Normalising along dim 0 mixes samples.
  bool separable(const Layer& l, const std::vector<Operand>&, const Shape&) const override { return l.axis != 0; }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::softmax(ctx, in[0], out, l.axis, l.log);
  }
};

}  // namespace

const Op& op_softmax() {
  static const Softmax op;
  return op;
}

}  // namespace umwelt::nn::detail
