// Conformance of conv_transpose on every backend against the naive scatter-form
// reference. Tolerance (docs/KERNELS.md): each output sums at most
// T = (C / groups) * kD * kH * kW products (plus the bias) in sequence, fused or
// not (the CPU's phase GEMM in blocks), so |d| <= (T + 4) * eps * (sum |w x| + |bias|).
#include <cstring>
#include <limits>
#include <optional>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"
#include "umwelt/conv_transpose.hpp"

namespace umwelt::test {
namespace {
using ops::Activation;
using A3 = std::array<std::uint32_t, 3>;

struct Case {
  const char* label;
  naive::Dims input, weight;  // weight [C, K / groups, kD, kH, kW]
  A3 stride, pad, out_pad, dilation;
  bool bias;
  Activation act;
  std::optional<A3> pad_end{};  // unset: same as pad
  std::uint32_t groups = 1;
};

class ConvTranspose : public BackendTest {
 protected:
  void check(const Case& c) {
    auto x = random_floats(naive::count(c.input), 13, -1.f, 1.f);
    auto w = random_floats(naive::count(c.weight), 14, -0.5f, 0.5f);
    auto b = random_floats(c.weight[1] * c.groups, 15, -0.5f, 0.5f);
    const A3 pe = c.pad_end.value_or(c.pad);
    ops::ConvTransposeOptions o;
    o.stride = c.stride;
    o.padding = c.pad;
    o.padding_end = c.pad_end;
    o.output_padding = c.out_pad;
    o.dilation = c.dilation;
    o.groups = c.groups;
    o.activation = c.act;
    o.slope = 0.1f;
    const Shape os = ops::conv_transpose_output_shape(c.input, c.weight, o);
    auto d = [](const A3& v) { return naive::Dims{v[0], v[1], v[2]}; };
    const auto ref = naive::conv_transpose(x, c.input, w, c.weight, c.bias ? &b : nullptr, d(c.stride), d(c.pad), d(pe),
                                           d(c.out_pad), d(c.dilation), c.groups, static_cast<int>(c.act), 0.1f);
    ASSERT_EQ(ref.out.size(), naive::count(os)) << c.label << ": output shape differs from the reference";
    Tensor tx = ctx().tensor(DType::f32, c.input), tw = ctx().tensor(DType::f32, c.weight);
    Tensor tb = ctx().tensor(DType::f32, {b.size()}), to = ctx().tensor(DType::f32, os);
    tx.upload(x);
    tw.upload(w);
    tb.upload(b);
    const double terms = double(c.input[1] / c.groups * c.weight[2] * c.weight[3] * c.weight[4]);
    std::vector<double> bound(ref.out.size());
    for (std::size_t i = 0; i < bound.size(); ++i) bound[i] = (terms + 4) * kEps32 * ref.abs_sum[i];
    ops::fill(ctx(), to, std::numeric_limits<float>::quiet_NaN());  // every output must be written
    ops::conv_transpose(ctx(), tx, tw, c.bias ? tb : Tensor(), to, o);
    const auto got = to.download<float>();
    EXPECT_TRUE(all_within(got, ref.out, bound)) << c.label;
    // A fixed order of summation: a second run gives the same bits.
    ops::fill(ctx(), to, 0.f);
    ops::conv_transpose(ctx(), tx, tw, c.bias ? tb : Tensor(), to, o);
    const auto again = to.download<float>();
    EXPECT_EQ(0, std::memcmp(got.data(), again.data(), got.size() * sizeof(float))) << c.label << ": not repeatable";
  }
};

TEST_P(ConvTranspose, NetworkLayerShapes) {
  // The decoder layers of the 2-D networks, scaled down: FCN `up` (k4 s2 p1), cnns-fcn up3
  // (k5 s3), ENet's final k2 s2 and its upsampling bottleneck (k3 s2 p1, output_padding 1).
  const Case cases[] = {
      {"FCN up k4 s2 p1", {1, 8, 1, 10, 10}, {8, 8, 1, 4, 4}, {1, 2, 2}, {0, 1, 1}, {0, 0, 0}, {1, 1, 1}, true,
       Activation::none},
      {"cnns-fcn up3 k5 s3", {1, 8, 1, 6, 7}, {8, 3, 1, 5, 5}, {1, 3, 3}, {0, 0, 0}, {0, 0, 0}, {1, 1, 1}, true,
       Activation::none},
      {"ENet final k2 s2", {1, 16, 1, 12, 12}, {16, 9, 1, 2, 2}, {1, 2, 2}, {0, 0, 0}, {0, 0, 0}, {1, 1, 1}, true,
       Activation::none},
      {"ENet bottleneck k3 s2 p1 op1", {1, 16, 1, 9, 8}, {16, 16, 1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1}, {1, 1, 1},
       false, Activation::relu},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(ConvTranspose, RanksStridesPaddingDilationGroups) {
  const Case cases[] = {
      {"1-D k3 s2 p1 op1", {2, 3, 1, 1, 9}, {3, 4, 1, 1, 3}, {1, 1, 2}, {0, 0, 1}, {0, 0, 1}, {1, 1, 1}, true,
       Activation::none},
      {"3-D, per-axis stride, dilation", {2, 2, 4, 5, 3}, {2, 3, 3, 2, 3}, {2, 1, 3}, {1, 0, 1}, {1, 0, 2}, {1, 2, 1},
       true, Activation::leaky_relu},
      {"stride 1 (a full convolution)", {1, 3, 3, 4, 5}, {3, 2, 2, 3, 2}, {1, 1, 1}, {0, 0, 0}, {0, 0, 0}, {1, 1, 1},
       true, Activation::none},
      {"stride 3 > kernel: outputs no tap reaches", {1, 2, 1, 4, 5}, {2, 2, 1, 2, 2}, {1, 3, 3}, {0, 0, 1}, {0, 2, 0},
       {1, 1, 1}, true, Activation::none},
      {"asymmetric padding", {1, 2, 1, 6, 7}, {2, 3, 1, 3, 4}, {1, 2, 2}, {0, 2, 0}, {0, 0, 0}, {1, 1, 1}, true,
       Activation::none, A3{0, 0, 3}},
      {"padding past the kernel", {1, 1, 2, 8, 8}, {1, 2, 1, 3, 3}, {1, 1, 1}, {0, 2, 3}, {0, 0, 1}, {1, 1, 1}, true,
       Activation::relu},
      {"dilation 2, stride 2", {1, 3, 1, 5, 5}, {3, 2, 1, 3, 3}, {1, 2, 2}, {0, 2, 1}, {0, 1, 0}, {1, 2, 2}, true,
       Activation::none},
      {"dilation 3, stride 2 (coprime)", {1, 2, 1, 4, 9}, {2, 2, 1, 3, 4}, {1, 2, 2}, {0, 0, 3}, {0, 0, 0}, {1, 3, 3},
       false, Activation::none},
      {"2 groups", {2, 4, 1, 5, 6}, {4, 3, 1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1}, {1, 1, 1}, true, Activation::relu,
       {}, 2},
      {"depthwise (groups = channels), no bias", {1, 6, 1, 7, 7}, {6, 1, 1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1},
       {1, 1, 1}, false, Activation::none, {}, 6},
      {"rows wider than 256, batch 3", {3, 2, 1, 3, 150}, {2, 2, 1, 2, 3}, {1, 1, 2}, {0, 0, 1}, {0, 0, 1}, {1, 1, 1},
       true, Activation::leaky_relu},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(ConvTranspose, OutputShapesAndBadArguments) {
  ops::ConvTransposeOptions o;
  o.stride = {1, 2, 2};
  o.padding = {0, 1, 1};
  EXPECT_EQ(ops::conv_transpose_output_shape({1, 8, 1, 38, 38}, {8, 8, 1, 4, 4}, o), (Shape{1, 8, 1, 76, 76}));
  o.output_padding = {0, 1, 1};
  EXPECT_EQ(ops::conv_transpose_output_shape({1, 16, 1, 128, 128}, {16, 16, 1, 3, 3}, o), (Shape{1, 16, 1, 256, 256}));
  o = {};
  o.stride = {1, 3, 3};
  o.groups = 2;
  EXPECT_EQ(ops::conv_transpose_output_shape({1, 8, 1, 36, 36}, {8, 4, 1, 5, 5}, o), (Shape{1, 8, 1, 110, 110}));
  expect_invalid([] { ops::conv_transpose_output_shape({1, 8, 38, 38}, {8, 8, 1, 4, 4}); }, "input");  // rank
  expect_invalid([] { ops::conv_transpose_output_shape({1, 8, 1, 4, 4}, {4, 8, 1, 4, 4}); }, "input channels");
  ops::ConvTransposeOptions bad;
  bad.groups = 3;  // does not divide 8 channels
  expect_invalid([&] { ops::conv_transpose_output_shape({1, 8, 1, 4, 4}, {8, 2, 1, 3, 3}, bad); }, "groups");
  bad = {};
  bad.stride = {1, 0, 1};
  expect_invalid([&] { ops::conv_transpose_output_shape({1, 1, 1, 4, 4}, {1, 1, 1, 3, 3}, bad); }, "stride");
  bad = {};
  bad.dilation = {1, 1, 256};
  expect_invalid([&] { ops::conv_transpose_output_shape({1, 1, 1, 4, 4}, {1, 1, 1, 3, 3}, bad); }, "dilation");
  bad = {};
  bad.padding = {0, 3, 0};  // (4-1) + 2 + 1 - 6 = 0 rows left
  expect_invalid([&] { ops::conv_transpose_output_shape({1, 1, 1, 4, 4}, {1, 1, 1, 3, 3}, bad); }, "leaves no output");
  bad = {};
  bad.output_padding = {0, 0, 256};
  expect_invalid([&] { ops::conv_transpose_output_shape({1, 1, 1, 4, 4}, {1, 1, 1, 3, 3}, bad); }, "output_padding");

  Tensor x = ctx().tensor(DType::f32, {1, 2, 1, 4, 4}), w = ctx().tensor(DType::f32, {2, 3, 1, 3, 3});
  Tensor out = ctx().tensor(DType::f32, {1, 3, 1, 6, 6});
  Tensor wrong_out = ctx().tensor(DType::f32, {1, 3, 1, 6, 7}), wrong_bias = ctx().tensor(DType::f32, {2});
  Tensor ints = ctx().tensor(DType::u32, {1, 2, 1, 4, 4});
  expect_invalid([&] { ops::conv_transpose(ctx(), x, w, Tensor(), wrong_out); }, "out");
  expect_invalid([&] { ops::conv_transpose(ctx(), x, w, wrong_bias, out); }, "bias");
  expect_invalid([&] { ops::conv_transpose(ctx(), ints, w, Tensor(), out); }, "dtype");
  expect_invalid([&] { ops::conv_transpose(ctx(), x.permute({0, 1, 2, 4, 3}), w, Tensor(), out); }, "contiguous");
}

UMWELT_INSTANTIATE_BACKENDS(ConvTranspose);

}  // namespace
}  // namespace umwelt::test
