// conv: x [N, C, spatial...] (1-3 spatial dims), w of the same rank[, b [K]]; runs
// on the 3-D kernel with leading unit spatial dims, the activation fused.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Conv final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 2, 3);
    const Shape &x = in[0], &w = in[1];
    if (x.size() < 3 || x.size() > 5 || w.size() != x.size())
      fail(l.name, "conv needs input [N, C, spatial...] with 1-3 spatial dims and a weight of the same rank, got " +
                       to_string(x) + " and " + to_string(w));
    if (in.size() == 3 && in[2] != Shape{w[0]})
      fail(l.name, "bias " + to_string(in[2]) + " must be [" + std::to_string(w[0]) + "]");
    return from_5d(ops::conv3d_output_shape(to_5d(x), to_5d(w), l.conv), x);
  }

  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    ops::Conv3dOptions o = l.conv;
    o.activation = l.activation;
    o.slope = l.slope;
    const Tensor &x = in[0], &w = in[1];
    return ops::conv3d(ctx, x.reshape(to_5d(x.shape())), w.reshape(to_5d(w.shape())), in.size() > 2 ? in[2] : Tensor{},
                       out.reshape(to_5d(out.shape())), o);
  }
};

}  // namespace

const Op& op_conv() {
  static const Conv op;
  return op;
}

}  // namespace umwelt::nn::detail
