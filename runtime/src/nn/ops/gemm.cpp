// gemm: out = act(alpha * op(a) @ op(b) + beta * c). a [..., M, K] (or [K, M]
// transposed) @ b [K, N] (or [N, K]); with a batched b [B..., K, N], a is
// [B..., M, K] with the same leading dims or 2-D (shared by every batch).
#include <algorithm>

#include "../op.hpp"

namespace umwelt::nn::detail {
namespace {

class Gemm final : public Op {
 public:
  Shape infer(const Layer& l, const std::vector<Shape>& in) const override {
    need_inputs(l, in, 2, 3);
    const Shape &a = in[0], &b = in[1];
    if (a.size() < 2 || b.size() < 2 || ((l.trans_a || l.trans_b) && (a.size() != 2 || b.size() != 2)))
      fail(l.name, "gemm needs a [..., M, K] and b [..., K, N] (2-D when transposed), got " + to_string(a) + " and " +
                       to_string(b));
    const std::size_t k = l.trans_a ? a[0] : a.back();
    const std::size_t kb = l.trans_b ? b[1] : b[b.size() - 2], n = l.trans_b ? b[0] : b.back();
    if (k != kb) fail(l.name, "inner dimensions differ: a " + to_string(a) + ", b " + to_string(b));
    Shape out;
    if (b.size() == 2) {
      out = l.trans_a ? Shape{a[1], n} : a;
      out.back() = n;
    } else {
      if (a.size() != 2 && (a.size() != b.size() || !std::equal(a.begin(), a.end() - 2, b.begin())))
        fail(l.name, "batched product needs equal leading dims (or a 2-D a): " + to_string(a) + " @ " + to_string(b));
      out = Shape(b.begin(), b.end() - 2);
      out.push_back(a[a.size() - 2]);
      out.push_back(n);
    }
    if (in.size() == 3 && broadcast_shapes(in[2], out) != out)
      fail(l.name, "c " + to_string(in[2]) + " does not broadcast to the output " + to_string(out));
    if (in.size() == 3 && out.size() > 2 && in[2].size() > 1 && in[2] != out)
      fail(l.name, "c " + to_string(in[2]) + " must be [N] or the output's shape " + to_string(out));
    return out;
  }

  // Rows of a are samples; b must be one shared matrix, and c may not vary along dim 0.
  bool separable(const Layer& l, const std::vector<Operand>& in, const Shape& out) const override {
    if (in.size() == 3 && reaches_dim0(in[2], out)) return false;
    return !l.trans_a && !in[1].batched && in[1].shape->size() <= 2;
  }

  Event encode(Context& ctx, const Layer& l, const std::vector<Tensor>& in, const Tensor& out) const override {
    ops::GemmOptions o;
    o.alpha = l.alpha;
    o.beta = l.beta;
    o.activation = l.activation;
    o.slope = l.slope;
    const Tensor &a = in[0], &b = in[1];
    const Tensor c = in.size() > 2 ? in[2] : Tensor{};
    if (b.rank() == 2) {
      // Rows of a (any leading dims) times one matrix; transposes are permuted views.
      const Tensor a2 = l.trans_a ? a.permute({1, 0}) : a.reshape({a.numel() / a.shape().back(), a.shape().back()});
      const Tensor b2 = l.trans_b ? b.permute({1, 0}) : b;
      const Tensor out2 = out.reshape({a2.shape()[0], b2.shape()[1]});
      // c is [N], 2-D with a 2-D output, or the full output shape (checked by infer).
      const Tensor c2 = c.buffer().valid() && c.rank() > 1 && out.rank() > 2 ? c.reshape(out2.shape()) : c;
      return ops::gemm(ctx, a2, b2, c2, out2, o);
    }
    // Batched: leading dims flattened; a 2-D a is shared by every batch (stride 0).
    const std::size_t m = out.shape()[out.rank() - 2], n = out.shape().back(), k = a.shape().back();
    const std::size_t batches = out.numel() / (m * n);
    const Tensor a3 = a.rank() == 2 ? Tensor(a.buffer(), DType::f32, {batches, m, k}, {0, k, 1}, a.offset())
                                    : a.reshape({batches, m, k});
    const Tensor c3 = c.buffer().valid() && c.rank() > 1 ? c.reshape({batches, m, n}) : c;
    return ops::gemm(ctx, a3, b.reshape({batches, k, n}), c3, out.reshape({batches, m, n}), o);
  }
};

}  // namespace

const Op& op_gemm() {
  static const Gemm op;
  return op;
}

}  // namespace umwelt::nn::detail
