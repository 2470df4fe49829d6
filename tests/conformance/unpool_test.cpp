// Conformance of the unpool family (maxpool3d_indices, max_unpool3d) on every
// backend against the naive reference. Both are exact (docs/KERNELS.md): the
// values bit for bit, the indices equal; the tie rule (first maximum), the NaN
// rule (the last NaN of a window) and unpooling's collision rule (the last
// input wins) are checked on data built to hit them.
#include <cmath>
#include <limits>
#include <random>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"
#include "support/errors.hpp"
#include "umwelt/unpool.hpp"

namespace umwelt::test {
namespace {

using A3 = std::array<std::uint32_t, 3>;
constexpr A3 k1{1, 1, 1}, k2{2, 2, 2}, z{0, 0, 0};
const float kNan = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

struct PoolCase {
  const char* label;
  naive::Dims input;
  A3 kernel, stride, pad, pad_end, dilation;
  bool ceil_mode;
};

naive::Dims dims(const A3& a) { return {a[0], a[1], a[2]}; }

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

// Values drawn from a few levels, so windows hold ties.
std::vector<float> levels(std::size_t n, std::uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, count - 1);
  std::vector<float> x(n);
  for (auto& v : x) v = float(pick(rng)) - 1.f;
  return x;
}

class Unpool : public BackendTest {
 protected:
  // maxpool3d_indices in both index orders against the reference; returns the
  // row-major result for the unpooling checks.
  naive::PoolIndicesRef check_pool(const PoolCase& c, const std::vector<float>& x) {
    const ops::Pool3dOptions o = options(c);
    const Shape os = ops::pool3d_output_shape(c.input, o);
    Tensor tx = ctx().tensor(DType::f32, c.input), to = ctx().tensor(DType::f32, os), ti = ctx().tensor(DType::u32, os);
    tx.upload(x);
    naive::PoolIndicesRef row;
    for (bool column : {false, true}) {
      ops::maxpool3d_indices(ctx(), tx, to, ti, o, column ? ops::IndexOrder::column_major : ops::IndexOrder::row_major);
      const auto ref = naive::maxpool_indices(x, c.input, dims(c.kernel), dims(c.stride), dims(c.pad),
                                              dims(c.pad_end), dims(c.dilation), c.ceil_mode, column);
      EXPECT_EQ(naive::Dims(os), ref.shape) << c.label;
      EXPECT_TRUE(all_same(to.download<float>(), ref.out)) << c.label << (column ? " column-major" : "") << " values";
      EXPECT_TRUE(all_equal(ti.download<std::uint32_t>(), ref.idx)) << c.label << (column ? " column-major" : "")
                                                                     << " indices";
      if (!column) row = ref;
    }
    return row;
  }

