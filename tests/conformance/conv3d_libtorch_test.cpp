// Parity of ops::conv3d with libtorch's torch::conv3d on every backend, on seeded
// random shapes: strides 1-3, dilations 1-2, padding, odd sizes, batch 1 and 7,
// with and without bias and fused activations, grouped (3 groups) and with asymmetric
// padding (padding_end independent of padding).
//
// Tolerance (docs/KERNELS.md, conv3d): each output sums T = C/groups*kD*kH*kW
// products plus the bias, so |d| <= (T + 2) * eps * (sum|w x| + |b|). We check
// umwelt against libtorch in f64 (near exact) with that bound, and against
// libtorch in f32 (its own GEMM/oneDNN summation order) with twice the bound,
// since both are within it of the exact value. sum|w x| + |b| is itself
// conv3d(|x|, |w|, |b|), computed by libtorch in f64.
//
// Without libtorch the tests skip, and fail under UMWELT_REQUIRE_PEERS=1 (CI).
#include <random>

#include "support/backends.hpp"
#include "support/compare.hpp"

#if UMWELT_HAVE_LIBTORCH
#include <torch/types.h>
#endif

namespace umwelt::test {
namespace {
using ops::Activation;

struct Case {
  Shape input, weight;
  ops::Conv3dOptions options;
  bool bias = true;
  std::string describe() const {
    const auto& o = options;
    auto a3 = [](const std::array<std::uint32_t, 3>& v) {
      return std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]);
    };
    return "input " + to_string(input) + " weight " + to_string(weight) + " stride " + a3(o.stride) + " pad " +
           a3(o.padding) + (o.padding_end ? " pad_end " + a3(*o.padding_end) : "") + " dilation " + a3(o.dilation) +
           " groups " + std::to_string(o.groups) + " act " + std::to_string(int(o.activation)) +
           (bias ? " bias" : " no bias");
  }
};

// One random case whose output is not empty. Sizes stay small so that lavapipe
// and PoCL, which run the direct kernel, take well under a second per case.
Case random_case(std::mt19937& gen, std::uint32_t batch, std::uint32_t groups, bool asymmetric) {
  auto pick = [&](std::uint32_t lo, std::uint32_t hi) { return std::uniform_int_distribution<std::uint32_t>(lo, hi)(gen); };
  for (;;) {
    Case c;
    const std::uint32_t cpg = pick(1, 4), kpg = pick(1, 4);  // channels per group
    c.input = {batch, cpg * groups, pick(1, 11), pick(1, 12), pick(1, 13)};
    c.weight = {kpg * groups, cpg, pick(1, 4), pick(1, 4), pick(1, 4)};
    auto& o = c.options;
    o.groups = groups;
    std::array<std::uint32_t, 3> end{};
    bool fits = true;
    for (int a = 0; a < 3; ++a) {
      o.stride[a] = pick(1, 3);
      o.dilation[a] = pick(1, 2);
      o.padding[a] = pick(0, 2);
      end[a] = asymmetric ? pick(0, 2) : o.padding[a];
      const std::int64_t span = std::int64_t(o.dilation[a]) * (c.weight[2 + a] - 1) + 1;
      fits = fits && std::int64_t(c.input[2 + a]) + o.padding[a] + end[a] >= span;
    }
    if (asymmetric) o.padding_end = end;
    const std::uint32_t act = pick(0, 2);
    o.activation = static_cast<Activation>(act);
    o.slope = 0.1f;
    c.bias = pick(0, 3) != 0;
    if (fits) return c;
  }
}

#if UMWELT_HAVE_LIBTORCH
torch::Tensor to_torch(const std::vector<float>& v, const Shape& s) {
  std::vector<std::int64_t> sizes(s.begin(), s.end());
  return torch::from_blob(const_cast<float*>(v.data()), sizes, torch::kFloat32).clone();
}

// libtorch's conv3d with umwelt's options: asymmetric padding becomes an explicit
// zero pad (torch's conv3d only pads symmetrically), the activation follows.
torch::Tensor torch_conv(torch::Tensor x, torch::Tensor w, const c10::optional<torch::Tensor>& b,
                         const ops::Conv3dOptions& o) {
  const auto& p = o.padding;
  const auto e = o.padding_end.value_or(o.padding);
  // F.pad order: last axis first (w, h, d), each (before, after).
  x = torch::constant_pad_nd(x, {p[2], e[2], p[1], e[1], p[0], e[0]}, 0);
  const std::vector<std::int64_t> stride(o.stride.begin(), o.stride.end()), dilation(o.dilation.begin(), o.dilation.end());
  const std::vector<std::int64_t> no_padding{0, 0, 0};
  torch::Tensor y = torch::conv3d(x, w, b, stride, no_padding, dilation, std::int64_t(o.groups));
  if (o.activation == Activation::relu) y = torch::relu(y);
  if (o.activation == Activation::leaky_relu) y = torch::leaky_relu(y, o.slope);
  return y;
}

std::vector<double> to_doubles(const torch::Tensor& t) {
  torch::Tensor d = t.to(torch::kFloat64).contiguous();
  return std::vector<double>(d.data_ptr<double>(), d.data_ptr<double>() + d.numel());
}
#endif

class Conv3dLibtorch : public BackendTest {
 protected:
  void SetUp() override {
#if !UMWELT_HAVE_LIBTORCH
    if (peers_required()) FAIL() << "UMWELT_REQUIRE_PEERS=1 but this build has no libtorch (install libtorch-dev)";
    GTEST_SKIP() << "libtorch not found at configure time (install libtorch-dev)";
#endif
  }

