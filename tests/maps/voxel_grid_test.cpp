// The dense scrolling VoxelGrid on every backend: scrolling keeps what stays
// bit for bit and clears (or reloads from the VDB store) only what entered,
// interleaved scrolls and writes equal a fresh grid of the final ROI, patches
// cross the dense/VDB boundary, and the 400^3 counter grid fits in 1 GiB.
#include <bit>
#include <cstdio>
#include <map>
#include <random>

#include "support/backends.hpp"
#include "support/compare.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/maps/voxel_grid.hpp"

namespace umwelt::test {
namespace {

using maps::DenseBlock;
using maps::VoxelBox;
using maps::VoxelCoord;
using maps::VoxelGrid;

std::vector<std::uint32_t> random_bits(std::size_t n, std::mt19937& rng, bool sparse = false) {
  std::vector<std::uint32_t> v(n);
  for (auto& x : v) x = sparse && rng() % 3 == 0 ? 0u : static_cast<std::uint32_t>(rng() | 1u);
  return v;
}

// World coordinates as the grid takes them (double).
std::vector<double> world(const std::vector<float>& v) { return {v.begin(), v.end()}; }

DenseBlock block(const VoxelBox& box, DType dtype, std::vector<std::uint32_t> bits) {
  DenseBlock b;
  b.box = box;
  b.dtype = dtype;
  b.bits = std::move(bits);
  return b;
}

// A host model of the grid: global voxel -> bits, ROI voxels only.
struct Model {
  VoxelBox roi;
  std::map<std::array<std::int64_t, 3>, std::uint32_t> v;
  void scroll(std::int32_t dx, std::int32_t dy, std::int32_t dz) {
    roi.lo = {roi.lo[0] + dx, roi.lo[1] + dy, roi.lo[2] + dz};
    for (auto it = v.begin(); it != v.end();)
      it = roi.contains(it->first[0], it->first[1], it->first[2]) ? std::next(it) : v.erase(it);
  }
  void write(const DenseBlock& b) {
    std::size_t i = 0;
    for (std::int64_t z = b.box.lo[2]; z < b.box.hi(2); ++z)
      for (std::int64_t y = b.box.lo[1]; y < b.box.hi(1); ++y)
        for (std::int64_t x = b.box.lo[0]; x < b.box.hi(0); ++x, ++i)
          if (roi.contains(x, y, z)) v[{x, y, z}] = b.bits[i];
  }
  std::vector<std::uint32_t> dense() const {
    std::vector<std::uint32_t> out(roi.count(), 0u);
    for (const auto& [c, bits] : v) out[roi.offset(c[0], c[1], c[2])] = bits;
    return out;
  }
};

class Maps : public BackendTest {};

TEST_P(Maps, ScrollThereAndBackKeepsTheOverlapBitExact) {
  std::mt19937 rng(1);
  for (auto k : {std::array<std::int32_t, 3>{3, -2, 1}, {5, 0, 0}, {0, 0, -4}, {-7, 6, 2}, {1, 1, 1}}) {
    VoxelGrid g(ctx(), {1.3f, -2.f, 0.4f}, 0.25f, {21, 13, 10}, maps::counter_channels(true), maps::WorldPoint{0, 0, 0});
    const VoxelBox r0 = g.roi();
    const auto hits = random_bits(r0.count(), rng);
    const auto logodds = random_bits(r0.count(), rng);
    g.write("hits", block(r0, DType::u32, hits));
    g.write("log_odds", block(r0, DType::f32, logodds));
    Model m{r0, {}};
    m.write(block(r0, DType::u32, hits));

    g.scroll(k[0], k[1], k[2]);
    m.scroll(k[0], k[1], k[2]);
    EXPECT_EQ(g.roi().lo, m.roi.lo);
    // Overlap kept, entered voxels zero (the model drops what left).
    EXPECT_TRUE(all_equal(g.read("hits", g.roi()).bits, m.dense()));
    EXPECT_EQ(g.geometry().roi_min[0], static_cast<float>(g.origin()[0]) * 0.25f);

    g.scroll(-k[0], -k[1], -k[2]);
    m.scroll(-k[0], -k[1], -k[2]);
    EXPECT_EQ(g.roi(), r0);
    EXPECT_TRUE(all_equal(g.read("hits", r0).bits, m.dense()));
    // The f32 channel: the voxels that never left are the originals.
    const auto lo = g.read("log_odds", r0).bits;
    const auto hi_now = m.dense();
    for (std::size_t i = 0; i < lo.size(); ++i) {
      EXPECT_EQ(lo[i], hi_now[i] != 0u ? logodds[i] : 0u) << i;
    }
  }
}

TEST_P(Maps, ScrollLargerThanTheGridClearsEverything) {
  std::mt19937 rng(2);
  for (auto k : {std::array<std::int32_t, 3>{21, 0, 0}, {0, -13, 0}, {-100, 5, 3}, {2, 2, 10}}) {
    VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 0.5f, {21, 13, 10});
    g.write("passes", block(g.roi(), DType::u32, random_bits(g.roi().count(), rng)));
    g.scroll(k[0], k[1], k[2]);
    const auto all = g.channel("passes").download<std::uint32_t>();
    EXPECT_TRUE(all_equal(all, std::vector<std::uint32_t>(all.size(), 0u)));
  }
}

TEST_P(Maps, InterleavedScrollsAndWritesEqualAFreshGridOfTheFinalRoi) {
  for (std::array<std::uint32_t, 3> dims : {std::array<std::uint32_t, 3>{19, 23, 11}, {30, 17, 1}}) {
    std::mt19937 rng(dims[2]);
    VoxelGrid g(ctx(), {10.f, -5.f, 2.f}, 0.25f, dims);
    Model m{g.roi(), {}};
    for (int step = 0; step < 40; ++step) {
      if (rng() % 2) {
        std::int32_t d[3];
        for (std::size_t a = 0; a < 3; ++a)
          d[a] = rng() % 8 == 0 ? static_cast<std::int32_t>(dims[a] + rng() % 3)
                                : static_cast<std::int32_t>(rng() % 7) - 3;
        if (rng() % 2) d[0] = -d[0];
        g.scroll(d[0], d[1], d[2]);
        m.scroll(d[0], d[1], d[2]);
      } else {
        VoxelBox b;
        for (std::size_t a = 0; a < 3; ++a) {
          b.size[a] = 1 + rng() % dims[a];
          b.lo[a] = m.roi.lo[a] - static_cast<std::int32_t>(dims[a] / 2) + static_cast<std::int32_t>(rng() % dims[a]);
        }
        const DenseBlock blk = block(b, DType::u32, random_bits(b.count(), rng, true));
        g.write("hits", blk);
        m.write(blk);
      }
    }
    ASSERT_EQ(g.roi(), m.roi);
    const auto got = g.read("hits", g.roi()).bits;
    EXPECT_TRUE(all_equal(got, m.dense()));
    // A fresh grid (ring 0) of the final ROI holding the same data reads the same.
    GridGeometry fresh_geom;
    fresh_geom.resolution = 0.25f;
    fresh_geom.dims = dims;
    fresh_geom.roi_min = g.geometry().roi_min;
    VoxelGrid fresh(ctx(), fresh_geom, maps::counter_channels(), g.world_origin());
    EXPECT_EQ(fresh.origin(), g.origin());
    fresh.write("hits", block(fresh.roi(), DType::u32, m.dense()));
    EXPECT_TRUE(all_equal(fresh.read("hits", fresh.roi()).bits, got));
    // And a box around the ROI reads zeros outside it on both.
    VoxelBox around{{g.origin()[0] - 3, g.origin()[1] - 2, g.origin()[2] - 1}, {dims[0] + 6, dims[1] + 4, dims[2] + 2}};
    EXPECT_TRUE(all_equal(g.read("hits", around).bits, fresh.read("hits", around).bits));
  }
}

TEST_P(Maps, ScrollToKeepsThePositionNearTheCentre) {
  VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 1.f, {16, 16, 8});
  EXPECT_EQ(g.origin(), (VoxelCoord{-8, -8, -4}));
  EXPECT_FALSE(g.scroll_to({0.5f, 0.5f, 0.5f}));
  EXPECT_FALSE(g.scroll_to({2.5f, -1.5f, 0.f}, 2));
  EXPECT_TRUE(g.scroll_to({5.5f, -1.5f, 0.f}, 2));
  EXPECT_EQ(g.origin(), (VoxelCoord{-3, -8, -4}));
  VoxelGrid flat(ctx(), {0.f, 0.f, 0.f}, 1.f, {16, 16, 1});
  EXPECT_TRUE(flat.scroll_to({0.f, 4.f, 100.f}));
  EXPECT_EQ(flat.origin(), (VoxelCoord{-8, -4, 0}));
}