  // max_unpool3d of (x, idx) into `out_shape` against the reference.
  void check_unpool(const std::vector<float>& x, const std::vector<std::uint32_t>& idx, const Shape& in_shape,
                    const Shape& out_shape, const char* label) {
    Tensor tx = ctx().tensor(DType::f32, in_shape), ti = ctx().tensor(DType::u32, in_shape);
    Tensor to = ctx().tensor(DType::f32, out_shape);
    tx.upload(x);
    ti.upload(idx);
    ops::fill(ctx(), to, 7.0);  // stale data must not survive
    ops::max_unpool3d(ctx(), tx, ti, to);
    EXPECT_TRUE(all_same(to.download<float>(), naive::max_unpool(x, idx, naive::count(out_shape)))) << label;
  }
};

TEST_P(Unpool, MaxPoolIndicesGeometries) {
  const PoolCase cases[] = {
      {"2x2 stride 2", {2, 3, 4, 6, 8}, k2, k2, z, z, k1, false},
      {"overlapping 3^3 stride 1", {1, 2, 5, 6, 7}, {3, 3, 3}, k1, z, z, k1, false},
      {"stride 2 kernel 3 padded", {2, 2, 7, 8, 7}, {3, 3, 3}, k2, k1, k1, k1, false},
      {"dilation 2 with padding, ceil", {1, 2, 9, 8, 7}, {3, 3, 2}, {2, 2, 3}, k1, k1, {2, 1, 2}, true},
      {"asymmetric padding", {2, 1, 6, 7, 5}, {3, 3, 3}, {2, 1, 2}, {0, 1, 2}, {2, 0, 1}, k1, false},
      {"ceil mode, last window clipped", {1, 3, 7, 7, 7}, k2, k2, z, z, k1, true},
      {"2-D as [N, C, 1, H, W]", {3, 2, 1, 11, 13}, {1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1}, k1, true},
      {"1-D as [N, C, 1, 1, W]", {2, 3, 1, 1, 40}, {1, 1, 4}, {1, 1, 3}, {0, 0, 2}, {0, 0, 1}, k1, false},
      {"window wider than the input with padding", {1, 1, 1, 2, 2}, {1, 3, 3}, k1, {0, 1, 1}, {0, 1, 1}, k1, false},
  };
  std::uint32_t seed = 1;
  for (const auto& c : cases) {
    check_pool(c, random_floats(naive::count(c.input), seed++, -5.f, 5.f));
    check_pool(c, levels(naive::count(c.input), seed++, 3));  // ties in every window
  }
}

TEST_P(Unpool, TiesNanInfinityAndEmptyWindows) {
  const PoolCase overlap{"overlapping 3x3 stride 1, padded", {1, 1, 1, 4, 5}, {1, 3, 3}, k1, {0, 1, 1}, {0, 1, 1}, k1,
                         false};
  // Ties: every element equal, so the first in-bounds tap of each window wins.
  check_pool(overlap, std::vector<float>(20, 2.f));
  // All -inf: the first in-bounds tap is named (PyTorch), never the padding.
  const auto inf = check_pool(overlap, std::vector<float>(20, -kInf));
  EXPECT_EQ(inf.idx[0], 0u);
  EXPECT_EQ(inf.idx[6], 0u);  // window (1, 1) starts at (0, 0)
  // NaNs: the last NaN of a window wins, whatever else it holds.
  std::vector<float> x(20, 1.f);
  x[1] = kNan;
  x[7] = kNan;
  x[12] = kInf;
  x[18] = kNan;
  const auto nan = check_pool(overlap, x);
  EXPECT_EQ(nan.idx[6], 7u);  // window at (1, 1) covers rows 0-2, cols 0-2: NaNs at 1 and 7
  // A dilated window whose taps all fall in the padding: -inf and no index.
  const PoolCase empty{"taps only in the padding", {1, 1, 1, 1, 3}, {1, 1, 2}, {1, 1, 1}, z, {0, 0, 4}, {1, 1, 3},
                       false};
  const auto e = check_pool(empty, {1.f, 2.f, 3.f});
  EXPECT_EQ(e.idx.back(), 0xffffffffu);
}

TEST_P(Unpool, UnpoolInvertsPoolingWithCollisions) {
  // Overlapping windows name the same input many times: the collisions of the unpooling.
  const PoolCase cases[] = {
      {"overlapping 3^3 stride 1", {1, 2, 5, 6, 7}, {3, 3, 3}, k1, z, z, k1, false},
      {"2x2 stride 2", {2, 3, 4, 6, 8}, k2, k2, z, z, k1, false},
      {"2-D 3x3 stride 2 padded", {2, 2, 1, 9, 10}, {1, 3, 3}, {1, 2, 2}, {0, 1, 1}, {0, 1, 1}, k1, false},
  };
  std::uint32_t seed = 40;
  for (const auto& c : cases) {
    const auto x = levels(naive::count(c.input), seed++, 4);
    const auto ref = check_pool(c, x);
    // Distinct values per pooled element, so the winner of a collision shows.
    std::vector<float> v(ref.out.size());
    for (std::size_t j = 0; j < v.size(); ++j) v[j] = float(j) + 0.5f;
    check_unpool(v, ref.idx, ref.shape, c.input, c.label);
  }
}

TEST_P(Unpool, UnpoolRandomIndicesOutOfRangeAndOutputShape) {
  std::mt19937 rng(5);
  const Shape in_shape{2, 3, 1, 9, 11}, out_shape{2, 3, 1, 10, 12};
  const std::size_t n = naive::count(in_shape), m = naive::count(out_shape);
  std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(m / 8));  // dense collisions
  std::vector<std::uint32_t> idx(n);
  for (auto& i : idx) i = pick(rng) * 8;
  idx[3] = std::uint32_t(m);  // out of range: skipped
  idx[4] = 0xffffffffu;
  idx[5] = std::uint32_t(m - 1);
  check_unpool(random_floats(n, 6), idx, in_shape, out_shape, "random indices with collisions");
  // Indices counting in a grid other than out's, at out's origin (ONNX MaxUnpool
  // with an output_shape): out wider along w (zero-padded), shorter along h (cropped).
  {
    const Shape grid{2, 3, 1, 10, 12}, out{2, 3, 1, 8, 15};
    std::uniform_int_distribution<std::uint32_t> any(0, std::uint32_t(naive::count(grid) + 20));
    for (auto& i : idx) i = any(rng);
    const auto x = random_floats(n, 8);
    Tensor tx = ctx().tensor(DType::f32, in_shape), ti = ctx().tensor(DType::u32, in_shape);
    Tensor to = ctx().tensor(DType::f32, out);
    tx.upload(x);
    ti.upload(idx);
    ops::max_unpool3d(ctx(), tx, ti, to, grid);
    EXPECT_TRUE(all_same(to.download<float>(), naive::max_unpool(x, idx, grid, out))) << "index grid at out's origin";
    expect_invalid([&] { ops::max_unpool3d(ctx(), tx, ti, to, {2, 4, 1, 10, 12}); }, "index_shape");
  }
  // The default output shape: (in - 1) * stride - pads + kernel (ONNX / PyTorch).
  ops::Pool3dOptions o;
  o.kernel = {1, 2, 3};
  o.stride = {1, 2, 2};
  o.padding = {0, 1, 0};
  o.padding_end = {0, 0, 1};
  EXPECT_EQ(ops::max_unpool3d_output_shape({2, 3, 1, 4, 5}, o), (Shape{2, 3, 1, 7, 10}));
}

