// Conformance of conv3d (direct and tiled) on every backend against the naive reference.
// Tolerance (docs/KERNELS.md): each output sums T = C*kD*kH*kW products (plus
// the bias) in sequence, fused or not, so |d| <= (T + 2) * eps * sum|w x|
// (scaled by the leaky slope where it applies).
#include <cstdlib>
#include <limits>
#include <optional>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/errors.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {
using ops::Activation;

struct ConvCase {
  const char* label;
  naive::Dims input, weight;
  std::array<std::uint32_t, 3> stride, pad, dilation;
  bool bias;
  Activation act;
  std::optional<std::array<std::uint32_t, 3>> pad_end{};  // unset: same as pad
  std::uint32_t groups = 1;
};

class Conv3d : public BackendTest {
 protected:
  void check(const ConvCase& c) {
    auto x = random_floats(naive::count(c.input), 3, -1.f, 1.f);
    auto w = random_floats(naive::count(c.weight), 4, -0.5f, 0.5f);
    const auto pe = c.pad_end.value_or(c.pad);
    auto b = random_floats(c.weight[0], 5, -0.5f, 0.5f);
    ops::Conv3dOptions o;
    o.stride = c.stride;
    o.padding = c.pad;
    o.dilation = c.dilation;
    o.padding_end = c.pad_end;
    o.groups = c.groups;
    o.activation = c.act;
    o.slope = 0.1f;
    const Shape os = ops::conv3d_output_shape(c.input, c.weight, o);
    Tensor tx = ctx().tensor(DType::f32, c.input), tw = ctx().tensor(DType::f32, c.weight);
    Tensor tb = ctx().tensor(DType::f32, {c.weight[0]}), to = ctx().tensor(DType::f32, os);
    tx.upload(x);
    tw.upload(w);
    tb.upload(b);
    const auto ref = naive::conv3d(x, c.input, w, c.weight, c.bias ? &b : nullptr, {c.stride[0], c.stride[1], c.stride[2]},
                                   {c.pad[0], c.pad[1], c.pad[2]}, {pe[0], pe[1], pe[2]},
                                   {c.dilation[0], c.dilation[1], c.dilation[2]}, c.groups, static_cast<int>(c.act), 0.1f);
    ASSERT_EQ(ref.out.size(), naive::count(os)) << c.label << ": output shape differs from the reference";
    const double terms = double(c.weight[1] * c.weight[2] * c.weight[3] * c.weight[4]);
    std::vector<double> bound(ref.out.size());
    for (std::size_t i = 0; i < bound.size(); ++i) bound[i] = (terms + 2) * kEps32 * ref.abs_sum[i];
    for (auto algorithm : {ops::Conv3dAlgorithm::direct, ops::Conv3dAlgorithm::tiled}) {
      o.algorithm = algorithm;
      ops::fill(ctx(), to, std::numeric_limits<float>::quiet_NaN());  // every output must be written
      ops::conv3d(ctx(), tx, tw, c.bias ? tb : Tensor(), to, o);
      EXPECT_TRUE(all_within(to.download<float>(), ref.out, bound))
          << c.label << (algorithm == ops::Conv3dAlgorithm::direct ? " (direct)" : " (tiled)");
    }
  }
};

