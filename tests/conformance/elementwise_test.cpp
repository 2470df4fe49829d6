// Conformance of the elementwise family (fill, copy, unary, binary) on every
// backend against tests/reference/naive.hpp.
// Tolerances: every op is exact (one f32 rounding, same as the reference)
// except scale_shift, which may round twice or fuse: |d| <= 2 eps (|a x| + |b|),
// and the activations sigmoid, tanh, hard_sigmoid, hard_swish (their own test).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/errors.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

using ops::BinaryOp;
using ops::UnaryOp;

class Elementwise : public BackendTest {};

const std::vector<std::size_t> kSizes = {0, 1, 7, 255, 256, 257, 4099, 65537, 1000003};

TEST_P(Elementwise, FillEveryDtypeAndSize) {
  for (std::size_t n : kSizes) {
    Buffer buf = ctx().alloc((n + 3) * 4);
    buf.upload(std::vector<std::uint32_t>(n + 3, 0xdeadbeefu));
    ops::fill(ctx(), Tensor(buf, DType::f32, {n}, 1), 2.5f);
    auto f = buf.download_as<float>(1, n);
    EXPECT_TRUE(all_same(f, std::vector<float>(n, 2.5f))) << "n=" << n;
    ops::fill(ctx(), Tensor(buf, DType::i32, {n}, 1), std::int32_t(-7));
    EXPECT_TRUE(all_equal(buf.download_as<std::int32_t>(1, n), std::vector<std::int32_t>(n, -7))) << "n=" << n;
    ops::fill(ctx(), Tensor(buf, DType::u32, {n}, 1), 0x12345678u);
    auto all = buf.download_as<std::uint32_t>();
    EXPECT_EQ(all[0], 0xdeadbeefu) << "fill wrote before its view, n=" << n;
    EXPECT_EQ(all[n + 1], 0xdeadbeefu) << "fill wrote past its view, n=" << n;
    EXPECT_TRUE(all_equal(std::vector<std::uint32_t>(all.begin() + 1, all.begin() + 1 + static_cast<long>(n)),
                          std::vector<std::uint32_t>(n, 0x12345678u)));
  }
}

TEST_P(Elementwise, CopyContiguousAndStrided) {
  for (std::size_t n : kSizes) {
    auto x = random_floats(n, 11);
    Tensor a = ctx().tensor(DType::f32, {n});
    Tensor b = ctx().tensor(DType::f32, {n});
    a.upload(x);
    ops::copy(ctx(), a, b);
    EXPECT_TRUE(all_same(b.download<float>(), x)) << "n=" << n;
  }
  // A transposed view copied into a contiguous tensor.
  const std::size_t r = 37, c = 53;
  auto x = random_floats(r * c, 12);
  Tensor a = ctx().tensor(DType::f32, {r, c});
  a.upload(x);
  Tensor t = ctx().tensor(DType::f32, {c, r});
  ops::copy(ctx(), a.permute({1, 0}), t);
  const auto want = naive::gather(x, {c, r}, {1, c}, 0);
  EXPECT_TRUE(all_same(t.download<float>(), want));
}

const char* unary_name(UnaryOp op) {
  const char* names[] = {"identity", "scale_shift", "clamp", "relu",         "abs",       "neg",        "square",
                         "leaky_relu", "rsqrt",     "sigmoid", "tanh", "hard_sigmoid", "hard_swish"};
  return names[static_cast<int>(op)];
}

