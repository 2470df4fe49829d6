// Conformance of scatter_add on every backend: exact integer results, out of
// range indices dropped and counted, independent of thread order.
#include <random>

#include "reference/naive.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

class ScatterAdd : public BackendTest {
 protected:
  void check(std::size_t n, std::size_t grid_size, bool with_values, std::uint32_t seed) {
    std::mt19937 rng(seed);
    // About 10% of indices fall outside the grid; many collide (hot cells).
    std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(grid_size + grid_size / 10 + 1));
    std::uniform_int_distribution<std::uint32_t> val(0, 1000);
    std::vector<std::uint32_t> idx(n), values(n);
    for (auto& i : idx) i = pick(rng) % 3 == 0 ? pick(rng) % 4 : pick(rng);
    for (auto& v : values) v = val(rng);
    std::vector<std::uint32_t> grid0(grid_size);
    for (auto& g : grid0) g = val(rng);

    Tensor ti = ctx().tensor(DType::u32, {n}), tv = ctx().tensor(DType::u32, {n});
    Tensor tg = ctx().tensor(DType::u32, {grid_size}), td = ctx().tensor(DType::u32, {1});
    ti.upload(idx);
    tv.upload(values);
    tg.upload(grid0);
    ops::fill(ctx(), td, 0u);
    ops::scatter_add(ctx(), ti, with_values ? tv : Tensor(), tg, td);

    std::vector<std::uint32_t> want = grid0;
    std::uint32_t dropped = 0;
    naive::scatter_add(idx, with_values ? &values : nullptr, want, dropped);
    EXPECT_TRUE(all_equal(tg.download<std::uint32_t>(), want)) << "n=" << n << " grid=" << grid_size;
    EXPECT_EQ(td.download<std::uint32_t>()[0], dropped) << "n=" << n << " grid=" << grid_size;
  }
};

TEST_P(ScatterAdd, CountsAndValuesAcrossSizes) {
  for (std::size_t n : {0, 1, 7, 257, 100003})
    for (std::size_t grid : {1, 7, 1000, 1 << 20}) {
      check(n, grid, false, static_cast<std::uint32_t>(n * 31 + grid));
      check(n, grid, true, static_cast<std::uint32_t>(n * 37 + grid));
    }
}

TEST_P(ScatterAdd, NegativeSignedIndicesAreDropped) {
  Tensor ti = ctx().tensor(DType::i32, {6}), tg = ctx().tensor(DType::i32, {4}), td = ctx().tensor(DType::u32, {1});
  ti.upload(std::vector<std::int32_t>{0, -1, 3, -2147483647 - 1, 4, 3});
  Tensor tv = ctx().tensor(DType::i32, {6});
  tv.upload(std::vector<std::int32_t>{5, 5, -2, 5, 5, 7});
  ops::fill(ctx(), tg, std::int32_t(0));
  ops::fill(ctx(), td, 0u);
  ops::scatter_add(ctx(), ti, tv, tg, td);
  EXPECT_TRUE(all_equal(tg.download<std::int32_t>(), {5, 0, 0, 5}));
  EXPECT_EQ(td.download<std::uint32_t>()[0], 3u);
}

TEST_P(ScatterAdd, SameGridWhateverTheOrder) {
  // The same multiset of (index, value) pairs in two orders gives one grid.
  const std::size_t n = 200000, grid = 513;
  std::mt19937 rng(5);
  std::vector<std::uint32_t> idx(n), val(n);
  for (std::size_t i = 0; i < n; ++i) {
    idx[i] = rng() % 600;
    val[i] = rng() % 50;
  }
  std::vector<std::size_t> perm(n);
  for (std::size_t i = 0; i < n; ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<std::uint32_t> idx2(n), val2(n);
  for (std::size_t i = 0; i < n; ++i) {
    idx2[i] = idx[perm[i]];
    val2[i] = val[perm[i]];
  }
  auto run = [&](const std::vector<std::uint32_t>& i, const std::vector<std::uint32_t>& v) {
    Tensor ti = ctx().tensor(DType::u32, {n}), tv = ctx().tensor(DType::u32, {n});
    Tensor tg = ctx().tensor(DType::u32, {grid}), td = ctx().tensor(DType::u32, {1});
    ti.upload(i);
    tv.upload(v);
    ops::fill(ctx(), tg, 0u);
    ops::fill(ctx(), td, 0u);
    ops::scatter_add(ctx(), ti, tv, tg, td);
    auto g = tg.download<std::uint32_t>();
    g.push_back(td.download<std::uint32_t>()[0]);
    return g;
  };
  const auto a = run(idx, val);
  EXPECT_TRUE(all_equal(run(idx2, val2), a));
  EXPECT_TRUE(all_equal(run(idx, val), a));
}

TEST_P(ScatterAdd, RejectsBadViews) {
  Tensor ti = ctx().tensor(DType::u32, {4}), tg = ctx().tensor(DType::u32, {4}), td = ctx().tensor(DType::u32, {1});
  EXPECT_THROW(ops::scatter_add(ctx(), ti, ctx().tensor(DType::u32, {3}), tg, td), Error);
  EXPECT_THROW(ops::scatter_add(ctx(), ti, Tensor(), ctx().tensor(DType::f32, {4}), td), Error);
  EXPECT_THROW(ops::scatter_add(ctx(), ctx().tensor(DType::f32, {4}), Tensor(), tg, td), Error);
  EXPECT_THROW(ops::scatter_add(ctx(), ti, Tensor(), tg, ctx().tensor(DType::u32, {0})), Error);
}

UMWELT_INSTANTIATE_BACKENDS(ScatterAdd);

}  // namespace
}  // namespace umwelt::test
