// reduce: sum, max or mean over `axes` (ONNX ReduceSum / ReduceMax / ReduceMean).
// Attributes: op (0 sum, 1 max, 2 mean), axes (empty: all axes), keepdims (1: the
// reduced axes stay as 1s). The reduced axes of size > 1 must be neighbours once
// size-1 axes are skipped, so the input is one [outer, len, inner] view for
// ops::reduce_axis; a mean then scales by 1 / len.
#include <algorithm>
#include <array>
#include <set>

#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

struct Reduction {
  std::set<std::size_t> axes;
  int op = 0;
  bool keepdims = true;
};

Reduction reduction(const Layer& l, std::size_t rank) {
  Reduction r;
  r.op = static_cast<int>(int_attribute(l, "op", 0, 0, 2));
  r.keepdims = int_attribute(l, "keepdims", 1, 0, 1) != 0;
  for (double a : attribute_list(l, "axes")) {
    if (!(a >= 0 && a < double(rank)) || a != std::floor(a))
      fail(l.name, "axis " + std::to_string(a) + " is outside 0.." + std::to_string(rank) + " - 1");
    if (!r.axes.insert(static_cast<std::size_t>(a)).second) fail(l.name, "axes repeat " + std::to_string(a));
  }
  if (!l.attributes.count("axes") || attribute_list(l, "axes").empty())
    for (std::size_t d = 0; d < rank; ++d) r.axes.insert(d);
  return r;
}

// [outer, len, inner] of `s` reduced over `axes`; fails unless they are one block.
std::array<std::size_t, 3> split(const Layer& l, const Shape& s, const std::set<std::size_t>& axes) {
  std::size_t first = s.size(), last = 0;
  for (std::size_t a : axes)
    if (s[a] != 1) first = std::min(first, a), last = std::max(last, a);
  std::array<std::size_t, 3> v{1, 1, 1};
  if (first == s.size()) {  // nothing of size > 1 is reduced
    for (std::size_t d : s) v[0] *= d;
    return v;
  }
  for (std::size_t d = first; d <= last; ++d)
    if (!axes.count(d) && s[d] != 1)
      fail(l.name, "reduces axes around the kept axis " + std::to_string(d) + " of " + to_string(s) +
                       " (only neighbouring axes are supported)");
  for (std::size_t d = 0; d < s.size(); ++d) v[d < first ? 0 : d <= last ? 1 : 2] *= s[d];
  return v;
}

class Reduce final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Reduction r = reduction(l, in[0].size());
    split(l, in[0], r.axes);
    Shape out;
    for (std::size_t d = 0; d < in[0].size(); ++d)
      if (!r.axes.count(d)) out.push_back(in[0][d]);
      else if (r.keepdims) out.push_back(1);
    return out;
  }
  // Reducing over dim 0 mixes samples; dropping it would move the batch.
  bool separable(const Layer& l, const std::vector<Operand>& in, const Shape&) const override {
    return !reduction(l, in[0].shape->size()).axes.count(0);
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const Reduction r = reduction(l, in[0].rank());
    const auto v = split(l, in[0].shape(), r.axes);
    const Tensor x = in[0].reshape({v[0], v[1], v[2]});
    const Tensor y = out.reshape({v[0], v[2]});
    const auto op = r.op == 1 ? ops::ReduceOp::max : ops::ReduceOp::sum;
    Event e = v[1] == 1 ? ops::copy(ctx, x.reshape({v[0], v[2]}), y) : ops::reduce_axis(ctx, op, x, 1, y);
    if (r.op == 2 && v[1] != 1) e.append(ops::scale_shift(ctx, y, y, 1.f / static_cast<float>(v[1]), 0.f));
    return e;
  }
};

}  // namespace

const Op& op_reduce() {
  static const Reduce op;
  return op;
}

}  // namespace umwelt::nn::detail
