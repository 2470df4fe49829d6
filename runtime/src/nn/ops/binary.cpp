// binary: out = a op b with NumPy broadcasting.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Binary final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 2, 2);
    return broadcast_shapes(in[0], in[1]);
  }
  // A per-sample operand must broadcast along dim 0 (or not reach it).
  bool separable(const Layer&, const std::vector<Operand>& in, const Shape& out) const override {
    return !reaches_dim0(in[0], out) && !reaches_dim0(in[1], out);
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::binary(ctx, l.binary, in[0], in[1], out);
  }
};

}  // namespace

const Op& op_binary() {
  static const Binary op;
  return op;
}

}  // namespace umwelt::nn::detail