TEST_P(Unpool, BadInputIsRejected) {
  const Shape xs{1, 1, 2, 4, 4}, os{1, 1, 1, 2, 2};
  ops::Pool3dOptions o;
  Tensor x = ctx().tensor(DType::f32, xs), y = ctx().tensor(DType::f32, os), i = ctx().tensor(DType::u32, os);
  expect_invalid([&] { ops::maxpool3d_indices(ctx(), x, y, ctx().tensor(DType::f32, os), o); }, "indices");
  expect_invalid([&] { ops::maxpool3d_indices(ctx(), x, y, ctx().tensor(DType::u32, {1, 1, 1, 2, 3}), o); },
                 "must be [1,1,1,2,2]");
  expect_invalid([&] { ops::maxpool3d_indices(ctx(), x, i, i, o); }, "out u32");
  // Values and indices in one buffer, overlapping.
  const Buffer shared = ctx().tensor(DType::f32, {8}).buffer();
  expect_invalid([&] { ops::maxpool3d_indices(ctx(), x, Tensor(shared, DType::f32, os), Tensor(shared, DType::u32, os, 2), o); },
                 "overlaps out");
  expect_invalid([&] { ops::max_unpool3d(ctx(), y, ctx().tensor(DType::i32, os), x); }, "indices");
  expect_invalid([&] { ops::max_unpool3d(ctx(), y, i, ctx().tensor(DType::f32, {1, 2, 2, 4, 4})); }, "leading dims");
  expect_invalid([&] { ops::max_unpool3d(ctx(), y, ctx().tensor(DType::u32, xs), x); }, "input's shape");
  Tensor arena = ctx().tensor(DType::f32, {64});
  expect_invalid([&] { ops::max_unpool3d(ctx(), arena.slice(0, 0, 4).reshape(os), i, arena.slice(0, 2, 34).reshape(xs)); },
                 "overlaps input");
  o.dilation = {1, 2, 1};
  expect_invalid([&] { ops::max_unpool3d_output_shape(xs, o); }, "dilation");
}

UMWELT_INSTANTIATE_BACKENDS(Unpool);

}  // namespace
}  // namespace umwelt::test