TEST_P(Maps, ScrollWithAStoreLosesNothing) {
  std::mt19937 rng(3);
  maps::VdbStore store(0.25f);
  VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 0.25f, {20, 12, 9}, maps::counter_channels(true));
  g.set_store(&store);
  const VoxelBox r0 = g.roi();
  const auto hits = random_bits(r0.count(), rng, true);
  const auto lo = random_bits(r0.count(), rng, true);
  g.write("hits", block(r0, DType::u32, hits));
  g.write("log_odds", block(r0, DType::f32, lo));
  // A partial scroll and back: everything comes back, not only the overlap.
  g.scroll(4, -3, 2);
  {
    const VoxelBox left{r0.lo, {4, 12, 9}};  // the x slab that left went to the store
    std::vector<std::uint32_t> want;
    for (std::int64_t z = left.lo[2]; z < left.hi(2); ++z)
      for (std::int64_t y = left.lo[1]; y < left.hi(1); ++y)
        for (std::int64_t x = left.lo[0]; x < left.hi(0); ++x) want.push_back(hits[r0.offset(x, y, z)]);
    EXPECT_TRUE(all_equal(store.load("hits", left).bits, want));
  }
  g.scroll(-4, 3, -2);
  EXPECT_TRUE(all_equal(g.read("hits", r0).bits, hits));
  EXPECT_TRUE(all_equal(g.read("log_odds", r0).bits, lo));
  // Far away and back: the whole ROI went to the store and returns from it.
  g.scroll(100, 0, 0);
  EXPECT_TRUE(all_equal(store.load("hits", r0).bits, hits));
  EXPECT_TRUE(all_equal(g.read("hits", g.roi()).bits, std::vector<std::uint32_t>(r0.count(), 0u)));
  g.scroll(-100, 0, 0);
  EXPECT_TRUE(all_equal(g.read("hits", r0).bits, hits));
  EXPECT_TRUE(all_equal(g.read("log_odds", r0).bits, lo));
  EXPECT_EQ(store.dtype("log_odds"), DType::f32);
  EXPECT_TRUE(all_equal(g.read("passes", r0).bits, std::vector<std::uint32_t>(r0.count(), 0u)));
}

