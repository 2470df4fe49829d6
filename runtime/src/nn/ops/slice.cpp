// slice: the box [begin, end) of every axis, with unit steps (an FCN's crop, a
// Slice of data in ONNX); a strided read of the sliced view. Attributes `begin`
// and `end`, one entry per input dim (0 and the dim's size where nothing is cut).
// Dim 0 (the batch) is never cut, so the layer takes any batch.
#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

std::vector<std::size_t> bounds(const Layer& l, const char* key, std::size_t rank) {
  const auto it = l.attributes.find(key);
  if (it == l.attributes.end() || it->second.size() != rank)
    fail(l.name, std::string("slice needs `") + key + "` with one entry per input dim (" + std::to_string(rank) + ")");
  std::vector<std::size_t> v;
  for (double d : it->second) {
    if (!(d >= 0) || d != static_cast<double>(static_cast<std::size_t>(d)))
      fail(l.name, std::string("slice `") + key + "` entries must be whole numbers >= 0");
    v.push_back(static_cast<std::size_t>(d));
  }
  return v;
}

class Slice final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Shape& x = in[0];
    const auto b = bounds(l, "begin", x.size()), e = bounds(l, "end", x.size());
    if (x.empty() || b[0] != 0 || e[0] != x[0]) fail(l.name, "slice cannot cut dim 0 (the batch)");
    Shape out;
    for (std::size_t d = 0; d < x.size(); ++d) {
      if (b[d] >= e[d] || e[d] > x[d])
        fail(l.name, "slice [" + std::to_string(b[d]) + ", " + std::to_string(e[d]) + ") of dim " + std::to_string(d) +
                         " (size " + std::to_string(x[d]) + ") is empty or out of range");
      out.push_back(e[d] - b[d]);
    }
    return out;
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const auto b = bounds(l, "begin", in[0].shape().size()), e = bounds(l, "end", in[0].shape().size());
    Tensor v = in[0];
    for (std::size_t d = 1; d < b.size(); ++d) v = v.slice(d, b[d], e[d]);
    return ops::copy(ctx, v, out);
  }
};

}  // namespace

const Op& op_slice() {
  static const Slice op;
  return op;
}

}  // namespace umwelt::nn::detail
