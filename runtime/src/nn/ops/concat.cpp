// concat: inputs of one rank joined along `axis` (device copies into slices of out).
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Concat final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1 << 20);
    Shape out = in[0];
    if (l.axis >= out.size()) fail(l.name, "concat axis " + std::to_string(l.axis) + " out of range");
    for (std::size_t i = 1; i < in.size(); ++i) {
      Shape s = in[i];
      if (s.size() != out.size()) fail(l.name, "concat inputs differ in rank");
      const std::size_t along = s[l.axis];
      s[l.axis] = out[l.axis];
      if (s != out) fail(l.name, "concat input " + to_string(in[i]) + " does not match " + to_string(in[0]));
      out[l.axis] += along;
    }
    return out;
  }
  // A fixed block cannot grow with the batch, and joining along dim 0 mixes samples.
  bool separable(const Layer& l, const std::vector<Operand>& in, const Shape&) const override {
    for (const Operand& o : in)
      if (!o.batched) return false;
    return l.axis != 0;
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    Event e;
    std::size_t at = 0;
    for (const Tensor& x : in) {
      const std::size_t len = x.shape()[l.axis];
      e.append(ops::copy(ctx, x, out.slice(l.axis, at, at + len)));
      at += len;
    }
    return e;
  }
};

}  // namespace

const Op& op_concat() {
  static const Concat op;
  return op;
}

}  // namespace umwelt::nn::detail
