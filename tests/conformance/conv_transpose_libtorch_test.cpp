// Parity of ops::conv_transpose with libtorch's torch::conv_transpose2d / 3d on
// every backend, on seeded random shapes: strides 1-3, dilations 1-2, padding,
// output_padding (below stride or dilation, as torch requires), groups 1-3,
// batch 1 and 3, with and without bias and fused activations.
//
// Tolerance (docs/KERNELS.md, conv_transpose): each output sums at most
// T = C/groups*kD*kH*kW products plus the bias, so |d| <= (T + 2) * eps *
// (sum|w x| + |b|). Against libtorch in f64 with that bound, against libtorch in
// f32 with twice it (both are within the bound of the exact value). sum|w x| + |b|
// is the same transposed convolution of |x|, |w|, |b| in f64.
//
// Without libtorch the tests skip, and fail under UMWELT_REQUIRE_PEERS=1 (CI).
#include <random>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/conv_transpose.hpp"

#if UMWELT_HAVE_LIBTORCH
#include <torch/types.h>
#endif

namespace umwelt::test {
namespace {
using ops::Activation;

struct Case {
  int dims;  // 2 or 3 spatial dims (2: depth 1 here, 4-D tensors for torch)
  Shape input, weight;
  ops::ConvTransposeOptions options;
  bool bias = true;
  std::string describe() const {
    const auto& o = options;
    auto a3 = [](const std::array<std::uint32_t, 3>& v) {
      return std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]);
    };
    return std::to_string(dims) + "-D input " + to_string(input) + " weight " + to_string(weight) + " stride " +
           a3(o.stride) + " pad " + a3(o.padding) + " output_padding " + a3(o.output_padding) + " dilation " +
           a3(o.dilation) + " groups " + std::to_string(o.groups) + " act " + std::to_string(int(o.activation)) +
           (bias ? " bias" : " no bias");
  }
};

