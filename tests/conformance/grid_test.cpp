// Conformance of the grid family (fill, read, write of boxes of a ring-
// buffered, brick-major grid) on every backend against the naive oracle:
// random ring offsets, dims that are not multiples of 8, boxes across the ring
// seam and the ROI border, empty boxes, 2-D grids, u32 and f32 channels.
#include <bit>
#include <random>

#include "reference/naive_grid.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

using Coord = std::array<std::int64_t, 3>;

class Grid : public BackendTest {
 protected:
  struct Case {
    GridGeometry geom;
    naive::GridShape shape;
  };
  static Case make(std::array<std::uint32_t, 3> dims, std::mt19937& rng) {
    Case c;
    c.geom.dims = dims;
    for (std::size_t a = 0; a < 3; ++a) c.geom.ring[a] = static_cast<std::uint32_t>(rng() % dims[a]);
    c.shape.dims = dims;
    c.shape.ring = c.geom.ring;
    return c;
  }
  static std::vector<std::uint32_t> random_bits(std::size_t n, DType dtype, std::mt19937& rng) {
    std::vector<std::uint32_t> v(n);
    std::uniform_real_distribution<float> f(-100.f, 100.f);
    for (auto& x : v) x = dtype == DType::f32 ? std::bit_cast<std::uint32_t>(f(rng)) : static_cast<std::uint32_t>(rng());
    return v;
  }
  // A box somewhere around the ROI: inside, across the border, or outside.
  static Coord random_lo(const naive::GridShape& s, std::mt19937& rng) {
    Coord lo{};
    for (std::size_t a = 0; a < 3; ++a) lo[a] = std::int64_t(rng() % (2 * s.dims[a] + 6)) - std::int64_t(s.dims[a]) / 2 - 3;
    return lo;
  }
  static std::array<std::size_t, 3> random_ext(const naive::GridShape& s, std::mt19937& rng) {
    std::array<std::size_t, 3> e{};
    for (std::size_t a = 0; a < 3; ++a) e[a] = rng() % (s.dims[a] + 4);
    return e;
  }
  static ops::GridCoord to_coord(const Coord& c) {
    return {static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]), static_cast<std::int32_t>(c[2])};
  }
  Tensor upload(DType dtype, const Shape& shape, const std::vector<std::uint32_t>& bits) {
    Tensor t = ctx().tensor(dtype, shape);
    t.buffer().upload(bits.data(), bits.size() * 4, t.offset() * 4);
    return t;
  }
  static std::vector<std::uint32_t> bits_of(const Tensor& t) {
    return t.buffer().download_as<std::uint32_t>(t.offset(), t.numel());
  }

  void check_all(std::array<std::uint32_t, 3> dims, DType dtype, std::uint32_t seed) {
    std::mt19937 rng(seed);
    for (int round = 0; round < 4; ++round) {
      Case c = make(dims, rng);
      auto storage = random_bits(c.shape.storage(), dtype, rng);
      ASSERT_EQ(c.geom.storage_size(), c.shape.storage());
      Tensor ch = upload(dtype, {storage.size()}, storage);
      const std::string where = "dims " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                                std::to_string(dims[2]) + " ring " + std::to_string(c.geom.ring[0]) + "," +
                                std::to_string(c.geom.ring[1]) + "," + std::to_string(c.geom.ring[2]);
      for (int k = 0; k < 6; ++k) {
        // read
        const Coord lo = random_lo(c.shape, rng);
        const auto ext = random_ext(c.shape, rng);
        Tensor out = ctx().tensor(dtype, {ext[2], ext[1], ext[0]});
        ops::grid_read(ctx(), c.geom, ch, to_coord(lo), out);
        EXPECT_TRUE(all_equal(bits_of(out), naive::grid_read(c.shape, storage, lo, ext))) << "read " << where;
        // write
        const Coord wlo = random_lo(c.shape, rng);
        const auto wext = random_ext(c.shape, rng);
        const auto in = random_bits(wext[0] * wext[1] * wext[2], dtype, rng);
        Tensor tin = upload(dtype, {1, wext[2], wext[1], wext[0]}, in);
        ops::grid_write(ctx(), c.geom, ch, to_coord(wlo), tin);
        naive::grid_write(c.shape, storage, wlo, wext, in);
        EXPECT_TRUE(all_equal(bits_of(ch), storage)) << "write " << where;
        // fill (hi may lie below lo: empty)
        const Coord flo = random_lo(c.shape, rng);
        Coord fhi{};
        for (std::size_t a = 0; a < 3; ++a) fhi[a] = flo[a] + std::int64_t(rng() % (dims[a] + 3)) - 1;
        const std::uint32_t value = random_bits(1, dtype, rng)[0];
        ops::grid_fill(ctx(), c.geom, ch, to_coord(flo), to_coord(fhi), value);
        naive::grid_fill(c.shape, storage, flo, fhi, value);
        EXPECT_TRUE(all_equal(bits_of(ch), storage)) << "fill " << where;
      }
    }
  }
};

TEST_P(Grid, ReadWriteFillAgainstOracle3d) {
  std::uint32_t seed = 1;
  for (auto dims : {std::array<std::uint32_t, 3>{8, 8, 8}, {13, 9, 21}, {1, 1, 1}, {17, 3, 8}, {40, 11, 5}})
    for (DType dtype : {DType::u32, DType::f32}) check_all(dims, dtype, seed++);
}