// Spilling, and scrolls that move the whole ROI through the store, go in slabs
// of at most 16 MiB per channel: they fit a budget of the grid plus one slab,
// where one copy of a whole channel (34 MiB here) would not.
TEST_P(Maps, StoreTrafficFitsABudgetOfTheGridAndOneSlab) {
  GridGeometry geom;
  geom.resolution = 0.25f;
  geom.dims = {256, 256, 130};
  ContextOptions o;
  o.backend = std::string(to_string(GetParam().backend));
  o.device_index = GetParam().index;
  o.memory_budget = VoxelGrid::bytes_for(geom, maps::counter_channels()) + (std::size_t{17} << 20);
  Context c(o);
  maps::VdbStore store(0.25f);
  VoxelGrid g(c, geom, maps::counter_channels(), maps::WorldPoint{0, 0, 0});
  g.set_store(&store);
  std::mt19937 rng(5);
  const VoxelBox r0 = g.roi();
  std::vector<DenseBlock> written;
  for (const VoxelBox& b : {VoxelBox{r0.lo, {9, 7, 5}},
                            VoxelBox{{r0.lo[0] + 200, r0.lo[1] + 250, r0.lo[2] + 120}, {56, 6, 10}},
                            VoxelBox{{r0.lo[0] + 17, r0.lo[1] + 100, r0.lo[2] + 64}, {30, 40, 3}}}) {
    written.push_back(block(b, DType::u32, random_bits(b.count(), rng, true)));
    g.write("hits", written.back());
  }
  std::size_t nonzero = 0;
  for (const DenseBlock& b : written)
    for (std::uint32_t v : b.bits) nonzero += v != 0u;
  g.spill();
  EXPECT_EQ(store.active_voxels("hits"), nonzero);
  for (const DenseBlock& b : written) EXPECT_TRUE(all_equal(store.load("hits", b.box).bits, b.bits));
  for (const DenseBlock& b : written) g.write("hits", block(b.box, DType::u32, std::vector<std::uint32_t>(b.box.count(), 0u)));
  g.scroll(1000, 0, 0);  // everything leaves: the zeros replace what was spilled
  EXPECT_EQ(store.active_voxels("hits"), 0u);
  for (const DenseBlock& b : written) g.write("hits", b);  // outside the ROI now: ignored
  g.spill();
  EXPECT_EQ(store.active_voxels("hits"), 0u);
  for (const DenseBlock& b : written) {
    VoxelBox moved = b.box;
    moved.lo[0] += 1000;
    g.write("hits", block(moved, DType::u32, b.bits));
  }
  g.scroll(-1000, 0, 0);  // the moved blocks go to the store, the old ROI comes back (empty)
  for (const DenseBlock& b : written) {
    VoxelBox moved = b.box;
    moved.lo[0] += 1000;
    EXPECT_TRUE(all_equal(store.load("hits", moved).bits, b.bits));
    EXPECT_TRUE(all_equal(g.read("hits", b.box).bits, std::vector<std::uint32_t>(b.box.count(), 0u)));
  }
  EXPECT_EQ(store.active_voxels("hits"), nonzero);
  EXPECT_LE(c.bytes_in_use(), c.memory_budget());
}

