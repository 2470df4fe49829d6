// batch_norm: inference batch normalisation with its statistics already folded
// into a per-channel scale and shift: out = x * scale + shift (NumPy broadcasting,
// out keeps x's shape). A layer of its own, rather than a mul and an add, so that
// fold_batch_norm (passes.cpp) can fold it into the conv before it.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class BatchNorm final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 3, 3);
    for (std::size_t i = 1; i < 3; ++i)
      if (broadcast_shapes(in[0], in[i]) != in[0])
        fail(l.name, std::string(i == 1 ? "scale " : "shift ") + to_string(in[i]) + " does not broadcast to x " +
                         to_string(in[0]));
    return in[0];
  }
  bool separable(const Layer&, const std::vector<Operand>& in, const Shape& out) const override {
    return !reaches_dim0(in[0], out) && !reaches_dim0(in[1], out) && !reaches_dim0(in[2], out);
  }
  // Two element-wise kernels, the add in place: each element is read and written by
  // the same work item, and the result is rounded as a separate mul and add would be.
  Event encode(Context& ctx, const Layer&, const std::vector<Tensor>& in, const Tensor& out) const override {
    Event e = ops::binary(ctx, ops::BinaryOp::mul, in[0], in[1], out);
    e.append(ops::binary(ctx, ops::BinaryOp::add, out, in[2], out));
    return e;
  }
};

}  // namespace

const Op& op_batch_norm() {
  static const BatchNorm op;
  return op;
}

}  // namespace umwelt::nn::detail