TEST_P(Conv3d, VoxNetLayerShapes) {
  // Thesis 4.3.2 / 4.4.1: VoxNet C(32,5,2)-C(32,3,1), LZ1 C(64,7,1), LZ2 C(32,7,1)-C(64,5,1).
  const ConvCase cases[] = {
      {"VoxNet conv1 C(32,5,2)", {1, 1, 32, 32, 32}, {32, 1, 5, 5, 5}, {2, 2, 2}, {0, 0, 0}, {1, 1, 1}, true, Activation::leaky_relu},
      {"VoxNet conv2 C(32,3,1)", {1, 32, 14, 14, 14}, {32, 32, 3, 3, 3}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}, true, Activation::leaky_relu},
      {"LZ1 conv C(64,7,1)", {1, 1, 32, 32, 32}, {64, 1, 7, 7, 7}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}, true, Activation::leaky_relu},
      {"LZ2 conv2 C(64,5,1)", {1, 32, 13, 13, 13}, {64, 32, 5, 5, 5}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}, true, Activation::relu},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Conv3d, BatchStrideDilationPaddingAndOddSizes) {
  const ConvCase cases[] = {
      {"batch 7, VoxNet conv1 on 12^3", {7, 1, 12, 12, 12}, {4, 1, 5, 5, 5}, {2, 2, 2}, {0, 0, 0}, {1, 1, 1}, true, Activation::none},
      {"odd everything", {2, 3, 7, 9, 5}, {5, 3, 4, 3, 2}, {1, 2, 3}, {1, 0, 2}, {2, 1, 1}, true, Activation::leaky_relu},
      {"stride 3", {1, 2, 11, 10, 9}, {3, 2, 3, 3, 3}, {3, 3, 3}, {1, 1, 1}, {1, 1, 1}, false, Activation::none},
      {"dilation 2, padded", {1, 4, 9, 9, 9}, {2, 4, 3, 3, 3}, {1, 1, 1}, {2, 2, 2}, {2, 2, 2}, true, Activation::relu},
      {"1x1x1 kernel", {3, 7, 4, 5, 6}, {8, 7, 1, 1, 1}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}, false, Activation::none},
      {"2D as depth 1", {2, 3, 1, 17, 13}, {6, 3, 1, 3, 3}, {1, 1, 1}, {0, 1, 1}, {1, 1, 1}, true, Activation::none},
      {"kernel = input", {1, 2, 3, 4, 5}, {2, 2, 3, 4, 5}, {1, 1, 1}, {0, 0, 0}, {1, 1, 1}, true, Activation::none},
      {"padding wider than kernel", {1, 1, 2, 2, 2}, {1, 1, 2, 2, 2}, {1, 1, 1}, {3, 3, 3}, {1, 1, 1}, true, Activation::none},
      {"asymmetric padding", {2, 3, 6, 7, 8}, {4, 3, 3, 2, 3}, {1, 2, 1}, {0, 1, 2}, {1, 1, 1}, true, Activation::none,
       std::array<std::uint32_t, 3>{2, 0, 1}},
      {"K = 40 (a partial channel block), rows longer than a tile", {1, 3, 5, 6, 31}, {40, 3, 2, 3, 3}, {1, 1, 1},
       {0, 1, 1}, {1, 1, 1}, true, Activation::leaky_relu},
      {"K = 70 (several channel blocks), batch 7", {7, 2, 4, 5, 9}, {70, 2, 2, 2, 2}, {1, 1, 2}, {1, 0, 0}, {1, 1, 1},
       true, Activation::none},
      {"padding after the input only", {2, 1, 6, 2, 7}, {3, 1, 1, 3, 3}, {1, 2, 2}, {0, 0, 0}, {1, 1, 1}, true,
       Activation::leaky_relu, std::array<std::uint32_t, 3>{2, 2, 0}},
      {"input channels in uneven cache chunks (cpu: 4 + 3)", {2, 7, 7, 8, 9}, {64, 7, 5, 5, 5}, {1, 1, 1}, {0, 1, 0},
       {1, 1, 1}, true, Activation::relu},
      {"2 groups", {2, 4, 5, 6, 7}, {6, 2, 3, 3, 3}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, true, Activation::relu, {}, 2},
      {"depthwise (groups = channels), strided", {1, 5, 9, 8, 7}, {10, 1, 3, 3, 3}, {2, 1, 2}, {1, 1, 1}, {1, 2, 1}, false,
       Activation::none, {}, 5},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Conv3d, WeightHeavyLayersOnSmallMaps) {
  // Over 2^20 weights on at most 256 output positions: the CPU runs these as one GEMM on the
  // weights in place (cnns-fcn's convfc6, scaled down), with padding, batches, groups, strides
  // and dilation.
  const ConvCase cases[] = {
      {"convfc-like 6x6, 128 -> 256 on 9x9, padded, batch 2", {2, 128, 1, 9, 9}, {256, 128, 1, 6, 6}, {1, 1, 1},
       {0, 2, 2}, {1, 1, 1}, true, Activation::relu},
      {"2 groups, strided, dilated, no bias", {1, 128, 3, 6, 6}, {640, 64, 3, 3, 3}, {1, 2, 1}, {1, 1, 0}, {1, 1, 2},
       false, Activation::leaky_relu, {}, 2},
  };
  for (const auto& c : cases) check(c);
}