Case random_case(std::mt19937& gen, int dims, std::uint32_t batch) {
  auto pick = [&](std::uint32_t lo, std::uint32_t hi) { return std::uniform_int_distribution<std::uint32_t>(lo, hi)(gen); };
  for (;;) {
    Case c;
    c.dims = dims;
    const std::uint32_t groups = pick(1, 3), cpg = pick(1, 3), kpg = pick(1, 3);
    c.input = {batch, cpg * groups, dims == 3 ? pick(1, 5) : 1, pick(1, 8), pick(1, 9)};
    c.weight = {cpg * groups, kpg, dims == 3 ? pick(1, 4) : 1, pick(1, 4), pick(1, 5)};
    auto& o = c.options;
    o.groups = groups;
    bool fits = true;
    for (int a = 3 - dims; a < 3; ++a) {
      o.stride[a] = pick(1, 3);
      o.dilation[a] = pick(1, 2);
      o.padding[a] = pick(0, 2);
      o.output_padding[a] = pick(0, std::max(o.stride[a], o.dilation[a]) - 1);
      const std::int64_t full = (std::int64_t(c.input[2 + a]) - 1) * o.stride[a] +
                                std::int64_t(o.dilation[a]) * (c.weight[2 + a] - 1) + 1 + o.output_padding[a];
      fits = fits && full > 2 * std::int64_t(o.padding[a]);
    }
    o.activation = static_cast<Activation>(pick(0, 2));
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

torch::Tensor torch_conv_transpose(const Case& c, torch::Tensor x, torch::Tensor w,
                                   const c10::optional<torch::Tensor>& b, bool activation) {
  const auto& o = c.options;
  auto take = [&](const std::array<std::uint32_t, 3>& v) {
    return std::vector<std::int64_t>(v.begin() + (3 - c.dims), v.end());
  };
  torch::Tensor y;
  if (c.dims == 2)
    y = torch::conv_transpose2d(x.squeeze(2), w.squeeze(2), b, take(o.stride), take(o.padding), take(o.output_padding),
                                std::int64_t(o.groups), take(o.dilation))
            .unsqueeze(2);
  else
    y = torch::conv_transpose3d(x, w, b, take(o.stride), take(o.padding), take(o.output_padding),
                                std::int64_t(o.groups), take(o.dilation));
  if (activation && o.activation == Activation::relu) y = torch::relu(y);
  if (activation && o.activation == Activation::leaky_relu) y = torch::leaky_relu(y, o.slope);
  return y;
}

std::vector<double> to_doubles(const torch::Tensor& t) {
  torch::Tensor d = t.to(torch::kFloat64).contiguous();
  return std::vector<double>(d.data_ptr<double>(), d.data_ptr<double>() + d.numel());
}
#endif

class ConvTransposeLibtorch : public BackendTest {
 protected:
  void SetUp() override {
#if !UMWELT_HAVE_LIBTORCH
    if (peers_required()) FAIL() << "UMWELT_REQUIRE_PEERS=1 but this build has no libtorch (install libtorch-dev)";
    GTEST_SKIP() << "libtorch not found at configure time (install libtorch-dev)";
#endif
  }

  void check(const Case& c, std::uint32_t seed) {
#if UMWELT_HAVE_LIBTORCH
    torch::NoGradGuard no_grad;
    const Shape os = ops::conv_transpose_output_shape(c.input, c.weight, c.options);
    std::size_t nx = 1, nw = 1;
    for (auto v : c.input) nx *= v;
    for (auto v : c.weight) nw *= v;
    const std::size_t k = os[1];
    const auto x = random_floats(nx, seed, -1.f, 1.f), w = random_floats(nw, seed + 1, -0.5f, 0.5f);
    const auto b = random_floats(k, seed + 2, -0.5f, 0.5f);

    Tensor tx = ctx().tensor(DType::f32, c.input), tw = ctx().tensor(DType::f32, c.weight);
    Tensor tb = ctx().tensor(DType::f32, {k}), to = ctx().tensor(DType::f32, os);
    tx.upload(x);
    tw.upload(w);
    tb.upload(b);
    ops::conv_transpose(ctx(), tx, tw, c.bias ? tb : Tensor(), to, c.options);
    const auto got = to.download<float>();

    const torch::Tensor px = to_torch(x, c.input), pw = to_torch(w, c.weight), pb = to_torch(b, {k});
    auto bias_of = [&](const torch::Tensor& t) { return c.bias ? c10::optional<torch::Tensor>(t) : c10::nullopt; };
    const auto f64 = torch::kFloat64;
    const torch::Tensor want32 = torch_conv_transpose(c, px, pw, bias_of(pb), true);
    const torch::Tensor want64 = torch_conv_transpose(c, px.to(f64), pw.to(f64), bias_of(pb.to(f64)), true);
    const torch::Tensor abs_sum =
        torch_conv_transpose(c, px.to(f64).abs(), pw.to(f64).abs(), bias_of(pb.to(f64).abs()), false);
    ASSERT_EQ(std::vector<std::int64_t>(os.begin(), os.end()), want64.sizes().vec())
        << c.describe() << ": umwelt's output shape differs from libtorch's";
    const double terms = double(c.input[1] / c.options.groups) * c.weight[2] * c.weight[3] * c.weight[4];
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

  void check_random(std::uint32_t seed, int count, int dims) {
    std::mt19937 gen(seed);
    for (int i = 0; i < count; ++i) {
      const Case c = random_case(gen, dims, i % 2 ? 3 : 1);
      SCOPED_TRACE("case " + std::to_string(i) + ": " + c.describe());
      check(c, seed * 100 + std::uint32_t(i) * 3);
      if (HasFatalFailure()) return;
    }
  }
};

TEST_P(ConvTransposeLibtorch, RandomShapes2d) { check_random(41, 24, 2); }
TEST_P(ConvTransposeLibtorch, RandomShapes3d) { check_random(43, 16, 3); }

UMWELT_INSTANTIATE_BACKENDS(ConvTransposeLibtorch);

}  // namespace
}  // namespace umwelt::test
