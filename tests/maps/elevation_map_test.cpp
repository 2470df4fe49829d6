// The scrolling ElevationMap on every backend: cells that scroll in are
// unknown, kept cells keep their heights bit for bit, and scans inserted while
// the map scrolls give what a fresh map of the final ROI gets from them.
#include <cmath>
#include <random>

#include "support/backends.hpp"
#include "umwelt/maps/elevation_map.hpp"

namespace umwelt::test {
namespace {

using maps::ElevationMap;
using maps::VoxelBox;

// A vehicle-like scan: rays from ~2 m above ground to points on a sloped
// surface with a box-shaped obstacle, all within [lo, hi) in x and y.
void ground_scan(std::mt19937& rng, const float lo[2], const float hi[2], std::vector<float>& pts,
                 std::vector<float>& org) {
  std::uniform_real_distribution<float> ux(lo[0], hi[0]), uy(lo[1], hi[1]);
  for (int r = 0; r < 1500; ++r) {
    const float x = ux(rng), y = uy(rng);
    const bool obstacle = std::fabs(x - 0.5f) < 0.6f && std::fabs(y + 0.4f) < 0.5f;
    pts.insert(pts.end(), {x, y, 0.05f * x + (obstacle ? 0.8f : 0.f)});
    org.insert(org.end(), {ux(rng), uy(rng), 2.f});
  }
}

// World coordinates as the map takes them (double).
std::vector<double> world(const std::vector<float>& v) { return {v.begin(), v.end()}; }

class ElevationMaps : public BackendTest {};

TEST_P(ElevationMaps, CellsThatScrollInAreUnknownAndKeptCellsStay) {
  ElevationMap map(ctx(), {0.f, 0.f, 0.f}, 0.25f, 40, 32);
  std::mt19937 rng(31);
  std::vector<float> pts, org;
  const float lo[2] = {-4.9f, -3.9f}, hi[2] = {4.9f, 3.9f};
  ground_scan(rng, lo, hi, pts, org);
  const auto st = map.insert_scan(world(pts), world(org));
  EXPECT_EQ(st[0] + st[1] + st[3], 0u) << "no ray is bad, short or outside";
  const VoxelBox before = map.roi();
  const auto max_before = map.max_z(before);
  std::size_t known = 0;
  for (float h : max_before) known += std::isfinite(h);
  EXPECT_GT(known, max_before.size() / 2);

  map.scroll(3, -2);
  const VoxelBox after = map.roi();
  const auto max_after = map.max_z(after), min_after = map.min_z(after);
  for (std::uint32_t y = 0; y < after.size[1]; ++y)
    for (std::uint32_t x = 0; x < after.size[0]; ++x) {
      const std::int64_t gx = std::int64_t{after.lo[0]} + x, gy = std::int64_t{after.lo[1]} + y;
      const std::size_t i = std::size_t{y} * after.size[0] + x;
      if (before.contains(gx, gy, after.lo[2])) {
        const std::size_t j = before.offset(gx, gy, after.lo[2]);
        ASSERT_EQ(std::bit_cast<std::uint32_t>(max_after[i]), std::bit_cast<std::uint32_t>(max_before[j]))
            << "kept cell " << gx << "," << gy;
      } else {
        ASSERT_TRUE(max_after[i] == -INFINITY && min_after[i] == INFINITY) << "entered cell " << gx << "," << gy;
      }
    }
}

TEST_P(ElevationMaps, ScrollingWhileInsertingEqualsAFreshMapOfTheFinalRoi) {
  ElevationMap moving(ctx(), {0.f, 0.f, 0.f}, 0.25f, 48, 40);
  const std::int32_t moves[][2] = {{2, -1}, {-3, 2}, {1, 1}, {0, -3}, {4, 0}};
  // Rays inside every ROI: the start ROI shrunk by 8 cells on each side.
  const VoxelBox r0 = moving.roi();
  const float lo[2] = {float(r0.lo[0] + 8) * 0.25f, float(r0.lo[1] + 8) * 0.25f};
  const float hi[2] = {float(r0.lo[0] + 40) * 0.25f, float(r0.lo[1] + 32) * 0.25f};
  std::mt19937 rng(32);
  std::vector<std::vector<float>> scans, origins;
  for (const auto& m : moves) {
    moving.scroll(m[0], m[1]);
    std::vector<float> pts, org;
    ground_scan(rng, lo, hi, pts, org);
    const auto st = moving.insert_scan(world(pts), world(org));
    EXPECT_EQ(st[3], 0u);
    scans.push_back(pts);
    origins.push_back(org);
  }
  // The same ROI, fresh (ring 0): centre it on the moving map's centre cell.
  const VoxelBox r = moving.roi();
  ElevationMap fresh(ctx(), {(float(r.lo[0]) + 24.f + 0.5f) * 0.25f, (float(r.lo[1]) + 20.f + 0.5f) * 0.25f, 0.f}, 0.25f,
                     48, 40, maps::WorldPoint{0, 0, 0});
  ASSERT_EQ(fresh.roi().lo, r.lo);
  for (std::size_t k = 0; k < scans.size(); ++k) fresh.insert_scan(world(scans[k]), world(origins[k]));
  EXPECT_NE(moving.geometry().ring, fresh.geometry().ring);
  const auto a = moving.max_z(r), b = fresh.max_z(r), c = moving.min_z(r), d = fresh.min_z(r);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a[i]), std::bit_cast<std::uint32_t>(b[i])) << "max_z cell " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(c[i]), std::bit_cast<std::uint32_t>(d[i])) << "min_z cell " << i;
  }
  float top = -INFINITY;
  for (float h : a) top = std::max(top, h);
  EXPECT_GT(top, 0.7f) << "the obstacle is in the map";
}

UMWELT_INSTANTIATE_BACKENDS(ElevationMaps);

}  // namespace
}  // namespace umwelt::test
