// pad: out = x with `pads` elements added before and after each axis.
// Attributes: pads (2 * rank values, ONNX's layout: the begins of axes 0..r-1,
// then their ends; a negative value crops), value (constant mode, default 0),
// mode (0 constant, 1 edge, 2 reflect; edge and reflect take pads >= 0).
// No kernel of its own: a fill, then a strided copy of x into the interior view;
// edge copies the border slice broadcast over each pad, reflect one slice per
// padded index (the pads of axis k span the already padded axes < k).
#include <algorithm>
#include <limits>

#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

struct Pads {
  std::vector<std::int64_t> begin, end;
  int mode = 0;
  float value = 0.f;
};

Pads pads(const Layer& l, const Shape& in) {
  const auto v = attribute_list(l, "pads");
  const std::size_t r = in.size();
  if (v.size() != 2 * r)
    fail(l.name, "attribute `pads` has " + std::to_string(v.size()) + " values; rank " + std::to_string(r) +
                     " takes " + std::to_string(2 * r));
  Pads p;
  p.mode = static_cast<int>(int_attribute(l, "mode", 0, 0, 2));
  p.value = static_cast<float>(attribute(l, "value", 0.0));
  for (std::size_t i = 0; i < 2 * r; ++i) {
    if (v[i] != std::floor(v[i]) || std::fabs(v[i]) > 1e9) fail(l.name, "pads must be integers");
    (i < r ? p.begin : p.end).push_back(static_cast<std::int64_t>(v[i]));
  }
  for (std::size_t d = 0; d < r; ++d) {
    const std::int64_t n = static_cast<std::int64_t>(in[d]);
    if (n + p.begin[d] + p.end[d] < 0)
      fail(l.name, "pads of axis " + std::to_string(d) + " crop more than its " + std::to_string(n) + " elements");
    if (p.mode == 0) continue;
    const char* mode = p.mode == 1 ? "edge" : "reflect";
    if (p.begin[d] < 0 || p.end[d] < 0) fail(l.name, std::string(mode) + " mode takes pads >= 0");
    // reflect mirrors about the border element, so it reaches n - 1 elements.
    const std::int64_t reach = p.mode == 1 ? (n > 0 ? std::numeric_limits<std::int64_t>::max() : 0) : n - 1;
    if ((p.begin[d] > reach || p.end[d] > reach) && (p.begin[d] > 0 || p.end[d] > 0))
      fail(l.name, std::string(mode) + " pads of axis " + std::to_string(d) + " exceed what its " +
                       std::to_string(n) + " elements reach (" + std::to_string(reach) + ")");
  }
  return p;
}

class Pad final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Pads p = pads(l, in[0]);
    Shape out = in[0];
    for (std::size_t d = 0; d < out.size(); ++d)
      out[d] = static_cast<std::size_t>(std::int64_t(out[d]) + p.begin[d] + p.end[d]);
    return out;
  }
  // Padding the batch axis changes the number of samples.
  bool separable(const Layer& l, const std::vector<Operand>& in, const Shape&) const override {
    const Pads p = pads(l, *in[0].shape);
    return p.begin.empty() || (p.begin[0] == 0 && p.end[0] == 0);
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const Tensor& x = in[0];
    const Pads p = pads(l, x.shape());
    const std::size_t r = x.rank();
    // The interior: x without its cropped ends, and where it lands in out ([lo, hi) per axis).
    Tensor src = x;
    std::vector<std::size_t> lo(r), hi(r);
    bool grows = false;
    for (std::size_t d = 0; d < r; ++d) {
      const std::size_t n = x.shape()[d];
      const auto cut_b = static_cast<std::size_t>(std::max<std::int64_t>(0, -p.begin[d]));
      const auto cut_e = static_cast<std::size_t>(std::max<std::int64_t>(0, -p.end[d]));
      src = src.slice(d, cut_b, n - cut_e);
      lo[d] = static_cast<std::size_t>(std::max<std::int64_t>(0, p.begin[d]));
      hi[d] = lo[d] + src.shape()[d];
      grows = grows || p.begin[d] > 0 || p.end[d] > 0;
    }
    auto box = [&](std::size_t d, std::size_t from, std::size_t to) {  // lo/hi, with [from, to) on axis d
      Tensor v = out;
      for (std::size_t k = 0; k < r; ++k) v = k == d ? v.slice(k, from, to) : v.slice(k, lo[k], hi[k]);
      return v;
    };
    Event e;
    if (grows && p.mode == 0) e.append(ops::fill(ctx, out, p.value));
    if (src.numel() > 0) e.append(ops::copy(ctx, src, box(0, lo[0], hi[0])));
    if (p.mode == 0 || !grows) return e;
    // Edge / reflect, axis by axis: the pads of axis d span the padded range of
    // the axes before it and the interior of the axes after it.
    for (std::size_t d = 0; d < r; ++d) {
      const std::size_t b = lo[d], n = hi[d] - lo[d], en = out.shape()[d] - hi[d];
      auto put = [&](std::size_t to_begin, std::size_t to_end, std::size_t from) {
        if (to_end > to_begin)
          e.append(ops::unary(ctx, ops::UnaryOp::identity, box(d, from, from + 1), box(d, to_begin, to_end)));
      };
      if (p.mode == 1) {  // the border element, broadcast over the pad
        put(0, b, b);
        put(b + n, b + n + en, b + n - 1);
      } else {  // mirrored about the border element
        for (std::size_t j = 1; j <= b; ++j) put(b - j, b - j + 1, b + j);
        for (std::size_t j = 1; j <= en; ++j) put(b + n - 1 + j, b + n + j, b + n - 1 - j);
      }
      lo[d] = 0;
      hi[d] = out.shape()[d];
    }
    return e;
  }
};

}  // namespace

const Op& op_pad() {
  static const Pad op;
  return op;
}

}  // namespace umwelt::nn::detail