TEST_P(Elementwise, UnaryOpsMatchReference) {
  const float alpha = 1.75f, beta = -0.625f;
  auto x = random_floats(70001, 21);
  // Special values: NaN stays NaN, infinities and signed zeros behave.
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> special = {0.f, -0.f, inf, -inf, nan, 1e-30f, -1e30f, 3.f, -3.f};
  x.insert(x.begin(), special.begin(), special.end());
  Tensor in = ctx().tensor(DType::f32, {x.size()});
  Tensor out = ctx().tensor(DType::f32, {x.size()});
  in.upload(x);
  for (int o = 0; o <= static_cast<int>(UnaryOp::rsqrt); ++o) {
    const auto op = static_cast<UnaryOp>(o);
    float a = op == UnaryOp::clamp ? -2.f : alpha, b = op == UnaryOp::clamp ? 2.5f : beta;
    if (op == UnaryOp::leaky_relu) a = 0.1f;  // a slope that rounds: alpha * x is not exact
    ops::unary(ctx(), op, in, out, a, b);
    std::vector<double> want(x.size()), bound(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      want[i] = naive::unary(static_cast<naive::Unary>(o), x[i], a, b);
      bound[i] = op == UnaryOp::scale_shift ? 2 * kEps32 * (std::fabs(double(a) * x[i]) + std::fabs(b)) : 0.0;
      if (op != UnaryOp::scale_shift) want[i] = static_cast<float>(want[i]);  // the exact f32 result
    }
    auto got = out.download<float>();
    if (op == UnaryOp::rsqrt) {
      // sqrt (3 ulp in OpenCL, 1 / inversesqrt in GLSL) and a division: 8 eps relative.
      // Only x >= 0 is specified; +0 gives +inf and +inf gives 0 on every backend.
      for (std::size_t i = 0; i < x.size(); ++i) {
        bound[i] = std::isfinite(want[i]) ? 8 * kEps32 * std::fabs(want[i]) : 0.0;
        if (!(x[i] >= 0.f) || std::signbit(x[i])) got[i] = float(want[i]);  // unspecified
      }
      EXPECT_EQ(got[0], std::numeric_limits<float>::infinity()) << "rsqrt(+0)";
      EXPECT_EQ(got[2], 0.f) << "rsqrt(+inf)";
    }
    EXPECT_TRUE(all_within(got, want, bound)) << unary_name(op);
  }
}