TEST_P(Maps, PatchAcrossTheDenseAndVdbBoundary) {
  std::mt19937 rng(4);
  maps::VdbStore store(0.25f);
  VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 0.25f, {40, 40, 24});
  const VoxelBox roi = g.roi();
  const auto dense = random_bits(roi.count(), rng);
  g.write("hits", block(roi, DType::u32, dense));
  // The store holds a larger region, with other (stale) values inside the ROI.
  VoxelBox big{{roi.lo[0] - 40, roi.lo[1] - 40, roi.lo[2] - 40}, {120, 120, 104}};
  const auto stored = random_bits(big.count(), rng, true);
  store.store("hits", block(big, DType::u32, stored));
  for (std::array<float, 3> c : {std::array<float, 3>{4.9f, 0.f, 0.f}, {-5.f, -5.f, 3.f}, {0.f, 0.f, 0.f}, {20.f, 0.f, 0.f}}) {
    const maps::WorldPoint cw{c[0], c[1], c[2]};
    const DenseBlock p = maps::extract_patch(g, &store, "hits", cw, 32);
    ASSERT_EQ(p.box, maps::patch_box(cw, 0.25f, 32));
    std::size_t i = 0, from_dense = 0, from_store = 0;
    for (std::int64_t z = p.box.lo[2]; z < p.box.hi(2); ++z)
      for (std::int64_t y = p.box.lo[1]; y < p.box.hi(1); ++y)
        for (std::int64_t x = p.box.lo[0]; x < p.box.hi(0); ++x, ++i) {
          std::uint32_t want = 0;
          if (roi.contains(x, y, z)) {
            want = dense[roi.offset(x, y, z)];
            ++from_dense;
          } else if (big.contains(x, y, z)) {
            want = stored[big.offset(x, y, z)];
            ++from_store;
          }
          ASSERT_EQ(p.bits[i], want) << x << "," << y << "," << z;
        }
    if (c[0] == 4.9f) {
      EXPECT_TRUE(from_dense > 0 && from_store > 0);
    }
  }
  // Without a store: zeros outside the ROI.
  const DenseBlock p = maps::extract_patch(g, nullptr, "hits", {4.9f, 0.f, 0.f}, 32);
  EXPECT_EQ(p.bits[p.box.offset(p.box.hi(0) - 1, 0 + p.box.lo[1], p.box.lo[2])], 0u);
}

