// Conformance of gemm and dense on every backend against the naive reference.
// Tolerance (docs/KERNELS.md): each output sums K products in k order (in
// blocks on cpu, fused or not), then alpha, beta * c and the activation:
// |d| <= (K + 4) * eps * (|alpha| sum|a b| + |beta c|).
#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {
using ops::Activation;

enum class Layout { rows, transposed };  // how a matrix is stored: row-major, or as the transpose of one
enum class CKind { none, bias_n, column_m1, scalar, full_mn, full_bmn };

struct GemmCase {
  const char* label;
  std::size_t batch;  // 0: unbatched [M, K] @ [K, N]
  std::size_t M, N, K;
  Layout a_layout, b_layout;
  bool a_batched, b_batched;  // with batch > 0: false broadcasts one matrix to every batch
  CKind c;
  float alpha = 1.f, beta = 1.f;
  Activation act = Activation::none;
  std::size_t pad = 0;  // extra elements per stored row (a leading dimension larger than the width)
};

// A random buffer and a strided view of it; `nv` reads the same elements on the host.
struct Operand {
  std::vector<float> host;
  Tensor view;
  naive::MatView nv;
};

Operand make_operand(Context& ctx, std::size_t batch, bool batched, std::size_t rows, std::size_t cols, Layout layout,
                     std::size_t pad, std::uint32_t seed) {
  const std::size_t off = 3;  // views never start at element 0
  const std::size_t ld = (layout == Layout::rows ? cols : rows) + pad;
  const std::size_t rs = layout == Layout::rows ? ld : 1, cs = layout == Layout::rows ? 1 : ld;
  const std::size_t mat = (layout == Layout::rows ? rows : cols) * ld;
  const std::size_t stored = batched ? batch : 1;
  Operand o;
  o.host = random_floats(off + stored * mat + 1, seed, -1.f, 1.f);
  Buffer buf = ctx.alloc(o.host.size() * 4);
  Tensor(buf, DType::f32, {o.host.size()}).upload(o.host);
  if (batch > 0 && batched)
    o.view = Tensor(buf, DType::f32, {batch, rows, cols}, {mat, rs, cs}, off);
  else
    o.view = Tensor(buf, DType::f32, {rows, cols}, {rs, cs}, off);
  o.nv = {&o.host, off, {batched ? mat : 0, rs, cs}};
  return o;
}

Operand make_c(Context& ctx, const GemmCase& g) {
  const std::size_t B = std::max<std::size_t>(g.batch, 1);
  Operand o;
  Shape shape;
  std::size_t s[3] = {0, 0, 0};
  switch (g.c) {
    case CKind::none: return o;
    case CKind::bias_n: shape = {g.N}, s[2] = 1; break;
    case CKind::column_m1: shape = {g.M, 1}, s[1] = 1; break;
    case CKind::scalar: shape = {1}; break;
    case CKind::full_mn: shape = {g.M, g.N}, s[1] = g.N, s[2] = 1; break;
    case CKind::full_bmn: shape = {B, g.M, g.N}, s[0] = g.M * g.N, s[1] = g.N, s[2] = 1; break;
  }
  o.host = random_floats(naive::count(shape), 11, -1.f, 1.f);
  o.view = ctx.tensor(DType::f32, shape);
  o.view.upload(o.host);
  o.nv = {&o.host, 0, {s[0], s[1], s[2]}};
  return o;
}

testing::AssertionResult within_gemm_bound(const Tensor& out, const naive::GemmRef& ref, std::size_t K) {
  std::vector<double> bound(ref.out.size());
  for (std::size_t i = 0; i < bound.size(); ++i) bound[i] = double(K + 4) * kEps32 * ref.abs_sum[i];
  return all_within(out.download<float>(), ref.out, bound);
}

class Gemm : public BackendTest {
 protected:
  void check(const GemmCase& g) {
    const std::size_t B = std::max<std::size_t>(g.batch, 1);
    Operand a = make_operand(ctx(), g.batch, g.a_batched, g.M, g.K, g.a_layout, g.pad, 3);
    Operand b = make_operand(ctx(), g.batch, g.b_batched, g.K, g.N, g.b_layout, g.pad, 4);
    Operand c = make_c(ctx(), g);
    Tensor out = ctx().tensor(DType::f32, g.batch > 0 ? Shape{g.batch, g.M, g.N} : Shape{g.M, g.N});
    ops::fill(ctx(), out, std::numeric_limits<float>::quiet_NaN());  // every element must be written
    ops::GemmOptions o;
    o.alpha = g.alpha;
    o.beta = g.beta;
    o.activation = g.act;
    o.slope = 0.1f;
    ops::gemm(ctx(), a.view, b.view, c.view, out, o);
    const auto ref = naive::gemm(B, g.M, g.N, g.K, a.nv, b.nv, g.c == CKind::none ? nullptr : &c.nv, g.alpha, g.beta,
                                 static_cast<int>(g.act), 0.1);
    EXPECT_TRUE(within_gemm_bound(out, ref, g.K)) << g.label;
  }
};

