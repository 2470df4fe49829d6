// conv_transpose: x [N, C, spatial...] (1-3 spatial dims), w [C, K / groups,
// kernel...] of the same rank[, b [K]]; runs on the 3-D kernel with leading unit
// spatial dims, the activation fused.
#include "../op.hpp"
#include "umwelt/conv_transpose.hpp"

namespace umwelt::nn::detail {
namespace {

class ConvTranspose final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 2, 3);
    const Shape &x = in[0], &w = in[1];
    if (x.size() < 3 || x.size() > 5 || w.size() != x.size())
      fail(l.name, "conv_transpose needs input [N, C, spatial...] with 1-3 spatial dims and a weight of the same "
                   "rank, got " + to_string(x) + " and " + to_string(w));
    const Shape out = from_5d(ops::conv_transpose_output_shape(to_5d(x), to_5d(w), l.conv_transpose), x);
    if (in.size() == 3 && in[2] != Shape{out[1]})
      fail(l.name, "bias " + to_string(in[2]) + " must be [" + std::to_string(out[1]) + "]");
    return out;
  }

  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    ops::ConvTransposeOptions o = l.conv_transpose;
    o.activation = l.activation;
    o.slope = l.slope;
    const Tensor &x = in[0], &w = in[1];
    return ops::conv_transpose(ctx, x.reshape(to_5d(x.shape())), w.reshape(to_5d(w.shape())),
                               in.size() > 2 ? in[2] : Tensor{}, out.reshape(to_5d(out.shape())), o);
  }
};

}  // namespace

const Op& op_conv_transpose() {
  static const ConvTranspose op;
  return op;
}

}  // namespace umwelt::nn::detail