TEST_P(Maps, CounterGridOf400CubedFitsInOneGibibyte) {
  GridGeometry geom;
  geom.resolution = 0.25f;
  geom.dims = {400, 400, 400};
  const std::uint64_t bytes = VoxelGrid::bytes_for(geom, maps::counter_channels());
  std::printf("400^3 ROI at 0.25 m, hits + passes (u32): %llu bytes (%.1f MiB)\n",
              static_cast<unsigned long long>(bytes), static_cast<double>(bytes) / (1 << 20));
  EXPECT_LE(bytes, 1ull << 30);
  EXPECT_EQ(bytes, 2ull * 400 * 400 * 400 * 4);  // 400 is a multiple of 8: no brick padding
  // Allocating it is quick on cpu; the software devices get a smaller one.
  const std::uint32_t n = GetParam().backend == Backend::cpu ? 400 : 96;
  const std::uint64_t before = ctx().bytes_in_use();
  {
    VoxelGrid g(ctx(), {0.f, 0.f, 40.f}, 0.25f, {n, n, n});
    EXPECT_EQ(g.bytes(), 2ull * n * n * n * 4);
    EXPECT_GE(ctx().bytes_in_use() - before, g.bytes());
    g.scroll(1, 0, 0);
    EXPECT_EQ(g.read("hits", VoxelBox{g.origin(), {4, 4, 4}}).bits, std::vector<std::uint32_t>(64, 0u));
  }
}

// Rays inserted while the ROI scrolls give the grid a fresh one of the final
// ROI gets from the same scans, for rays that lie inside every ROI the grid
// held (counters, and the per-scan log-odds).
TEST_P(Maps, ScrollingWhileInsertingEqualsAFreshGridOfTheFinalRoi) {
  const float res = 0.25f;
  const std::array<std::uint32_t, 3> dims{48, 40, 24};
  VoxelGrid moving(ctx(), {0.f, 0.f, 0.f}, res, dims, maps::counter_channels(true, true));
  const VoxelCoord start = moving.origin();
  const std::int32_t moves[][3] = {{2, -1, 0}, {-3, 2, 1}, {1, 1, -2}, {0, -3, 1}, {4, 0, 0}, {-2, 2, -1}};
  // The box every ROI holds: the start ROI shrunk by the largest excursion.
  std::int32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, at[3] = {0, 0, 0};
  for (const auto& m : moves)
    for (int a = 0; a < 3; ++a) {
      at[a] += m[a];
      lo[a] = std::max(lo[a], at[a]);
      hi[a] = std::min(hi[a], at[a]);
    }
  std::mt19937 rng(21);
  std::vector<std::vector<float>> scans, origins;
  for (std::size_t k = 0; k < std::size(moves); ++k) {
    std::vector<float> pts, org;
    for (int r = 0; r < 300; ++r)
      for (int a = 0; a < 3; ++a) {
        const float lo_w = float(start[static_cast<std::size_t>(a)] + lo[a]) * res + 0.01f;
        const float hi_w = float(start[static_cast<std::size_t>(a)] + hi[a] + std::int32_t(dims[static_cast<std::size_t>(a)])) * res - 0.01f;
        std::uniform_real_distribution<float> u(lo_w, hi_w);
        pts.push_back(u(rng));
        org.push_back(u(rng));
      }
    scans.push_back(pts);
    origins.push_back(org);
  }
  std::uint64_t visits = 0;
  for (std::size_t k = 0; k < std::size(moves); ++k) {
    moving.scroll(moves[k][0], moves[k][1], moves[k][2]);
    const auto st = moving.insert_scan(world(scans[k]), world(origins[k]));
    EXPECT_EQ(st[ops::kRaysIn], 300u);
    EXPECT_EQ(st[ops::kMissedRoi], 0u) << "every ray lies inside every ROI";
    visits += st[ops::kPassVisits] + st[ops::kHitVisits];
  }
  GridGeometry final_roi = moving.geometry();
  final_roi.ring = {0, 0, 0};
  VoxelGrid fresh(ctx(), final_roi, maps::counter_channels(true, true));
  for (std::size_t k = 0; k < std::size(moves); ++k) fresh.insert_scan(world(scans[k]), world(origins[k]));
  EXPECT_NE(moving.geometry().ring, fresh.geometry().ring) << "the moving grid should have wrapped";
  for (const char* ch : {"hits", "passes", "log_odds"})
    EXPECT_EQ(moving.read(ch, moving.roi()).bits, fresh.read(ch, fresh.roi()).bits) << ch;
  EXPECT_GT(visits, 10000u);
  EXPECT_EQ(moving.scans(), std::size(moves));
}

