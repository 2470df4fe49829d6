// Conformance of the softmax family (softmax, log-softmax) on every backend
// against the naive double-precision reference, with the bound of
// docs/KERNELS.md; and argmax over channels (reduce_axis), which the networks
// use after a softmax.
#include <cmath>
#include <limits>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class Softmax : public BackendTest {
 protected:
  // Roundings on the path of each line's sum: len in order for short lines,
  // ceil(len / WG) + log2(WG) for long ones (work-group per line).
  double sum_steps(std::size_t len) {
    const double wg = ctx().work_group_size();
    return double(len) > 2 * wg ? std::ceil(double(len) / wg) + std::log2(wg) : double(len);
  }

  // The documented bound for one element, from the reference line: t = x - max,
  // R(t) = (6 + 5|t|) eps is the error of exp(t) (3 + 2|t| ulp, GLSL's floor)
  // including the rounding of x - max; Rbar the y-weighted mean of R on the line.
  std::vector<double> bounds(const naive::SoftmaxRef& ref, std::size_t outer, std::size_t len, std::size_t inner,
                             bool log_out) {
    std::vector<double> b(ref.out.size(), 0.0);
    const double k = sum_steps(len);
    for (std::size_t o = 0; o < outer; ++o)
      for (std::size_t i = 0; i < inner; ++i) {
        auto at = [&](std::size_t j) { return (o * len + j) * inner + i; };
        double rbar = 0;
        for (std::size_t j = 0; j < len; ++j)
          if (std::isfinite(ref.t[at(j)])) rbar += std::exp(ref.t[at(j)] - ref.log_sum[at(j)]) * (6 + 5 * std::fabs(ref.t[at(j)])) * kEps32;
        for (std::size_t j = 0; j < len; ++j) {
          const double t = ref.t[at(j)], y = ref.out[at(j)];
          if (!std::isfinite(t)) continue;  // -inf in, exact 0 (or -inf) out
          if (log_out)
            b[at(j)] = kEps32 * (std::fabs(t) + std::fabs(y) + k + 8 + 6 * std::fabs(ref.log_sum[at(j)])) + rbar;
          else
            b[at(j)] = y * ((6 + 5 * std::fabs(t)) * kEps32 + rbar + (k + 5) * kEps32) + 1e-37;  // + flushed denormals
        }
      }
    return b;
  }

  void check(const naive::Dims& shape, std::size_t axis, const std::vector<float>& x, const char* label) {
    std::size_t outer = 1, inner = 1;
    for (std::size_t i = 0; i < axis; ++i) outer *= shape[i];
    for (std::size_t i = axis + 1; i < shape.size(); ++i) inner *= shape[i];
    const std::size_t len = shape[axis];
    Tensor tx = ctx().tensor(DType::f32, shape), ty = ctx().tensor(DType::f32, shape);
    tx.upload(x);
    for (bool log_out : {false, true}) {
      ops::softmax(ctx(), tx, ty, axis, log_out);
      const auto ref = naive::softmax(x, outer, len, inner, log_out);
      EXPECT_TRUE(all_within(ty.download<float>(), ref.out, bounds(ref, outer, len, inner, log_out)))
          << label << " " << to_string(shape) << " axis " << axis << (log_out ? " log_softmax" : " softmax");
    }
  }
};

TEST_P(Softmax, ClassScoresAndVoxelChannels) {
  struct Case {
    naive::Dims shape;
    std::size_t axis;
  };
  const Case cases[] = {
      {{1, 2}, 1},              // VoxNet / LZ: two classes
      {{7, 10}, 1},             // a batch of 10-class scores
      {{3, 1}, 1},              // one class: 1 (log 0)
      {{2, 4, 6, 7, 5}, 1},     // per-voxel channels, [N, K, D, H, W]
      {{5, 3, 9}, 2},           // last axis
      {{6, 3, 4}, 0},           // first axis
      {{4, 700}, 1},            // rows long enough for a work-group per line
      {{2, 1500, 3}, 1},        // long lines with inner > 1
      {{257}, 0},               // between the two regimes on some devices
  };
  for (const auto& c : cases) check(c.shape, c.axis, random_floats(naive::count(c.shape), 61, -10.f, 10.f), "random");
}

TEST_P(Softmax, FlattenedLongLines) {
  // ONNX's pre-opset-13 semantics: the trailing dims merged into one line.
  const naive::Dims shape = {2, 500003};
  check(shape, 1, random_floats(naive::count(shape), 62, -20.f, 20.f), "flattened");
  const naive::Dims single = {1, 1000000};
  check(single, 1, random_floats(naive::count(single), 63, -5.f, 5.f), "one line of 1e6");
}