// The activations of the segmentation networks. sigmoid and tanh go through exp,
// which OpenCL and GLSL do not round correctly (GLSL allows 3 + 2|x| ulp), so
// their bounds grow with |x| (docs/KERNELS.md); hard_sigmoid and hard_swish round
// alpha * x + beta (maybe fused) like scale_shift, then clamp (1-Lipschitz).
TEST_P(Elementwise, ActivationsWithinTheirBounds) {
  auto x = random_floats(40000, 23, -12.f, 12.f);
  const auto wide = random_floats(4000, 24, -100.f, 100.f);
  const auto tiny = random_floats(4000, 25, -0.3f, 0.3f);
  x.insert(x.end(), wide.begin(), wide.end());
  x.insert(x.end(), tiny.begin(), tiny.end());
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> special = {0.f,  -0.f,   inf,   -inf,  nan,    1e-30f, -1e-30f, 1e-6f, -3e-5f, 0.25f,
                                      -0.25f, 0.2499f, 3.f, -3.f, 87.f, -87.f, 89.f, -89.f, 1e30f, -1e30f};
  x.insert(x.begin(), special.begin(), special.end());
  Tensor in = ctx().tensor(DType::f32, {x.size()});
  Tensor out = ctx().tensor(DType::f32, {x.size()});
  in.upload(x);
  for (const UnaryOp op : {UnaryOp::sigmoid, UnaryOp::tanh, UnaryOp::hard_sigmoid, UnaryOp::hard_swish}) {
    const float a = op == UnaryOp::hard_sigmoid ? 0.2f : 1.f, b = op == UnaryOp::hard_sigmoid ? 0.5f : 0.f;
    ops::unary(ctx(), op, in, out, a, b);
    const auto got = out.download<float>();
    std::vector<double> want(x.size()), bound(x.size());
    double worst = 0;  // the largest |d| / bound seen, printed to keep the bounds honest
    for (std::size_t i = 0; i < x.size(); ++i) {
      want[i] = naive::unary(static_cast<naive::Unary>(op), x[i], a, b);
      const double ax = std::fabs(double(x[i])), w = std::fabs(want[i]);
      if (!std::isfinite(x[i])) continue;  // bound 0: the exact results checked below
      switch (op) {
        case UnaryOp::sigmoid:  // exp, 1 + e, a division; denormal results may flush to 0
          bound[i] = (12 + 4 * ax) * kEps32 * w + 1e-37;
          break;
        case UnaryOp::tanh:  // a series below 1/4, else 1 - 2 / (exp(2|x|) + 1)
          bound[i] = ax < 0.25 ? 4 * kEps32 * w : 4 * kEps32 * w + (12 + 8 * ax) * kEps32 * (1 - w);
          break;
        case UnaryOp::hard_sigmoid: bound[i] = 2 * kEps32 * (std::fabs(double(a) * x[i]) + std::fabs(b)); break;
        default: bound[i] = kEps32 * w + kEps32 * ax * (ax / 2 + 1); break;
      }
      if (std::isfinite(want[i]) && std::isfinite(got[i]) && bound[i] > 0)
        worst = std::max(worst, std::fabs(got[i] - want[i]) / bound[i]);
    }
    std::printf("[ measured ] %s %s: worst |d| / bound = %.3f\n", GetParam().name.c_str(),
                unary_name(op), worst);
    EXPECT_TRUE(all_within(got, want, bound)) << unary_name(op);
    // Exact points every backend must hit.
    if (op == UnaryOp::sigmoid) {
      EXPECT_EQ(got[0], 0.5f);
      EXPECT_EQ(got[2], 1.f) << "sigmoid(+inf)";
      EXPECT_EQ(got[3], 0.f) << "sigmoid(-inf)";
    }
    if (op == UnaryOp::tanh) {
      EXPECT_TRUE(same_float(got[1], -0.f)) << "tanh(-0) = " << got[1];
      EXPECT_EQ(got[2], 1.f);
      EXPECT_EQ(got[3], -1.f);
    }
    EXPECT_TRUE(std::isnan(got[4])) << unary_name(op) << "(NaN) = " << got[4];
  }
}

TEST_P(Elementwise, UnaryInPlaceAndBroadcastInput) {
  auto x = random_floats(1000, 22);
  Tensor t = ctx().tensor(DType::f32, {1000});
  t.upload(x);
  ops::clamp(ctx(), t, t, -1.f, 1.f);
  auto got = t.download<float>();
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(got[i], std::min(1.f, std::max(-1.f, x[i])));
  // A [5] input broadcast over a [3,5] output.
  Tensor row = ctx().tensor(DType::f32, {5});
  row.upload(std::vector<float>{1, -2, 3, -4, 5});
  Tensor out = ctx().tensor(DType::f32, {3, 5});
  ops::unary(ctx(), UnaryOp::abs, row, out);
  EXPECT_TRUE(all_same(out.download<float>(), {1, 2, 3, 4, 5, 1, 2, 3, 4, 5, 1, 2, 3, 4, 5}));
}

struct BroadcastCase {
  naive::Dims a, b;
};

TEST_P(Elementwise, BinaryOpsWithBroadcasting) {
  const std::vector<BroadcastCase> cases = {
      {{1}, {1}},
      {{7}, {1}},
      {{1}, {257}},
      {{3, 1}, {1, 5}},
      {{4097}, {4097}},
      {{2, 3, 4, 5}, {3, 1, 5}},
      {{5, 1, 4, 1, 3}, {1, 6, 1, 2, 1}},  // rank 5: the runtime loops the leading dim
      {{2, 1, 3, 1, 2, 1}, {1, 2, 1, 2, 1, 3}},
      {{0, 3}, {1, 3}},
      {{129, 1, 17}, {1, 31, 17}},
  };
  for (const auto& c : cases) {
    const Shape os = broadcast_shapes(c.a, c.b);
    auto xa = random_floats(naive::count(c.a), 31, -4.f, 4.f);
    auto xb = random_floats(naive::count(c.b), 32, 0.5f, 4.f);
    Tensor ta = ctx().tensor(DType::f32, c.a), tb = ctx().tensor(DType::f32, c.b), to = ctx().tensor(DType::f32, os);
    ta.upload(xa);
    tb.upload(xb);
    for (int o = 0; o <= static_cast<int>(BinaryOp::prelu); ++o) {
      ops::binary(ctx(), static_cast<BinaryOp>(o), ta, tb, to);
      const auto want = naive::broadcast_binary(static_cast<naive::Binary>(o), xa, c.a, xb, c.b, os);
      EXPECT_TRUE(all_same(to.download<float>(), want)) << "op " << o << " " << to_string(c.a) << " x " << to_string(c.b);
    }
  }
}

