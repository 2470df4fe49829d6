// maxpool and avgpool: [N, C, spatial...] with 1-3 spatial dims, on the 3-D
// kernels with leading unit spatial dims (`pool` options). One class: the two
// differ only in the kernel they call.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Pool final : public Op {
 public:
  explicit Pool(bool max) : max_(max) {}
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Shape& x = in[0];
    if (x.size() < 3 || x.size() > 5) fail(l.name, "pooling needs [N, C, spatial...] with 1-3 spatial dims");
    return from_5d(ops::pool3d_output_shape(to_5d(x), l.pool), x);
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const Tensor x = in[0].reshape(to_5d(in[0].shape())), y = out.reshape(to_5d(out.shape()));
    return max_ ? ops::maxpool3d(ctx, x, y, l.pool) : ops::avgpool3d(ctx, x, y, l.pool);
  }

 private:
  bool max_;
};

}  // namespace

const Op& op_maxpool() {
  static const Pool op(true);
  return op;
}

const Op& op_avgpool() {
  static const Pool op(false);
  return op;
}

}  // namespace umwelt::nn::detail
