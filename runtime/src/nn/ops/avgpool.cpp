// avgpool: [N, C, spatial...] with 1-3 spatial dims, on the 3-D kernel with
// leading unit spatial dims (`pool` options).
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class AvgPool final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Shape& x = in[0];
    if (x.size() < 3 || x.size() > 5) fail(l.name, "pooling needs [N, C, spatial...] with 1-3 spatial dims");
    return from_5d(ops::pool3d_output_shape(to_5d(x), l.pool), x);
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::avgpool3d(ctx, in[0].reshape(to_5d(in[0].shape())), out.reshape(to_5d(out.shape())), l.pool);
  }
};

}  // namespace

const Op& op_avgpool() {
  static const AvgPool op;
  return op;
}

}  // namespace umwelt::nn::detail
