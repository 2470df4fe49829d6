// Conformance of the lrn family on every backend against the naive reference.
// Tolerance (docs/KERNELS.md), with T the window's terms, B the base
// bias + alpha / size * sum and L = log(B):
//   |d| <= (|beta| ((T + 4) eps + 6 eps |L| + 2^-21) + (7 + 5 |beta L|) eps) |out|
// (the sum, the base, a log to 3 ulp or 2^-21 absolute, exp to 3 + 2|x| ulp).
#include <cmath>
#include <cstdio>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"
#include "umwelt/lrn.hpp"

namespace umwelt::test {
namespace {

struct LrnCase {
  const char* label;
  naive::Dims shape;
  ops::LrnOptions options;
};

class Lrn : public BackendTest {
 protected:
  double check(const LrnCase& c) {
    const auto x = random_floats(naive::count(c.shape), 41, -3.f, 3.f);
    Tensor in = ctx().tensor(DType::f32, c.shape), out = ctx().tensor(DType::f32, c.shape);
    in.upload(x);
    ops::lrn(ctx(), in, out, c.options);
    const auto got = out.download<float>();
    std::size_t inner = 1;
    for (std::size_t d = 2; d < c.shape.size(); ++d) inner *= c.shape[d];
    const auto& o = c.options;
    const std::size_t before = o.before.value_or((o.size - 1) / 2);
    const auto ref = naive::lrn(x, c.shape[0], c.shape[1], inner, o.size, before, o.alpha, o.beta, o.bias);
    std::vector<double> bound(x.size());
    double worst = 0;
    const double beta = std::fabs(double(o.beta));
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double L = std::fabs(std::log(ref.base[i]));
      bound[i] = (beta * ((double(ref.terms[i]) + 4) * kEps32 + 6 * kEps32 * L + std::ldexp(1.0, -21)) +
                  (7 + 5 * beta * L) * kEps32) * std::fabs(ref.out[i]);
      if (bound[i] > 0) worst = std::max(worst, std::fabs(got[i] - ref.out[i]) / bound[i]);
    }
    EXPECT_TRUE(all_within(got, ref.out, bound)) << c.label;
    // Deterministic: a second run gives the same bits.
    ops::lrn(ctx(), in, out, c.options);
    EXPECT_TRUE(all_same(out.download<float>(), got)) << c.label << ": a second run differs";
    return worst;
  }
};

ops::LrnOptions opts(std::uint32_t size, float alpha, float beta, float bias, std::optional<std::uint32_t> before = {}) {
  ops::LrnOptions o;
  o.size = size;
  o.alpha = alpha;
  o.beta = beta;
  o.bias = bias;
  o.before = before;
  return o;
}

TEST_P(Lrn, MatchesReference) {
  const std::vector<LrnCase> cases = {
      {"onnx default (size 5, 2-D)", {2, 7, 3, 5}, opts(5, 1e-4f, 0.75f, 1.f)},
      {"strong normalisation", {2, 7, 3, 5}, opts(5, 2.f, 0.75f, 1.f)},
      {"even size, ONNX window", {1, 16, 10}, opts(4, 0.5f, 0.5f, 2.f)},
      {"even size, PyTorch window", {1, 16, 10}, opts(4, 0.5f, 0.5f, 2.f, 2u)},
      {"3-D spatial, window after only", {3, 5, 2, 3, 4}, opts(3, 1.f, 1.25f, 0.5f, 0u)},
      {"size 1", {2, 4, 6}, opts(1, 1.f, 0.75f, 1.f)},
      {"window wider than the channels", {2, 3, 4}, opts(9, 1.f, 0.75f, 1.f)},
      {"one channel, no spatial dims", {5, 1}, opts(3, 1.f, 0.75f, 1.f)},
      {"negative beta", {1, 6, 7}, opts(3, 1.f, -0.5f, 1.f)},
      {"many elements", {1, 64, 40, 40}, opts(5, 1e-2f, 0.75f, 1.f)},
  };
  double worst = 0;
  for (const auto& c : cases) worst = std::max(worst, check(c));
  std::printf("[ measured ] %s lrn: worst |d| / bound = %.3f\n", GetParam().name.c_str(), worst);
}

TEST_P(Lrn, EmptyInputIsANoOp) {
  Tensor in = ctx().tensor(DType::f32, {0, 3, 4}), out = ctx().tensor(DType::f32, {0, 3, 4});
  ops::lrn(ctx(), in, out).wait();
}

TEST_P(Lrn, RejectsBadArguments) {
  Tensor in = ctx().tensor(DType::f32, {1, 4, 3}), out = ctx().tensor(DType::f32, {1, 4, 3});
  expect_invalid([&] { ops::lrn(ctx(), in, out, opts(0, 1.f, 0.75f, 1.f)); }, "size 0");
  expect_invalid([&] { ops::lrn(ctx(), in, out, opts(3, 1.f, 0.75f, 1.f, 3u)); }, "before 3");
  expect_invalid([&] { ops::lrn(ctx(), in, out, opts(3, -1.f, 0.75f, 1.f)); }, "alpha");
  expect_invalid([&] { ops::lrn(ctx(), in, out, opts(3, 1.f, 0.75f, 0.f)); }, "bias");
  expect_invalid([&] { ops::lrn(ctx(), in, out, opts(3, 1.f, NAN, 1.f)); }, "beta");
  expect_invalid([&] { ops::lrn(ctx(), in, in); }, "overlaps");
  expect_invalid([&] { ops::lrn(ctx(), in, ctx().tensor(DType::f32, {1, 4, 4})); }, "out");
  expect_invalid([&] { ops::lrn(ctx(), in.reshape({12}), out.reshape({12})); }, "[N, C, ...]");
  expect_invalid([&] { ops::lrn(ctx(), in.permute({0, 2, 1}), out.reshape({1, 3, 4})); }, "contiguous");
  expect_invalid([&] { ops::lrn(ctx(), ctx().tensor(DType::u32, {1, 4, 3}), out); }, "dtype");
}

UMWELT_INSTANTIATE_BACKENDS(Lrn);

}  // namespace
}  // namespace umwelt::test
