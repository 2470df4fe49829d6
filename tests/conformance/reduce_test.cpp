// Conformance of the reduce family on every backend.
// Tolerance for sums (docs/KERNELS.md): each pass folds a block with at most
// ITEMS + log2(WG) sequential roundings, so with P passes
//   |sum - exact| <= P * (ITEMS + log2(WG)) * eps * sum|x|.
// Along an axis the fold is sequential: |d| <= len * eps * sum|x|.
// max and argmax are exact; argmax returns the first maximum, a NaN counts
// as the maximum (first NaN wins), and an all -inf input gives index 0.
#include <cmath>
#include <limits>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {
using ops::ReduceOp;

class Reduce : public BackendTest {
 protected:
  // Whole-tensor reductions of x, checked against the reference.
  void check_whole(const std::vector<float>& x, const std::string& label) {
    Tensor in = ctx().tensor(DType::f32, {x.size()});
    in.upload(x);
    Tensor s = ctx().tensor(DType::f32, {1}), m = ctx().tensor(DType::f32, {1});
    Tensor a = ctx().tensor(DType::u32, {1});
    ops::reduce(ctx(), ReduceOp::sum, in, s);
    ops::reduce(ctx(), ReduceOp::max, in, m);
    ops::reduce(ctx(), ReduceOp::argmax, in, a);
    const auto ref = naive::sum(x);
    const double wg = ctx().work_group_size();
    const double block = wg * 16;
    const double passes = x.empty() ? 0 : std::max(1.0, std::ceil(std::log(double(x.size())) / std::log(block)));
    const double bound = passes * (16 + std::log2(wg)) * kEps32 * ref.abs_sum;
    EXPECT_TRUE(all_within(s.download<float>(), {ref.sum}, {bound})) << label << " sum, n=" << x.size();
    EXPECT_TRUE(all_same(m.download<float>(), {naive::max(x)})) << label << " max, n=" << x.size();
    EXPECT_EQ(a.download<std::uint32_t>()[0], naive::argmax(x)) << label << " argmax, n=" << x.size();
  }
};

TEST_P(Reduce, WholeBufferSizes) {
  const std::size_t wg = ctx().work_group_size();
  for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(2), wg - 1, wg, wg + 1, 16 * wg - 1, 16 * wg,
                        16 * wg + 1, std::size_t(65537), std::size_t(1000003)})
    check_whole(random_floats(n, static_cast<std::uint32_t>(n) + 5, -3.f, 3.f), "random");
}

TEST_P(Reduce, WholeBufferEdgeValues) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  check_whole(std::vector<float>(5000, -inf), "all -inf");
  check_whole(std::vector<float>(777, 4.f), "ties");  // argmax: first of equal maxima
  auto x = random_floats(300000, 7);
  x[123456] = 50.f;
  x[200000] = 50.f;
  check_whole(x, "repeated maximum");
  x[250000] = nan;
  x[260000] = nan;
  check_whole(x, "NaN");
  // Cancellation: the bound is relative to sum|x|, not to the (tiny) result.
  std::vector<float> c(100001);
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = (i % 2 ? 1.f : -1.f) * (1.f + float(i % 7));
  check_whole(c, "cancelling");
}

TEST_P(Reduce, RepeatsBitForBit) {
  auto x = random_floats(1 << 20, 99);
  Tensor in = ctx().tensor(DType::f32, {x.size()});
  in.upload(x);
  Tensor s = ctx().tensor(DType::f32, {1});
  ops::reduce(ctx(), ReduceOp::sum, in, s);
  const float first = s.download<float>()[0];
  for (int run = 0; run < 3; ++run) {
    ops::reduce(ctx(), ReduceOp::sum, in, s);
    EXPECT_TRUE(same_float(s.download<float>()[0], first)) << "run " << run;
  }
}

TEST_P(Reduce, EmptyInputGivesIdentity) {
  Tensor in = ctx().tensor(DType::f32, {0});
  Tensor s = ctx().tensor(DType::f32, {1}), a = ctx().tensor(DType::u32, {1});
  ops::reduce(ctx(), ReduceOp::sum, in, s);
  EXPECT_EQ(s.download<float>()[0], 0.f);
  ops::reduce(ctx(), ReduceOp::max, in, s);
  EXPECT_EQ(s.download<float>()[0], -std::numeric_limits<float>::infinity());
  ops::reduce(ctx(), ReduceOp::argmax, in, a);
  EXPECT_EQ(a.download<std::uint32_t>()[0], 0xffffffffu);
}