TEST_P(Conv3d, CpuKernelSetIsTheOneAskedFor) {
  const char* isa = std::getenv("UMWELT_CPU_ISA");
  if (ctx().device().backend != Backend::cpu || !isa) GTEST_SKIP() << "only with UMWELT_CPU_ISA on cpu";
  EXPECT_NE(ctx().device().driver.find(std::string("kernels ") + isa), std::string::npos) << ctx().device().driver;
}

TEST_P(Conv3d, OutputShapesAndBadArguments) {
  ops::Conv3dOptions o;
  o.stride = {2, 2, 2};
  EXPECT_EQ(ops::conv3d_output_shape({1, 1, 32, 32, 32}, {32, 1, 5, 5, 5}, o), (Shape{1, 32, 14, 14, 14}));
  o = {};
  o.padding = {1, 2, 3};
  o.dilation = {1, 2, 1};
  EXPECT_EQ(ops::conv3d_output_shape({2, 3, 5, 6, 7}, {4, 3, 3, 3, 3}, o), (Shape{2, 4, 5, 6, 11}));
  expect_invalid([] { ops::conv3d_output_shape({1, 2, 8, 8, 8}, {4, 3, 3, 3, 3}); });           // channels
  expect_invalid([] { ops::conv3d_output_shape({1, 2, 2, 8, 8}, {4, 2, 3, 3, 3}); });           // kernel > input
  expect_invalid([] { ops::conv3d_output_shape({1, 2, 8, 8}, {4, 2, 3, 3, 3}); });              // rank
  o = {};
  o.padding_end = std::array<std::uint32_t, 3>{0, 1, 2};
  EXPECT_EQ(ops::conv3d_output_shape({1, 1, 4, 4, 4}, {1, 1, 3, 3, 3}, o), (Shape{1, 1, 2, 3, 4}));
  ops::Conv3dOptions bad;
  bad.stride = {0, 1, 1};
  expect_invalid([&] { ops::conv3d_output_shape({1, 2, 8, 8, 8}, {4, 2, 3, 3, 3}, bad); });
  ops::Conv3dOptions grouped;
  grouped.groups = 3;  // 3 does not divide 4 channels
  expect_invalid([&] { ops::conv3d_output_shape({1, 4, 8, 8, 8}, {6, 4, 3, 3, 3}, grouped); });
  grouped.groups = 2;  // weight must then have 2 channels, not 4
  expect_invalid([&] { ops::conv3d_output_shape({1, 4, 8, 8, 8}, {6, 4, 3, 3, 3}, grouped); });
  Tensor x = ctx().tensor(DType::f32, {1, 2, 6, 6, 6}), w = ctx().tensor(DType::f32, {3, 2, 3, 3, 3});
  Tensor wrong_out = ctx().tensor(DType::f32, {1, 3, 4, 4, 5}), wrong_bias = ctx().tensor(DType::f32, {2});
  Tensor out = ctx().tensor(DType::f32, {1, 3, 4, 4, 4});
  expect_invalid([&] { ops::conv3d(ctx(), x, w, Tensor(), wrong_out); });
  expect_invalid([&] { ops::conv3d(ctx(), x, w, wrong_bias, out); });
  expect_invalid([&] { ops::conv3d(ctx(), x.permute({0, 1, 2, 4, 3}), w, Tensor(), out); });
}

UMWELT_INSTANTIATE_BACKENDS(Conv3d);

}  // namespace
}  // namespace umwelt::test