TEST_P(Softmax, StableForLargeValuesAndSpecialInputs) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  // Lines of 4: huge values (exp would overflow without subtracting the max),
  // -inf entries, a NaN, +inf, and all -inf.
  const std::vector<float> x = {1000.f, 1000.f, -1000.f, 999.f,  //
                                -1e38f, 2e38f, 0.f, 1.f,         //
                                -inf, 2.f, -inf, 2.f,            //
                                1.f, nan, 3.f, 4.f,              //
                                1.f, inf, 3.f, 4.f,              //
                                -inf, -inf, -inf, -inf,          //
                                88.f, -88.f, 0.f, -100.f};
  check({7, 4}, 1, x, "special");
  // The same lines as a long wide line's worth (the work-group path): repeat each value.
  std::vector<float> wide;
  for (std::size_t line = 0; line < 7; ++line)
    for (std::size_t j = 0; j < 1200; ++j) wide.push_back(x[line * 4 + j % 4]);
  check({7, 1200}, 1, wide, "special, long lines");
  // Exact expectations: two equal maxima split evenly; -inf gets exactly 0 / -inf.
  Tensor t = ctx().tensor(DType::f32, {1, 4}), y = ctx().tensor(DType::f32, {1, 4});
  t.upload(std::vector<float>{-inf, 2.f, -inf, 2.f});
  ops::softmax(ctx(), t, y, 1);
  auto got = y.download<float>();
  EXPECT_EQ(got[0], 0.f);
  EXPECT_EQ(got[2], 0.f);
  EXPECT_NEAR(got[1], 0.5f, 1e-6f);
  ops::softmax(ctx(), t, y, 1, true);
  got = y.download<float>();
  EXPECT_EQ(got[0], -inf);
  EXPECT_NEAR(got[1], -std::log(2.f), 1e-6f);
}

TEST_P(Softmax, InPlace) {
  const naive::Dims shape = {3, 5, 4};
  auto x = random_floats(naive::count(shape), 64);
  Tensor t = ctx().tensor(DType::f32, shape);
  t.upload(x);
  ops::softmax(ctx(), t, t, 1);
  const auto ref = naive::softmax(x, 3, 5, 4, false);
  EXPECT_TRUE(all_within(t.download<float>(), ref.out, bounds(ref, 3, 5, 4, false)));
  auto w = random_floats(3 * 2000, 65);
  Tensor tw = ctx().tensor(DType::f32, {3, 2000});
  tw.upload(w);
  ops::softmax(ctx(), tw, tw, 1, true);
  const auto refw = naive::softmax(w, 3, 2000, 1, true);
  EXPECT_TRUE(all_within(tw.download<float>(), refw.out, bounds(refw, 3, 2000, 1, true)));
}

TEST_P(Softmax, RejectsBadArguments) {
  auto expect_invalid = [](auto&& f, const char* needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected one mentioning `" << needle << "`";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Tensor a = ctx().tensor(DType::f32, {3, 4}), b = ctx().tensor(DType::f32, {4, 3}), i = ctx().tensor(DType::i32, {3, 4});
  expect_invalid([&] { ops::softmax(ctx(), a, b, 1); }, "in's shape");
  expect_invalid([&] { ops::softmax(ctx(), a, a, 2); }, "axis 2");
  expect_invalid([&] { ops::softmax(ctx(), i, a, 1); }, "dtype");
  expect_invalid([&] { ops::softmax(ctx(), b.permute({1, 0}), a, 1); }, "contiguous");
  // Empty tensors are a no-op, not an error.
  Tensor e = ctx().tensor(DType::f32, {0, 4});
  EXPECT_NO_THROW(ops::softmax(ctx(), e, e, 1).wait());
}

// Argmax over channels is reduce_axis(argmax): for [N, K] scores and for
// [N, K, D, H, W] per-voxel scores, the first maximal class, a NaN winning.
TEST_P(Softmax, ArgmaxOverChannels) {
  const std::vector<naive::Dims> shapes = {{7, 2}, {5, 10}, {2, 4, 6, 7, 5}, {1, 2, 32, 32, 32}};
  for (const auto& s : shapes) {
    auto x = random_floats(naive::count(s), 66, -2.f, 2.f);
    for (std::size_t i = 0; i < x.size(); i += 7) x[i] = std::round(x[i]);  // ties between classes
    x[3] = std::numeric_limits<float>::quiet_NaN();
    const std::size_t n = s[0], k = s[1], inner = naive::count(s) / (n * k);
    Tensor tx = ctx().tensor(DType::f32, s);
    tx.upload(x);
    Shape os = s;
    os.erase(os.begin() + 1);
    Tensor idx = ctx().tensor(DType::u32, os);
    ops::reduce_axis(ctx(), ops::ReduceOp::argmax, tx, 1, idx);
    std::vector<std::uint32_t> want(n * inner);
    for (std::size_t b = 0; b < n; ++b)
      for (std::size_t i = 0; i < inner; ++i) want[b * inner + i] = naive::argmax(x, b * k * inner + i, k, inner);
    EXPECT_TRUE(all_equal(idx.download<std::uint32_t>(), want)) << to_string(s);
  }
}

UMWELT_INSTANTIATE_BACKENDS(Softmax);

}  // namespace
}  // namespace umwelt::test