TEST_P(Elementwise, BinaryNanPropagatesThroughMaxMin) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Tensor a = ctx().tensor(DType::f32, {4}), b = ctx().tensor(DType::f32, {4}), o = ctx().tensor(DType::f32, {4});
  a.upload(std::vector<float>{nan, 1.f, nan, -2.f});
  b.upload(std::vector<float>{0.f, nan, nan, 3.f});
  ops::binary(ctx(), BinaryOp::max, a, b, o);
  EXPECT_TRUE(all_same(o.download<float>(), {nan, nan, nan, 3.f}));
  ops::binary(ctx(), BinaryOp::min, a, b, o);
  EXPECT_TRUE(all_same(o.download<float>(), {nan, nan, nan, -2.f}));
}

TEST_P(Elementwise, LeakyReluKeepsSignedZeroAndNan) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Tensor in = ctx().tensor(DType::f32, {6}), out = ctx().tensor(DType::f32, {6});
  in.upload(std::vector<float>{-0.f, 0.f, nan, -inf, inf, -2.f});
  ops::unary(ctx(), UnaryOp::leaky_relu, in, out, 0.25f);
  EXPECT_TRUE(all_same(out.download<float>(), {-0.f, 0.f, nan, -inf, inf, -0.5f}));
}

TEST_P(Elementwise, PreluWithPerChannelSlope) {
  // PReLU as the ENet blocks use it: input [N, C, D, H, W], slope view [C, 1, 1, 1].
  const naive::Dims xs = {2, 5, 3, 4, 7}, ss = {5, 1, 1, 1};
  auto x = random_floats(naive::count(xs), 51, -3.f, 3.f);
  x[0] = -0.f;
  x[1] = std::numeric_limits<float>::quiet_NaN();
  x[2] = -std::numeric_limits<float>::infinity();
  auto slope = random_floats(5, 52, -0.5f, 0.5f);
  Tensor tx = ctx().tensor(DType::f32, xs), ts = ctx().tensor(DType::f32, ss), to = ctx().tensor(DType::f32, xs);
  tx.upload(x);
  ts.upload(slope);
  ops::binary(ctx(), BinaryOp::prelu, tx, ts, to);
  const auto want = naive::broadcast_binary(naive::Binary::prelu, x, xs, slope, ss, xs);
  EXPECT_TRUE(all_same(to.download<float>(), want));
  // In place, with the slope taken from a strided view (every second element of a [10] buffer).
  Tensor wide = ctx().tensor(DType::f32, {10});
  std::vector<float> wide_host(10, 99.f);
  for (std::size_t c = 0; c < 5; ++c) wide_host[2 * c] = slope[c];
  wide.upload(wide_host);
  const Tensor strided_slope = Tensor(wide.buffer(), DType::f32, {5, 1, 1, 1}, {2, 1, 1, 1}, 0);
  ops::binary(ctx(), BinaryOp::prelu, tx, strided_slope, tx);
  EXPECT_TRUE(all_same(tx.download<float>(), want));
}

