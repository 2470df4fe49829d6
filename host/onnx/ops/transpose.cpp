// ONNX Transpose.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include <algorithm>

#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

// Transpose: folded on the host for a constant (e.g. a weight), else a strided copy.
void build_transpose(Importer& im, const NodeProto&) {
  const ValueId x = im.in(0);
  const Shape xs = im.graph.shape(x);
  Layer l = im.layer("transpose");
  l.inputs = {x};
  const auto perm = im.attr_ints("perm");
  for (std::size_t i = 0; i < xs.size(); ++i) l.perm.push_back(xs.size() - 1 - i);  // default: reverse
  if (im.attr("perm")) {
    if (perm.size() != xs.size()) im.fail("attribute `perm` must have " + std::to_string(xs.size()) + " values");
    for (std::size_t i = 0; i < perm.size(); ++i) {
      if (perm[i] < 0 || perm[i] >= std::int64_t(xs.size())) im.fail("attribute `perm` value out of range");
      l.perm[i] = static_cast<std::size_t>(perm[i]);
    }
    std::vector<std::size_t> sorted = l.perm;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < sorted.size(); ++i)
      if (sorted[i] != i) im.fail("attribute `perm` is not a permutation");
  }
  if (!im.graph.is_constant(x)) {
    im.define(0, im.graph.add(l));
    return;
  }
  Shape out;
  for (std::size_t d : l.perm) out.push_back(xs[d]);
  const std::vector<float> src = im.graph.constant_data(x).data;
  std::vector<float> dst(src.size());
  // Walk the output in order; strides of the input dims gathered through perm.
  std::vector<std::size_t> in_stride(xs.size(), 1), idx(out.size(), 0);
  for (std::size_t d = xs.size(); d-- > 1;) in_stride[d - 1] = in_stride[d] * xs[d];
  for (std::size_t i = 0; i < dst.size(); ++i) {
    std::size_t at = 0;
    for (std::size_t d = 0; d < out.size(); ++d) at += idx[d] * in_stride[l.perm[d]];
    dst[i] = src[at];
    for (std::size_t d = out.size(); d-- > 0;)
      if (++idx[d] < out[d])
        break;
      else
        idx[d] = 0;
  }
  im.define(0, im.graph.constant(l.name + ".transposed", {out, std::move(dst)}));
}

}  // namespace

const OpEntry op_Transpose{{"Transpose", 1, 17, {"perm"}, "folded at load for a constant, else a strided copy"},
                           build_transpose};

}  // namespace umwelt::onnx