// A channel of several components (a semantic map's class sums) scrolls as
// that many channels: each keeps its overlap and clears what entered to the
// channel's empty value; components never mix.
TEST_P(Maps, MultiComponentChannelsScrollPerComponent) {
  std::mt19937 rng(9);
  const std::uint32_t empty = 0x7f7f7f7fu;
  VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 0.25f, {19, 13, 1}, {{"sums", DType::u32, empty, 3}, {"one", DType::u32}},
              maps::WorldPoint{0, 0, 0});
  EXPECT_EQ(g.channel("sums").numel(), 3 * g.geometry().storage_size());
  EXPECT_EQ(g.bytes(), std::uint64_t{4} * 4 * g.geometry().storage_size());
  const VoxelBox r0 = g.roi();
  std::vector<std::vector<std::uint32_t>> bits;
  for (std::uint32_t c = 0; c < 3; ++c) {
    bits.push_back(random_bits(r0.count(), rng));
    g.write("sums", block(r0, DType::u32, bits[c]), c);
  }
  for (std::uint32_t c = 0; c < 3; ++c) EXPECT_TRUE(all_equal(g.read("sums", r0, c).bits, bits[c])) << c;
  g.scroll(4, -3, 0);
  const VoxelBox r1 = g.roi();
  for (std::uint32_t c = 0; c < 3; ++c) {
    const auto now = g.read("sums", r1, c).bits;
    std::size_t i = 0;
    for (std::int64_t y = r1.lo[1]; y < r1.hi(1); ++y)
      for (std::int64_t x = r1.lo[0]; x < r1.hi(0); ++x, ++i) {
        const std::uint32_t want = r0.contains(x, y, 0) ? bits[c][r0.offset(x, y, 0)] : empty;
        ASSERT_EQ(now[i], want) << "component " << c << " voxel " << x << "," << y;
      }
  }
  EXPECT_THROW(g.read("sums", r1, 3), Error);
  EXPECT_THROW(g.component("one", 1), Error);
  EXPECT_THROW(VoxelGrid(ctx(), {0.f, 0.f, 0.f}, 1.f, {4, 4, 1}, {{"none", DType::u32, 0u, 0}}), Error);
  maps::VdbStore store(0.25f);
  VoxelGrid zero_empty(ctx(), {0.f, 0.f, 0.f}, 0.25f, {4, 4, 1}, {{"sums", DType::u32, 0u, 2}});
  EXPECT_THROW(zero_empty.set_store(&store), Error);
}

TEST_P(Maps, RejectsBadArguments) {
  EXPECT_THROW(VoxelGrid(ctx(), {0.f, 0.f, 0.f}, 0.f, {4, 4, 4}), Error);
  EXPECT_THROW(VoxelGrid(ctx(), {0.f, 0.f, 0.f}, 1.f, {4, 0, 4}), Error);
  EXPECT_THROW(VoxelGrid(ctx(), {0.f, 0.f, 0.f}, 1.f, {4, 4, 4}, {{"a", DType::u32}, {"a", DType::f32}}), Error);
  VoxelGrid g(ctx(), {0.f, 0.f, 0.f}, 1.f, {4, 4, 4});
  EXPECT_THROW(g.channel("nope"), Error);
  EXPECT_THROW(g.write("hits", block(g.roi(), DType::f32, std::vector<std::uint32_t>(64))), Error);
  EXPECT_THROW(g.write("hits", block(g.roi(), DType::u32, std::vector<std::uint32_t>(3))), Error);
  EXPECT_THROW(g.spill(), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Maps);

}  // namespace
}  // namespace umwelt::test
