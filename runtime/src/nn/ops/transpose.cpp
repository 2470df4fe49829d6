// transpose: output dim i is input dim perm[i]; a strided read of the permuted view.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Transpose final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Shape& x = in[0];
    std::vector<bool> seen(x.size(), false);
    if (l.perm.size() != x.size()) fail(l.name, "perm must have one entry per input dim");
    Shape out;
    for (std::size_t d : l.perm) {
      if (d >= x.size() || seen[d]) fail(l.name, "perm is not a permutation of the input dims");
      seen[d] = true;
      out.push_back(x[d]);
    }
    return out;
  }
  // Moving the batch dim away from dim 0 mixes samples in memory.
  bool separable(const Layer& l, const std::vector<Operand>&, const Shape&) const override { return l.perm[0] == 0; }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    return ops::copy(ctx, in[0].permute(l.perm), out);
  }
};

}  // namespace

const Op& op_transpose() {
  static const Transpose op;
  return op;
}

}  // namespace umwelt::nn::detail
