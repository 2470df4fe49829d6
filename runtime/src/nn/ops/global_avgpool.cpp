// global_avgpool: [N, C, spatial...] -> [N, C, 1...], the mean over space.
#include <algorithm>

#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class GlobalAvgPool final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    Shape out = in[0];
    if (out.size() < 3) fail(l.name, "global pooling needs [N, C, spatial...]");
    std::fill(out.begin() + 2, out.end(), 1);
    return out;
  }
  Event encode(Context& ctx, const Layer&, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::global_avgpool(ctx, in[0], out);
  }
};

}  // namespace

const Op& op_global_avgpool() {
  static const GlobalAvgPool op;
  return op;
}

}  // namespace umwelt::nn::detail
