// resize: [N, C, spatial...] with 1-3 spatial dims resized on the 3-D kernel
// (leading unit spatial dims, scale 1). Options in `resize` (ops::ResizeOptions,
// scales aligned to the last spatial dims); an axis whose scale is 0 takes its
// output length from attributes["sizes"] (one length per spatial dim).
#include <cmath>

#include "../op.hpp"
#include "umwelt/resize.hpp"

namespace umwelt::nn::detail {
namespace {

class Resize final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    const Shape& x = in[0];
    if (x.size() < 3 || x.size() > 5) fail(l.name, "resize needs [N, C, spatial...] with 1-3 spatial dims");
    const std::size_t dims = x.size() - 2, lead = 3 - dims;
    const auto sizes = l.attributes.find("sizes");
    if (sizes != l.attributes.end() && sizes->second.size() != dims)
      fail(l.name, "attribute `sizes` has " + std::to_string(sizes->second.size()) + " values for " +
                       std::to_string(dims) + " spatial dims");
    Shape out = x;
    for (std::size_t i = 0; i < dims; ++i) {
      const double s = l.resize.scales[lead + i];
      if (!(std::isfinite(s) && s >= 0)) fail(l.name, "scale " + std::to_string(s) + " must be finite and > 0");
      double n = std::floor(double(x[2 + i]) * s);
      if (s == 0) {
        if (sizes == l.attributes.end()) fail(l.name, "a scale of 0 needs attribute `sizes`");
        n = sizes->second[i];
        if (n != std::floor(n)) fail(l.name, "attribute `sizes` value " + std::to_string(n) + " is not an integer");
      }
      if (n < 1 || n > double(1u << 24))
        fail(l.name, "output length " + std::to_string(n) + " of spatial dim " + std::to_string(i) +
                         " is outside 1..2^24");
      out[2 + i] = static_cast<std::size_t>(n);
    }
    return out;
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    ops::ResizeOptions o = l.resize;
    const std::size_t lead = 5 - in[0].shape().size();
    for (std::size_t a = 0; a < lead; ++a) o.scales[a] = 1;  // padded unit axes
    return ops::resize(ctx, in[0].reshape(to_5d(in[0].shape())), out.reshape(to_5d(out.shape())), o);
  }
};

}  // namespace

const Op& op_resize() {
  static const Resize op;
  return op;
}

}  // namespace umwelt::nn::detail
