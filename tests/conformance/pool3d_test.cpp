// Conformance of the pool3d family (maxpool3d, avgpool3d, global_avgpool) on
// every backend against the naive reference. Tolerances (docs/KERNELS.md):
// max is exact; a mean of T in-bounds terms divided by its divisor n is within
// (T + 5) eps sum|x| / n (sequential sum, then a division the devices may round
// to 2.5 ulp); global_avgpool over S elements with work-group size WG is within
// (ceil(S / WG) + log2(WG) + 5) eps sum|x| / S.
#include <cmath>
#include <limits>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

struct PoolCase {
  const char* label;
  naive::Dims input;
  std::array<std::uint32_t, 3> kernel, stride, pad, pad_end, dilation;
  bool ceil_mode;
};

naive::Dims dims(const std::array<std::uint32_t, 3>& a) { return {a[0], a[1], a[2]}; }

ops::Pool3dOptions options(const PoolCase& c) {
  ops::Pool3dOptions o;
  o.kernel = c.kernel;
  o.stride = c.stride;
  o.padding = c.pad;
  o.padding_end = c.pad_end;
  o.dilation = c.dilation;
  o.ceil_mode = c.ceil_mode;
  return o;
}

using A3 = std::array<std::uint32_t, 3>;
constexpr A3 k1{1, 1, 1}, k2{2, 2, 2}, z{0, 0, 0};

class Pool3d : public BackendTest {
 protected:
  // Max, and mean both ways, of one case; returns the output shape.
  void check(const PoolCase& c, const std::vector<float>* input = nullptr) {
    const auto x = input ? *input : random_floats(naive::count(c.input), 7, -5.f, 5.f);
    const ops::Pool3dOptions base = options(c);
    const Shape os = ops::pool3d_output_shape(c.input, base);
    Tensor tx = ctx().tensor(DType::f32, c.input), to = ctx().tensor(DType::f32, os);
    tx.upload(x);
    for (int mode = 0; mode < 3; ++mode) {
      ops::Pool3dOptions o = base;
      o.count_include_pad = mode == 2;
      if (mode == 0) ops::maxpool3d(ctx(), tx, to, o);
      else ops::avgpool3d(ctx(), tx, to, o);
      const auto ref = naive::pool3d(x, c.input, dims(c.kernel), dims(c.stride), dims(c.pad), dims(c.pad_end),
                                     dims(c.dilation), c.ceil_mode, mode > 0, mode == 2);
      ASSERT_EQ(naive::Dims(os), ref.shape) << c.label << ": output shape differs from the reference";
      std::vector<double> bound(ref.out.size(), 0.0);
      if (mode > 0)
        for (std::size_t i = 0; i < bound.size(); ++i)
          bound[i] = ref.divisor[i] ? double(ref.terms[i] + 5) * kEps32 * ref.abs_sum[i] / double(ref.divisor[i]) : 0.0;
      const char* what[] = {"max", "avg", "avg count_include_pad"};
      EXPECT_TRUE(all_within(to.download<float>(), ref.out, bound)) << c.label << " " << what[mode];
    }
  }
};

TEST_P(Pool3d, VoxNetAndLandingZoneShapes) {
  // Thesis 4.3.2 / 4.4.1: VoxNet P(2) after conv2, LZ1 P(4), LZ2 P(2) twice.
  const PoolCase cases[] = {
      {"VoxNet P(2) 12^3 -> 6^3, batch 1", {1, 32, 12, 12, 12}, k2, k2, z, z, k1, false},
      {"VoxNet P(2) 12^3 -> 6^3, batch 7", {7, 32, 12, 12, 12}, k2, k2, z, z, k1, false},
      {"LZ1 P(4) 26^3 -> 6^3", {2, 64, 26, 26, 26}, {4, 4, 4}, {4, 4, 4}, z, z, k1, false},
      {"LZ2 P(2) 26^3 -> 13^3", {1, 32, 26, 26, 26}, k2, k2, z, z, k1, false},
      {"LZ2 P(2) 9^3 -> 4^3, batch 7", {7, 64, 9, 9, 9}, k2, k2, z, z, k1, false},
  };
  const Shape want[] = {{1, 32, 6, 6, 6}, {7, 32, 6, 6, 6}, {2, 64, 6, 6, 6}, {1, 32, 13, 13, 13}, {7, 64, 4, 4, 4}};
  for (std::size_t i = 0; i < std::size(cases); ++i) {
    EXPECT_EQ(ops::pool3d_output_shape(cases[i].input, options(cases[i])), want[i]) << cases[i].label;
    check(cases[i]);
  }
}

