// maxpool_indices, max_unpool and argmax: the ops whose values are u32 indices.
// maxpool_indices: x [N, C, spatial...] (1-3 spatial dims) -> the u32 flat input
//   index of each window's maximum (`pool` options; attribute `column_major` 1
//   numbers each plane d fastest, ONNX storage_order 1).
// max_unpool: x f32 and indices u32 of one shape -> f32 zeros with x put back
//   at the indices, which count in the default unpooled shape (`pool` kernel,
//   stride, padding); attribute `output_shape` (the full shape) pads or crops
//   that at the end of each axis (ONNX MaxUnpool).
// argmax: x f32 -> u32 index along `axis` of the first maximum (NaN counts as
//   the maximum); attribute `keepdims` (default 1) keeps the axis as size 1.
// Pooling indices count over the whole tensor, batch included, so a network
// with these pooling ops runs at its declared batch only (not split).
#include <cmath>

#include "../op.hpp"
#include "umwelt/unpool.hpp"

namespace umwelt::nn::detail {
namespace {

double attribute(const Layer& l, const std::string& name, double def) {
  const auto it = l.attributes.find(name);
  if (it == l.attributes.end()) return def;
  if (it->second.size() != 1) fail(l.name, "attribute `" + name + "` must hold one value");
  return it->second[0];
}

void need_pool_input(const Layer& l, const Shape& x) {
  if (x.size() < 3 || x.size() > 5) fail(l.name, "pooling needs [N, C, spatial...] with 1-3 spatial dims");
}

class MaxPoolIndices final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    need_pool_input(l, in[0]);
    return from_5d(ops::pool3d_output_shape(to_5d(in[0]), l.pool), in[0]);
  }
  bool separable(const Layer&, const std::vector<Operand>&, const Shape&) const override { return false; }
  DType dtype(const Layer& l, const std::vector<DType>& in) const override {
    need_dtype(l, in, 0, DType::f32);
    return DType::u32;
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const auto order = attribute(l, "column_major", 0) != 0 ? ops::IndexOrder::column_major : ops::IndexOrder::row_major;
    return ops::maxpool3d_indices(ctx, in[0].reshape(to_5d(in[0].shape())), Tensor(), out.reshape(to_5d(out.shape())),
                                  l.pool, order);
  }
};

class MaxUnpool final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 2, 2);
    need_pool_input(l, in[0]);
    if (in[1] != in[0]) fail(l.name, "indices " + to_string(in[1]) + " must have the shape of x " + to_string(in[0]));
    const auto it = l.attributes.find("output_shape");
    if (it == l.attributes.end()) return from_5d(ops::max_unpool3d_output_shape(to_5d(in[0]), l.pool), in[0]);
    Shape s;
    for (double d : it->second) {
      if (!(d >= 1 && d <= 4294967295.0) || d != std::floor(d))
        fail(l.name, "attribute `output_shape` holds " + std::to_string(d) + ", not a dimension >= 1");
      s.push_back(static_cast<std::size_t>(d));
    }
    if (s.size() != in[0].size() || s[0] != in[0][0] || s[1] != in[0][1])
      fail(l.name, "output_shape " + to_string(s) + " must have x's rank and dims [N, C] of " + to_string(in[0]));
    return s;
  }
  bool separable(const Layer&, const std::vector<Operand>&, const Shape&) const override { return false; }
  DType dtype(const Layer& l, const std::vector<DType>& in) const override {
    need_dtype(l, in, 0, DType::f32);
    need_dtype(l, in, 1, DType::u32);
    return DType::f32;
  }
  // With an output_shape the indices still count in the default unpooled shape
  // (ONNX): that grid sits at the output's origin, zero-padded at the ends.
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    const Shape& x = in[0].shape();
    return ops::max_unpool3d(ctx, in[0], in[1], out, from_5d(ops::max_unpool3d_output_shape(to_5d(x), l.pool), x));
  }
};

class ArgMax final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 1, 1);
    if (l.axis >= in[0].size()) fail(l.name, "argmax axis " + std::to_string(l.axis) + " out of range");
    Shape s = in[0];
    if (attribute(l, "keepdims", 1) != 0) s[l.axis] = 1;
    else s.erase(s.begin() + static_cast<std::ptrdiff_t>(l.axis));
    if (s.empty()) s = {1};  // the argmax of a vector: one element
    return s;
  }
  // Along dim 0 it compares samples.
  bool separable(const Layer& l, const std::vector<Operand>&, const Shape&) const override { return l.axis != 0; }
  DType dtype(const Layer& l, const std::vector<DType>& in) const override {
    need_dtype(l, in, 0, DType::f32);
    return DType::u32;
  }
  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    // A leading unit dim keeps the reduced shape non-empty for a 1-D input.
    Shape x = in[0].shape();
    x.insert(x.begin(), 1);
    Shape reduced = x;
    reduced.erase(reduced.begin() + static_cast<std::ptrdiff_t>(l.axis + 1));
    return ops::reduce_axis(ctx, ops::ReduceOp::argmax, in[0].reshape(x), l.axis + 1, out.reshape(reduced));
  }
};

}  // namespace

const Op& op_maxpool_indices() {
  static const MaxPoolIndices op;
  return op;
}

const Op& op_max_unpool() {
  static const MaxUnpool op;
  return op;
}

const Op& op_argmax() {
  static const ArgMax op;
  return op;
}

}  // namespace umwelt::nn::detail