  // Compares one case on this backend with libtorch.
  void check(const Case& c, std::uint32_t seed) {
#if UMWELT_HAVE_LIBTORCH
    torch::NoGradGuard no_grad;
    const Shape os = ops::conv3d_output_shape(c.input, c.weight, c.options);
    std::size_t nx = 1, nw = 1;
    for (auto v : c.input) nx *= v;
    for (auto v : c.weight) nw *= v;
    const auto x = random_floats(nx, seed, -1.f, 1.f), w = random_floats(nw, seed + 1, -0.5f, 0.5f);
    const auto b = random_floats(c.weight[0], seed + 2, -0.5f, 0.5f);

    Tensor tx = ctx().tensor(DType::f32, c.input), tw = ctx().tensor(DType::f32, c.weight);
    Tensor tb = ctx().tensor(DType::f32, {c.weight[0]}), to = ctx().tensor(DType::f32, os);
    tx.upload(x);
    tw.upload(w);
    tb.upload(b);
    ops::conv3d(ctx(), tx, tw, c.bias ? tb : Tensor(), to, c.options);
    const auto got = to.download<float>();

    const torch::Tensor px = to_torch(x, c.input), pw = to_torch(w, c.weight), pb = to_torch(b, {c.weight[0]});
    auto bias_of = [&](const torch::Tensor& t) { return c.bias ? c10::optional<torch::Tensor>(t) : c10::nullopt; };
    const torch::Tensor want32 = torch_conv(px, pw, bias_of(pb), c.options);
    const torch::Tensor want64 =
        torch_conv(px.to(torch::kFloat64), pw.to(torch::kFloat64), bias_of(pb.to(torch::kFloat64)), c.options);
    ops::Conv3dOptions plain = c.options;
    plain.activation = Activation::none;
    const torch::Tensor abs_sum =
        torch_conv(px.to(torch::kFloat64).abs(), pw.to(torch::kFloat64).abs(), bias_of(pb.to(torch::kFloat64).abs()), plain);
    ASSERT_EQ(std::vector<std::int64_t>(os.begin(), os.end()), want64.sizes().vec())
        << c.describe() << ": umwelt's output shape differs from libtorch's";

    const double terms = double(c.weight[1]) * c.weight[2] * c.weight[3] * c.weight[4];
    std::vector<double> bound = to_doubles(abs_sum), bound2(bound.size());
    for (std::size_t i = 0; i < bound.size(); ++i) {
      bound[i] *= (terms + 2) * kEps32;
      bound2[i] = 2 * bound[i];
    }
    EXPECT_TRUE(all_within(got, to_doubles(want64), bound)) << c.describe() << " vs libtorch f64";
    EXPECT_TRUE(all_within(got, to_doubles(want32), bound2)) << c.describe() << " vs libtorch f32";
#else
    (void)c;
    (void)seed;
#endif
  }

  void check_random(std::uint32_t seed, int count, std::uint32_t groups, bool asymmetric) {
    std::mt19937 gen(seed);
    for (int i = 0; i < count; ++i) {
      const Case c = random_case(gen, i % 2 ? 7 : 1, groups, asymmetric);
      SCOPED_TRACE("case " + std::to_string(i) + ": " + c.describe());
      check(c, seed * 100 + std::uint32_t(i) * 3);
      if (HasFatalFailure()) return;
    }
  }
};

TEST_P(Conv3dLibtorch, RandomShapes) { check_random(11, 24, 1, false); }

TEST_P(Conv3dLibtorch, VoxNetLayerShapes) {
  // Thesis 4.3.2 / 4.4.1: the first conv of each network on a 32^3 input, and the
  // second ones on the activations they receive; batch 1 (sizes for the slow devices).
  auto layer = [](Shape in, Shape w, std::uint32_t stride) {
    Case c{in, w, {}, true};
    c.options.stride = {stride, stride, stride};
    c.options.activation = Activation::leaky_relu;
    c.options.slope = 0.1f;
    return c;
  };
  const Case cases[] = {
      layer({1, 1, 32, 32, 32}, {32, 1, 5, 5, 5}, 2),    // VoxNet C(32,5,2)
      layer({1, 32, 14, 14, 14}, {32, 32, 3, 3, 3}, 1),  // VoxNet C(32,3,1)
      layer({1, 1, 32, 32, 32}, {64, 1, 7, 7, 7}, 1),    // LZ1 C(64,7,1)
      layer({1, 32, 13, 13, 13}, {64, 32, 5, 5, 5}, 1),  // LZ2 C(64,5,1)
  };
  std::uint32_t seed = 500;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.describe());
    check(c, seed += 7);
  }
}

// Grouped and asymmetrically padded convolutions, once ops::conv3d implements them:
// until then conv3d_output_shape rejects groups > 1 / ignores padding_end, and the
// tests say so and skip.
TEST_P(Conv3dLibtorch, GroupedRandomShapes) {
  ops::Conv3dOptions g;
  g.groups = 2;
  try {
    ops::conv3d_output_shape({1, 4, 4, 4, 4}, {2, 2, 3, 3, 3}, g);
  } catch (const Error& e) {
    GTEST_SKIP() << "ops::conv3d has no groups yet: " << e.what();
  }
  check_random(23, 16, 3, false);
}

TEST_P(Conv3dLibtorch, AsymmetricPaddingRandomShapes) {
  ops::Conv3dOptions a;
  a.padding_end = std::array<std::uint32_t, 3>{2, 0, 0};
  if (ops::conv3d_output_shape({1, 1, 4, 4, 4}, {1, 1, 3, 3, 3}, a)[2] != 4)
    GTEST_SKIP() << "ops::conv3d ignores padding_end yet";
  check_random(37, 16, 1, true);
}

UMWELT_INSTANTIATE_BACKENDS(Conv3dLibtorch);

}  // namespace
}  // namespace umwelt::test