TEST_P(Pool3d, StridesDilationPaddingCeilModeAndOddSizes) {
  const PoolCase cases[] = {
      {"odd sizes, stride 1", {2, 3, 7, 5, 9}, {3, 2, 3}, {1, 1, 1}, z, z, k1, false},
      {"stride 3, kernel 2", {1, 2, 11, 10, 9}, k2, {3, 3, 3}, z, z, k1, false},
      {"stride 2 kernel 3 padded", {3, 2, 9, 8, 7}, {3, 3, 3}, k2, k1, k1, k1, false},
      {"dilation 2", {1, 4, 9, 10, 11}, {3, 2, 3}, {1, 2, 1}, z, z, {2, 2, 2}, false},
      {"dilation 2 with padding, ceil", {2, 2, 10, 9, 8}, {3, 3, 2}, {2, 2, 3}, k1, k1, {2, 1, 2}, true},
      {"ceil mode, last window clipped", {1, 3, 7, 7, 7}, k2, k2, z, z, k1, true},
      {"ceil mode, stride 3", {2, 2, 8, 10, 11}, {3, 3, 3}, {3, 3, 3}, z, z, k1, true},
      {"ceil mode with padding: divisor clipped at the padded end", {1, 2, 6, 6, 6}, {3, 3, 3}, k2, k1, k1, k1, true},
      {"ceil rule drops a window that would start in the end padding", {1, 1, 5, 5, 5}, k2, k2, k1, k1, k1, true},
      {"asymmetric padding", {2, 3, 6, 7, 5}, {3, 3, 3}, {2, 1, 2}, {0, 1, 2}, {2, 0, 1}, k1, false},
      {"asymmetric padding, ceil", {1, 2, 7, 6, 5}, {2, 3, 2}, {2, 2, 2}, {1, 0, 1}, {0, 2, 1}, k1, true},
      {"1-D as [N, C, 1, 1, W]", {7, 5, 1, 1, 1001}, {1, 1, 3}, {1, 1, 2}, {0, 0, 1}, {0, 0, 1}, k1, false},
      {"2-D as [N, C, 1, H, W]", {2, 3, 1, 17, 13}, {1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1}, k1, true},
      {"window = input", {1, 3, 4, 5, 6}, {4, 5, 6}, k1, z, z, k1, false},
      {"kernel 1 stride 1: identity", {2, 2, 3, 3, 3}, k1, k1, z, z, k1, false},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Pool3d, OutputSizeRulesMatchPyTorch) {
  // Sizes torch.nn.functional.{max,avg}_pool3d gives for the same arguments.
  auto size = [](std::size_t in, std::uint32_t k, std::uint32_t s, std::uint32_t p, std::uint32_t pe,
                 std::uint32_t d, bool ceil) {
    ops::Pool3dOptions o;
    o.kernel = {1, 1, k};
    o.stride = {1, 1, s};
    o.padding = {0, 0, p};
    o.padding_end = {0, 0, pe};
    o.dilation = {1, 1, d};
    o.ceil_mode = ceil;
    return ops::pool3d_output_shape({1, 1, 1, 1, in}, o)[4];
  };
  EXPECT_EQ(size(7, 2, 2, 0, 0, 1, false), 3u);
  EXPECT_EQ(size(7, 2, 2, 0, 0, 1, true), 4u);
  EXPECT_EQ(size(5, 2, 2, 1, 1, 1, true), 3u);   // (5+2-2)/2 ceil = 3, +1 = 4 would start in the end padding
  EXPECT_EQ(size(6, 3, 2, 1, 1, 1, true), 4u);
  EXPECT_EQ(size(10, 3, 3, 1, 1, 2, true), 4u);
  EXPECT_EQ(size(26, 4, 4, 0, 0, 1, false), 6u);
  EXPECT_EQ(size(26, 4, 4, 0, 0, 1, true), 7u);
}

TEST_P(Pool3d, MaxNeverTakesPaddingAndPropagatesNan) {
  // All inputs negative: a max that let the zero padding win would give 0.
  const PoolCase c{"negative input, padded", {1, 1, 4, 4, 4}, {3, 3, 3}, k2, k1, k1, k1, true};
  std::vector<float> x = random_floats(64, 9, -5.f, -1.f);
  check(c, &x);
  Tensor tx = ctx().tensor(DType::f32, c.input);
  const Shape os = ops::pool3d_output_shape(c.input, options(c));
  Tensor to = ctx().tensor(DType::f32, os);
  tx.upload(x);
  ops::maxpool3d(ctx(), tx, to, options(c));
  for (float v : to.download<float>()) EXPECT_LT(v, 0.f);
  // A NaN reaches every window that covers it, however large the others are.
  x.assign(64, 100.f);
  x[0] = std::numeric_limits<float>::quiet_NaN();
  x[63] = std::numeric_limits<float>::infinity();
  check(c, &x);
}

TEST_P(Pool3d, GlobalAvgPool) {
  const std::uint32_t wg = ctx().work_group_size();
  const std::vector<naive::Dims> shapes = {
      {1, 64, 6, 6, 6}, {7, 32, 4, 4, 4}, {2, 3, 26, 26, 26}, {3, 5}, {1, 2, 1, 1, 1}, {2, 3, 7, 11}, {1, 1, 100003}};
  for (const auto& s : shapes) {
    const std::size_t nc = s[0] * s[1], spatial = naive::count(s) / nc;
    auto x = random_floats(naive::count(s), 13, -3.f, 3.f);
    Tensor tx = ctx().tensor(DType::f32, s);
    tx.upload(x);
    Shape os = {s[0], s[1]};
    if (s.size() == 5) os = {s[0], s[1], 1, 1, 1};  // the keepdims form
    Tensor to = ctx().tensor(DType::f32, os);
    ops::global_avgpool(ctx(), tx, to);
    std::vector<double> want(nc), bound(nc);
    const double steps = std::ceil(double(spatial) / wg) + std::log2(double(wg)) + 5;
    for (std::size_t g = 0; g < nc; ++g) {
      const naive::SumRef r = naive::sum(x, g * spatial, spatial);
      want[g] = r.sum / double(spatial);
      bound[g] = steps * kEps32 * r.abs_sum / double(spatial);
    }
    EXPECT_TRUE(all_within(to.download<float>(), want, bound)) << to_string(s);
  }
  // A strided input (a channel slice) is averaged as its elements.
  auto x = random_floats(2 * 6 * 27, 14);
  Tensor big = ctx().tensor(DType::f32, {2, 6, 3, 3, 3});
  big.upload(x);
  Tensor to = ctx().tensor(DType::f32, {2, 3});
  ops::global_avgpool(ctx(), big.slice(1, 1, 4), to);
  const auto got = to.download<float>();
  for (std::size_t n = 0; n < 2; ++n)
    for (std::size_t c = 0; c < 3; ++c) {
      const naive::SumRef r = naive::sum(x, (n * 6 + c + 1) * 27, 27);
      EXPECT_NEAR(got[n * 3 + c], r.sum / 27, (std::log2(double(wg)) + 6) * kEps32 * r.abs_sum / 27) << n << "," << c;
    }
}

TEST_P(Pool3d, RejectsBadArguments) {
  auto expect_invalid = [](auto&& f, const char* needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one mentioning `" << needle << "`";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  ops::Pool3dOptions o;
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 8, 8}, o); }, "[N, C, D, H, W]");
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 1, 8, 8}, o); }, "window extent 2 along d");
  ops::Pool3dOptions bad = o;
  bad.stride = {1, 0, 1};
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 8, 8, 8}, bad); }, "stride of axis h");
  bad = o;
  bad.kernel = {2, 2, 256};
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 8, 8, 300}, bad); }, "kernel size of axis w");
  bad = o;
  bad.dilation = {0, 1, 1};
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 8, 8, 8}, bad); }, "dilation of axis d");
  bad = o;
  bad.padding_end = {0, 300, 0};
  expect_invalid([&] { ops::pool3d_output_shape({1, 2, 8, 8, 8}, bad); }, "padding of axis h");
  Tensor x = ctx().tensor(DType::f32, {1, 2, 6, 6, 6}), out = ctx().tensor(DType::f32, {1, 2, 3, 3, 3});
  Tensor wrong = ctx().tensor(DType::f32, {1, 2, 3, 3, 4}), ints = ctx().tensor(DType::i32, {1, 2, 6, 6, 6});
  expect_invalid([&] { ops::maxpool3d(ctx(), x, wrong, o); }, "out");
  expect_invalid([&] { ops::avgpool3d(ctx(), ints, out, o); }, "dtype");
  expect_invalid([&] { ops::maxpool3d(ctx(), x.permute({0, 1, 2, 4, 3}), out, o); }, "contiguous");
  Tensor g = ctx().tensor(DType::f32, {1, 3});
  expect_invalid([&] { ops::global_avgpool(ctx(), x, g); }, "out");
  expect_invalid([&] { ops::global_avgpool(ctx(), ctx().tensor(DType::f32, {5}), g); }, "N, C");
  Tensor empty = ctx().tensor(DType::f32, {1, 2, 0});
  expect_invalid([&] { ops::global_avgpool(ctx(), empty, ctx().tensor(DType::f32, {1, 2})); }, "no spatial");
}

UMWELT_INSTANTIATE_BACKENDS(Pool3d);

}  // namespace
}  // namespace umwelt::test