TEST_P(Grid, ReadWriteFillAgainstOracle2d) {
  std::uint32_t seed = 100;
  for (auto dims : {std::array<std::uint32_t, 3>{8, 8, 1}, {29, 13, 1}, {1, 70, 1}})
    for (DType dtype : {DType::u32, DType::f32}) check_all(dims, dtype, seed++);
}

TEST_P(Grid, SeamCrossingPatch) {
  // A 32^3 patch across all three ring seams of a 45 x 38 x 33 grid, and one
  // half outside the ROI, as the CNN patch extraction does.
  std::mt19937 rng(7);
  Case c = make({45, 38, 33}, rng);
  c.geom.ring = {40, 5, 17};
  c.shape.ring = c.geom.ring;
  auto storage = random_bits(c.shape.storage(), DType::u32, rng);
  Tensor ch = upload(DType::u32, {storage.size()}, storage);
  for (Coord lo : {Coord{2, 20, 0}, Coord{-16, 20, 10}, Coord{30, -5, 20}}) {
    Tensor out = ctx().tensor(DType::u32, {32, 32, 32});
    ops::grid_read(ctx(), c.geom, ch, to_coord(lo), out);
    EXPECT_TRUE(all_equal(out.download<std::uint32_t>(), naive::grid_read(c.shape, storage, lo, {32, 32, 32})));
  }
}

TEST_P(Grid, LargeOddBoxesSplitMidRow) {
  // Boxes of more items than one CPU task (or work-group batch) takes, with a
  // row length that does not divide the split points.
  std::mt19937 rng(8);
  Case c = make({53, 47, 41}, rng);
  auto storage = random_bits(c.shape.storage(), DType::u32, rng);
  Tensor ch = upload(DType::u32, {storage.size()}, storage);
  const Coord lo{-5, 3, -2};
  const std::array<std::size_t, 3> ext{61, 37, 43};
  Tensor out = ctx().tensor(DType::u32, {ext[2], ext[1], ext[0]});
  ops::grid_read(ctx(), c.geom, ch, to_coord(lo), out);
  EXPECT_TRUE(all_equal(out.download<std::uint32_t>(), naive::grid_read(c.shape, storage, lo, ext)));
  const auto in = random_bits(ext[0] * ext[1] * ext[2], DType::u32, rng);
  Tensor tin = upload(DType::u32, {ext[2], ext[1], ext[0]}, in);
  ops::grid_write(ctx(), c.geom, ch, to_coord(lo), tin);
  naive::grid_write(c.shape, storage, lo, ext, in);
  EXPECT_TRUE(all_equal(bits_of(ch), storage));
  ops::grid_fill(ctx(), c.geom, ch, {1, -4, 2}, {52, 46, 40}, 9u);
  naive::grid_fill(c.shape, storage, {1, -4, 2}, {52, 46, 40}, 9u);
  EXPECT_TRUE(all_equal(bits_of(ch), storage));
}

TEST_P(Grid, FillWholeChannelOfI32) {
  std::mt19937 rng(9);
  Case c = make({10, 10, 10}, rng);
  Tensor ch = ctx().tensor(DType::i32, {c.geom.storage_size()});
  ops::fill(ctx(), ch, std::int32_t(5));
  ops::grid_fill(ctx(), c.geom, ch, {-100, -100, -100}, {100, 100, 100}, std::int32_t(-3));
  std::vector<std::uint32_t> want(c.shape.storage(), 5u);
  naive::grid_fill(c.shape, want, {0, 0, 0}, {10, 10, 10}, std::bit_cast<std::uint32_t>(std::int32_t(-3)));
  EXPECT_TRUE(all_equal(bits_of(ch), want));
}

TEST_P(Grid, RejectsBadArguments) {
  GridGeometry g;
  g.dims = {9, 9, 9};
  Tensor ch = ctx().tensor(DType::u32, {g.storage_size()});
  EXPECT_THROW(ops::grid_fill(ctx(), g, ctx().tensor(DType::u32, {10}), {0, 0, 0}, {1, 1, 1}, 0u), Error);
  EXPECT_THROW(ops::grid_read(ctx(), g, ch, {0, 0, 0}, ctx().tensor(DType::f32, {2, 2, 2})), Error);
  EXPECT_THROW(ops::grid_read(ctx(), g, ch, {0, 0, 0}, ctx().tensor(DType::u32, {2, 2})), Error);
  EXPECT_THROW(ops::grid_read(ctx(), g, ch, {0, 0, 0}, ctx().tensor(DType::u32, {2, 2, 2, 2})), Error);
  GridGeometry bad = g;
  bad.ring = {9, 0, 0};
  EXPECT_THROW(ops::grid_fill(ctx(), bad, ch, {0, 0, 0}, {1, 1, 1}, 0u), Error);
  // Empty boxes dispatch nothing and change nothing.
  ops::fill(ctx(), ch, 7u);
  EXPECT_EQ(ops::grid_fill(ctx(), g, ch, {3, 3, 3}, {3, 9, 9}, 0u).dispatch_count(), 0u);
  EXPECT_EQ(ops::grid_read(ctx(), g, ch, {0, 0, 0}, ctx().tensor(DType::u32, {0, 4, 4})).dispatch_count(), 0u);
  EXPECT_TRUE(all_equal(ch.download<std::uint32_t>(), std::vector<std::uint32_t>(g.storage_size(), 7u)));
}

UMWELT_INSTANTIATE_BACKENDS(Grid);

}  // namespace
}  // namespace umwelt::test