TEST_P(Elementwise, StridedOutputAndOffsets) {
  // out is the transpose view of a [6,4] buffer region that starts at element 3.
  const std::size_t r = 4, c = 6;
  Buffer buf = ctx().alloc((3 + r * c + 2) * 4);
  ops::fill(ctx(), Tensor(buf, DType::f32, {3 + r * c + 2}), -1.f);
  Tensor out = Tensor(buf, DType::f32, {c, r}, 3).permute({1, 0});  // logical [4,6]
  auto xa = random_floats(r * c, 41), xb = random_floats(c, 42);
  Tensor a = ctx().tensor(DType::f32, {r, c}), b = ctx().tensor(DType::f32, {c});
  a.upload(xa);
  b.upload(xb);
  ops::add(ctx(), a, b, out);
  auto all = buf.download_as<float>();
  for (std::size_t i = 0; i < r; ++i)
    for (std::size_t j = 0; j < c; ++j) EXPECT_EQ(all[3 + j * r + i], xa[i * c + j] + xb[j]) << i << "," << j;
  EXPECT_EQ(all[0], -1.f);
  EXPECT_EQ(all[2], -1.f);
  EXPECT_EQ(all[3 + r * c], -1.f);
}

// One fill for every dtype: the value is converted to the tensor's dtype, and
// values the dtype cannot hold are refused (not wrapped or truncated).
TEST_P(Elementwise, FillConvertsTheValueToTheDtype) {
  Tensor f = ctx().tensor(DType::f32, {5}), i = ctx().tensor(DType::i32, {5}), u = ctx().tensor(DType::u32, {5});
  ops::fill(ctx(), f, 0);
  EXPECT_TRUE(all_same(f.download<float>(), std::vector<float>(5, 0.f)));
  ops::fill(ctx(), f, 1.0);
  EXPECT_TRUE(all_same(f.download<float>(), std::vector<float>(5, 1.f)));
  ops::fill(ctx(), f, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(f.download<float>()[4], -std::numeric_limits<float>::infinity());
  ops::fill(ctx(), i, -2147483648.0);
  EXPECT_EQ(i.download<std::int32_t>()[0], std::numeric_limits<std::int32_t>::min());
  ops::fill(ctx(), u, 4294967295u);
  EXPECT_EQ(u.download<std::uint32_t>()[3], 4294967295u);
  ops::fill_bits(ctx(), f, 0x7fc00123u);  // a NaN with a payload, bit for bit
  EXPECT_EQ(Tensor(f.buffer(), DType::u32, {5}).download<std::uint32_t>()[2], 0x7fc00123u);
  expect_invalid([&] { ops::fill(ctx(), f, 1e300); }, "f32");
  expect_invalid([&] { ops::fill(ctx(), i, 2147483648.0); }, "i32");
  expect_invalid([&] { ops::fill(ctx(), u, -1); }, "u32");
  expect_invalid([&] { ops::fill(ctx(), u, std::nan("")); }, "u32");
}

TEST_P(Elementwise, RejectsBadViews) {
  Tensor a = ctx().tensor(DType::f32, {3, 4}), b = ctx().tensor(DType::f32, {5}), o = ctx().tensor(DType::f32, {3, 4});
  Tensor i = ctx().tensor(DType::i32, {3, 4});
  expect_invalid([&] { ops::add(ctx(), a, b, o); }, "broadcast");
  expect_invalid([&] { ops::add(ctx(), a, i, o); }, "dtype");
  expect_invalid([&] { ops::fill(ctx(), i, 1.5); }, "i32");
  expect_invalid([&] { ops::copy(ctx(), a, b); }, "size");
  expect_invalid([&] { Tensor(a.buffer(), DType::f32, {13}); }, "reaches element");
  ContextOptions other;
  other.backend = "cpu";
  Context cpu(other);
  Tensor foreign = cpu.tensor(DType::f32, {3, 4});
  expect_invalid([&] { ops::add(ctx(), a, foreign, o); }, "another context");
}

UMWELT_INSTANTIATE_BACKENDS(Elementwise);

}  // namespace
}  // namespace umwelt::test