TEST_P(Reduce, NonContiguousInput) {
  auto x = random_floats(60 * 70, 3);
  Tensor in = ctx().tensor(DType::f32, {60, 70});
  in.upload(x);
  Tensor s = ctx().tensor(DType::f32, {1});
  ops::reduce(ctx(), ReduceOp::sum, in.slice(1, 10, 50).permute({1, 0}), s);
  const auto sub = naive::gather(x, {40, 60}, {1, 70}, 10);
  const auto ref = naive::sum(sub);
  EXPECT_TRUE(all_within(s.download<float>(), {ref.sum}, {(16 + std::log2(ctx().work_group_size())) * kEps32 * ref.abs_sum}));
}

struct AxisCase {
  naive::Dims shape;
  std::size_t axis;
};

TEST_P(Reduce, AlongOneAxis) {
  const std::vector<AxisCase> cases = {{{7, 13, 5}, 0}, {{7, 13, 5}, 1}, {{7, 13, 5}, 2}, {{1, 1}, 0},
                                       {{1000, 3}, 0},  {{3, 1000}, 1},  {{2, 1, 3}, 1},  {{257}, 0},
                                       {{4, 0, 3}, 0}};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const auto& c : cases) {
    auto x = random_floats(naive::count(c.shape), 17, -2.f, 2.f);
    if (x.size() > 20) x[19] = nan;
    Tensor in = ctx().tensor(DType::f32, c.shape);
    in.upload(x);
    Shape os = c.shape;
    os.erase(os.begin() + static_cast<long>(c.axis));
    Tensor vs = ctx().tensor(DType::f32, os), vm = ctx().tensor(DType::f32, os), va = ctx().tensor(DType::u32, os);
    ops::reduce_axis(ctx(), ReduceOp::sum, in, c.axis, vs);
    ops::reduce_axis(ctx(), ReduceOp::max, in, c.axis, vm);
    ops::reduce_axis(ctx(), ReduceOp::argmax, in, c.axis, va);
    std::size_t outer = 1, inner = 1;
    for (std::size_t i = 0; i < c.axis; ++i) outer *= c.shape[i];
    for (std::size_t i = c.axis + 1; i < c.shape.size(); ++i) inner *= c.shape[i];
    const std::size_t len = c.shape[c.axis];
    std::vector<double> ws, bs;
    std::vector<float> wm;
    std::vector<std::uint32_t> wa;
    for (std::size_t o = 0; o < outer; ++o)
      for (std::size_t i = 0; i < inner; ++i) {
        const std::size_t first = o * len * inner + i;
        const auto r = naive::sum(x, first, len, inner);
        ws.push_back(r.sum);
        bs.push_back(double(len) * kEps32 * r.abs_sum);
        wm.push_back(naive::max(x, first, len, inner));
        wa.push_back(len ? naive::argmax(x, first, len, inner) : 0xffffffffu);
      }
    const std::string label = to_string(c.shape) + " axis " + std::to_string(c.axis);
    EXPECT_TRUE(all_within(vs.download<float>(), ws, bs)) << label;
    EXPECT_TRUE(all_same(vm.download<float>(), wm)) << label;
    EXPECT_TRUE(all_equal(va.download<std::uint32_t>(), wa)) << label;
  }
}

TEST_P(Reduce, AxisOfStridedViewIntoOffsetOutput) {
  auto x = random_floats(8 * 9, 5);
  Tensor in = ctx().tensor(DType::f32, {8, 9});
  in.upload(x);
  Buffer out = ctx().alloc(12 * 4);
  ops::fill(ctx(), Tensor(out, DType::f32, {12}), 100.f);
  // Sum over rows of the transpose = sum over columns of x, written from element 2.
  ops::reduce_axis(ctx(), ReduceOp::sum, in.permute({1, 0}), 1, Tensor(out, DType::f32, {9}, 2));
  auto got = out.download_as<float>();
  EXPECT_EQ(got[0], 100.f);
  EXPECT_EQ(got[11], 100.f);
  for (std::size_t col = 0; col < 9; ++col) {
    const auto ref = naive::sum(x, col, 8, 9);  // column `col` of x
    EXPECT_NEAR(got[2 + col], ref.sum, 8 * kEps32 * ref.abs_sum) << "column " << col;
  }
}

TEST_P(Reduce, RejectsBadOutputs) {
  Tensor in = ctx().tensor(DType::f32, {4, 5});
  Tensor wrong_dtype = ctx().tensor(DType::f32, {1}), wrong_shape = ctx().tensor(DType::f32, {4});
  EXPECT_THROW(ops::reduce(ctx(), ReduceOp::argmax, in, wrong_dtype), Error);
  EXPECT_THROW(ops::reduce(ctx(), ReduceOp::sum, in, wrong_shape), Error);
  EXPECT_THROW(ops::reduce_axis(ctx(), ReduceOp::sum, in, 1, ctx().tensor(DType::f32, {5})), Error);
  EXPECT_THROW(ops::reduce_axis(ctx(), ReduceOp::sum, in, 2, ctx().tensor(DType::f32, {4})), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Reduce);

}  // namespace
}  // namespace umwelt::test