constexpr Layout R = Layout::rows, T = Layout::transposed;

TEST_P(Gemm, ShapesAndLayouts) {
  const GemmCase cases[] = {
      {"1x1x1", 0, 1, 1, 1, R, R, false, false, CKind::none},
      {"odd sizes", 0, 7, 5, 3, R, R, false, false, CKind::bias_n},
      {"not multiples of any tile", 0, 33, 129, 17, R, R, false, false, CKind::full_mn, 0.5f, -2.f},
      {"a transposed", 0, 45, 70, 37, T, R, false, false, CKind::column_m1},
      {"b transposed", 0, 45, 70, 37, R, T, false, false, CKind::scalar, 1.f, 3.f, Activation::relu},
      {"both transposed, padded rows", 0, 19, 23, 300, T, T, false, false, CKind::bias_n, -1.f, 1.f,
       Activation::leaky_relu, 5},
      {"M = 1", 0, 1, 300, 77, R, R, false, false, CKind::bias_n},
      {"M = 1, b transposed", 0, 1, 300, 77, R, T, false, false, CKind::bias_n, 1.f, 1.f, Activation::relu},
      {"N = 1", 0, 300, 1, 77, R, R, false, false, CKind::scalar},
      {"N = 1, b transposed", 0, 300, 1, 77, R, T, false, false, CKind::none},
      {"M = 2, a transposed", 0, 2, 65, 40, T, R, false, false, CKind::full_mn},
      {"conv-like 64 x 1000 x 864", 0, 64, 1000, 864, R, R, false, false, CKind::column_m1, 1.f, 1.f,
       Activation::leaky_relu},
      {"conv-like 32 x 1331 x 343", 0, 32, 1331, 343, R, R, false, false, CKind::column_m1},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Gemm, LargeKOfTheVoxNetLz1Classifier) {
  // FC(512) after C(64,7,1)-P(4): K = 64 * 6^3 = 13824, batch 1 and the 10 x 10 landing-zone grid.
  check({"LZ1 FC batch 1", 0, 1, 512, 13824, R, T, false, false, CKind::bias_n, 1.f, 1.f, Activation::relu});
  check({"LZ1 FC batch 100", 0, 100, 512, 13824, R, T, false, false, CKind::bias_n, 1.f, 1.f, Activation::relu});
}

TEST_P(Gemm, BatchedAndBroadcast) {
  const GemmCase cases[] = {
      {"both batched", 3, 9, 10, 11, R, R, true, true, CKind::full_bmn},
      {"b broadcast over the batch", 4, 20, 33, 15, R, T, true, false, CKind::bias_n},
      {"a broadcast over the batch", 5, 6, 40, 12, T, R, false, true, CKind::full_mn, 2.f, 0.5f},
      {"batch 7 of tiny products", 7, 2, 3, 4, R, R, true, true, CKind::none},
      {"batch 2 of 70 x 140 x 50", 2, 70, 140, 50, R, R, true, true, CKind::column_m1, 1.f, 1.f, Activation::relu},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Gemm, EmptySums) {
  // K = 0: act(beta * c), or act(0) without c.
  check({"K = 0 with c", 0, 5, 6, 0, R, R, false, false, CKind::full_mn, 1.f, 2.f});
  check({"K = 0 without c", 0, 5, 6, 0, R, R, false, false, CKind::none});
  check({"K = 0 batched", 2, 3, 4, 0, R, R, true, true, CKind::bias_n, 1.f, -1.f, Activation::relu});
  Tensor a = ctx().tensor(DType::f32, {0, 4}), b = ctx().tensor(DType::f32, {4, 3});
  Tensor out = ctx().tensor(DType::f32, {0, 3});
  ops::gemm(ctx(), a, b, Tensor(), out).wait();  // empty output: nothing to do, no error
}

TEST_P(Gemm, DenseIsXTimesWeightTransposedPlusBias) {
  for (std::size_t M : {1u, 7u, 100u}) {
    const std::size_t N = 37, K = 250;
    auto x = random_floats(M * K, 21, -1.f, 1.f), w = random_floats(N * K, 22, -1.f, 1.f);
    auto bias = random_floats(N, 23, -1.f, 1.f);
    Tensor tx = ctx().tensor(DType::f32, {M, K}), tw = ctx().tensor(DType::f32, {N, K});
    Tensor tb = ctx().tensor(DType::f32, {N}), out = ctx().tensor(DType::f32, {M, N});
    tx.upload(x);
    tw.upload(w);
    tb.upload(bias);
    const naive::MatView nx{&x, 0, {0, K, 1}}, nw{&w, 0, {0, 1, K}}, nb{&bias, 0, {0, 0, 1}};
    ops::dense(ctx(), tx, tw, tb, out, Activation::leaky_relu, 0.1f);
    EXPECT_TRUE(within_gemm_bound(out, naive::gemm(1, M, N, K, nx, nw, &nb, 1, 1, 2, 0.1), K)) << "M = " << M;
    ops::dense(ctx(), tx, tw, Tensor(), out);
    EXPECT_TRUE(within_gemm_bound(out, naive::gemm(1, M, N, K, nx, nw, nullptr, 1, 1, 0, 0), K)) << "no bias, M = " << M;
  }
}

TEST_P(Gemm, BadArgumentsAreRejected) {
  auto expect_invalid = [&](const char* what, auto&& f) {
    try {
      f();
      ADD_FAILURE() << what << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << what << ": " << e.what();
      const std::string m = e.what();
      EXPECT_TRUE(m.find("gemm") != std::string::npos || m.find("dense") != std::string::npos) << what << ": " << m;
    }
  };
  Context& c = ctx();
  Tensor a = c.tensor(DType::f32, {4, 5}), b = c.tensor(DType::f32, {5, 6}), out = c.tensor(DType::f32, {4, 6});
  Tensor a3 = c.tensor(DType::f32, {2, 4, 5}), b3 = c.tensor(DType::f32, {3, 5, 6});
  expect_invalid("K mismatch", [&] { ops::gemm(c, a, c.tensor(DType::f32, {4, 6}), Tensor(), out); });
  expect_invalid("out shape", [&] { ops::gemm(c, a, b, Tensor(), c.tensor(DType::f32, {4, 7})); });
  expect_invalid("out rank", [&] { ops::gemm(c, a, b, Tensor(), c.tensor(DType::f32, {1, 4, 6})); });
  expect_invalid("out strided", [&] { ops::gemm(c, a, b, Tensor(), c.tensor(DType::f32, {6, 4}).permute({1, 0})); });
  expect_invalid("a rank 1", [&] { ops::gemm(c, c.tensor(DType::f32, {5}), b, Tensor(), out); });
  expect_invalid("b rank 4", [&] { ops::gemm(c, a, c.tensor(DType::f32, {1, 1, 5, 6}), Tensor(), out); });
  expect_invalid("batches 2 and 3", [&] { ops::gemm(c, a3, b3, Tensor(), c.tensor(DType::f32, {3, 4, 6})); });
  expect_invalid("c [5]", [&] { ops::gemm(c, a, b, c.tensor(DType::f32, {5}), out); });
  expect_invalid("c [4, 6, 1]", [&] { ops::gemm(c, a, b, c.tensor(DType::f32, {4, 6, 1}), out); });
  expect_invalid("i32 a", [&] { ops::gemm(c, c.tensor(DType::i32, {4, 5}), b, Tensor(), out); });
  ops::GemmOptions nan_alpha;
  nan_alpha.alpha = std::numeric_limits<float>::quiet_NaN();
  expect_invalid("NaN alpha", [&] { ops::gemm(c, a, b, Tensor(), out, nan_alpha); });
  Buffer shared = c.alloc(100 * 4);
  const Tensor out_in_shared(shared, DType::f32, {4, 6}, 10);
  expect_invalid("out overlaps a", [&] { ops::gemm(c, Tensor(shared, DType::f32, {4, 5}, 0), b, Tensor(), out_in_shared); });
  expect_invalid("out is c", [&] { ops::gemm(c, a, b, out_in_shared, out_in_shared); });
  ops::gemm(c, Tensor(shared, DType::f32, {4, 5}, 40), b, Tensor(), out_in_shared).wait();  // same buffer, disjoint: fine
  Tensor w = c.tensor(DType::f32, {6, 5});
  expect_invalid("dense K", [&] { ops::dense(c, a, c.tensor(DType::f32, {6, 4}), Tensor(), out); });
  expect_invalid("dense bias", [&] { ops::dense(c, a, w, c.tensor(DType::f32, {5}), out); });
  expect_invalid("dense x rank", [&] { ops::dense(c, a3, w, Tensor(), out); });
  expect_invalid("dense out", [&] { ops::dense(c, a, w, Tensor(), c.tensor(DType::f32, {6, 4})); });
}

UMWELT_INSTANTIATE_BACKENDS(Gemm);

}  // namespace
}  // namespace umwelt::test
