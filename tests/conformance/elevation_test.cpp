// Conformance of the elevation family on every backend: the scan aggregates
// and the merged min / max maps equal the exact-rational oracle bit for bit,
// whatever the order of the rays; bad input is counted and changes nothing.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "reference/elevation.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Rays {
  std::vector<float> org, pts;  // xyz triples
  std::size_t size() const { return pts.size() / 3; }
  void add(float ox, float oy, float oz, float px, float py, float pz) {
    org.insert(org.end(), {ox, oy, oz});
    pts.insert(pts.end(), {px, py, pz});
  }
};

class Elevation : public BackendTest {
 protected:
  struct Setup {
    GridGeometry geo;
    naive::ElevGrid ref;
  };

  static Setup grid(std::array<float, 3> roi, float res, std::uint32_t nx, std::uint32_t ny, std::uint32_t rx = 0,
                    std::uint32_t ry = 0) {
    Setup s;
    s.geo.roi_min = roi;
    s.geo.resolution = res;
    s.geo.dims = {nx, ny, 1};
    s.geo.ring = {rx, ry, 0};
    for (int a = 0; a < 3; ++a) s.ref.roi[a] = roi[static_cast<std::size_t>(a)];
    s.ref.res = res;
    s.ref.dims[0] = nx;
    s.ref.dims[1] = ny;
    s.ref.ring[0] = rx;
    s.ref.ring[1] = ry;
    return s;
  }

  // Runs one scan of `rays` on the device (into `scan` / `stats`, which it clears first).
  void run_rays(const Setup& s, const Rays& r, const Tensor& scan, const Tensor& stats,
                const ops::ElevationRayOptions& o = {}) {
    ops::elevation_scan_clear(ctx(), scan);
    ops::fill(ctx(), stats, 0u);
    if (r.size() == 0) return;
    Tensor to = ctx().tensor(DType::f32, {r.size(), 3}), tp = ctx().tensor(DType::f32, {r.size(), 3});
    to.upload(r.org);
    tp.upload(r.pts);
    ops::elevation_rays(ctx(), s.geo, tp, to, scan, stats, o);
  }

  static naive::ElevScan oracle(const Setup& s, const Rays& r, const ops::ElevationRayOptions& o = {}) {
    naive::ElevScan want(s.ref);
    const std::uint32_t rmin = naive::elev_fixed_range(s.ref, o.min_range),
                        rmax = naive::elev_fixed_range(s.ref, o.max_range);
    for (std::size_t i = 0; i < r.size(); ++i) naive::elev_ray(s.ref, &r.org[3 * i], &r.pts[3 * i], rmin, rmax, want);
    return want;
  }

  // Device aggregates and stats equal the oracle's; returns the oracle.
  naive::ElevScan check_scan(const Setup& s, const Rays& r, const ops::ElevationRayOptions& o = {}) {
    const std::size_t n = s.geo.storage_size();
    EXPECT_EQ(n, s.ref.storage());
    Tensor scan = ctx().tensor(DType::i32, {3, n}), stats = ctx().tensor(DType::u32, {4});
    run_rays(s, r, scan, stats, o);
    naive::ElevScan want = oracle(s, r, o);
    EXPECT_TRUE(all_equal(scan.download<std::int32_t>(), want.agg)) << r.size() << " rays";
    EXPECT_TRUE(all_equal(stats.download<std::uint32_t>(), std::vector<std::uint32_t>(want.stats, want.stats + 4)));
    return want;
  }

  // Device merge of the oracle's aggregates into a map equals the oracle's merge.
  void check_merge(const Setup& s, const naive::ElevScan& agg, std::vector<float> min_z, std::vector<float> max_z) {
    const std::size_t n = s.geo.storage_size();
    Tensor scan = ctx().tensor(DType::i32, {3, n});
    Tensor tmin = ctx().tensor(DType::f32, {n}), tmax = ctx().tensor(DType::f32, {n});
    scan.upload(agg.agg);
    tmin.upload(min_z);
    tmax.upload(max_z);
    ops::elevation_merge(ctx(), s.geo, scan, tmin, tmax);
    naive::elev_merge(s.ref, agg, min_z, max_z);
    EXPECT_TRUE(all_same(tmin.download<float>(), min_z));
    EXPECT_TRUE(all_same(tmax.download<float>(), max_z));
    // The merge clears the aggregates for the next scan.
    EXPECT_TRUE(all_equal(scan.download<std::int32_t>(), naive::ElevScan(s.ref).agg));
  }

  // A map with unknown cells, flat ground around z0 and some tall cells.
  static void some_map(std::size_t n, std::uint32_t seed, std::vector<float>& min_z, std::vector<float>& max_z) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    min_z.assign(n, kInf);
    max_z.assign(n, -kInf);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = rng() % 4;
      if (k == 0) continue;
      min_z[i] = u(rng) - 1.f;
      max_z[i] = min_z[i] + (k == 3 ? 2.f + u(rng) : 0.2f * (u(rng) + 0.5f));
    }
  }

  // Random rays around a grid, many from a sensor above it, some from
  // outside, some grazing, some vertical.
  static Rays random_rays(const Setup& s, std::size_t n, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const float w = float(s.geo.dims[0]) * s.geo.resolution, h = float(s.geo.dims[1]) * s.geo.resolution;
    const float x0 = s.geo.roi_min[0], y0 = s.geo.roi_min[1], z0 = s.geo.roi_min[2];
    std::uniform_real_distribution<float> ux(x0 - 0.5f * w, x0 + 1.5f * w), uy(y0 - 0.5f * h, y0 + 1.5f * h);
    std::uniform_real_distribution<float> uz(z0 - 2.f, z0 + 3.f), ground(z0 - 0.3f, z0 + 0.3f);
    const float sx = x0 + 0.4f * w, sy = y0 + 0.55f * h, sz = z0 + 1.8f;
    Rays r;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = rng() % 8;
      const float px = ux(rng), py = uy(rng);
      if (k < 4)
        r.add(sx, sy, sz, px, py, ground(rng));  // ground returns from the vehicle's sensor
      else if (k < 6)
        r.add(ux(rng), uy(rng), uz(rng), px, py, uz(rng));  // anywhere to anywhere
      else if (k == 6)
        r.add(px, py, uz(rng), px, py, uz(rng));  // vertical
      else
        r.add(sx, sy, z0 + 0.1f, px, py, ground(rng));  // grazing: low sensor, long rays
    }
    return r;
  }
};

TEST_P(Elevation, RandomRaysMatchTheOracle) {
  for (const auto& [s, seed] : {std::pair{grid({-3.1f, 2.7f, -1.3f}, 0.25f, 37, 29, 5, 11), 1u},
                                std::pair{grid({0.f, 0.f, 0.37f}, 0.2f, 8, 16), 2u},
                                std::pair{grid({10.f, -20.f, 3.f}, 0.5f, 1, 13, 0, 7), 3u}}) {
    const Rays r = random_rays(s, 3000, seed);
    const naive::ElevScan want = check_scan(s, r);
    // The test means something: rays passed, hit and missed.
    EXPECT_GT(std::count_if(want.agg.begin(), want.agg.begin() + std::ptrdiff_t(s.ref.storage()),
                            [](std::int32_t v) { return v != naive::kElevNoneLo; }),
              0);
    EXPECT_GT(want.stats[3], 0u);
    std::vector<float> min_z, max_z;
    some_map(s.geo.storage_size(), seed, min_z, max_z);
    check_merge(s, want, min_z, max_z);
  }
}

TEST_P(Elevation, MergeOfRandomAggregates) {
  // Heights over the whole fixed-point range, a resolution and z origin for
  // which the product and the sum both round (a fused multiply-add would not).
  const Setup s = grid({1.f, 2.f, 12.345f}, 0.3f, 23, 17, 4, 9);
  const std::size_t n = s.geo.storage_size();
  std::mt19937 rng(17);
  std::uniform_int_distribution<std::int32_t> q(-(1 << 29) + 1, (1 << 29) - 1);
  naive::ElevScan agg(s.ref);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t a = q(rng), b = q(rng), c = q(rng);
    if (rng() % 3) agg.agg[i] = a;
    if (rng() % 3) {
      agg.agg[n + i] = std::max(b, c);
      agg.agg[2 * n + i] = std::min(b, c);
    }
  }
  std::vector<float> min_z(n), max_z(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float a = naive::elev_height(s.ref, q(rng)), b = naive::elev_height(s.ref, q(rng));
    min_z[i] = rng() % 4 ? std::min(a, b) : kInf;
    max_z[i] = std::isinf(min_z[i]) ? -kInf : std::max(a, b);
  }
  check_merge(s, agg, min_z, max_z);
}

TEST_P(Elevation, AxisAlignedDiagonalAndCornerRays) {
  // Lattice endpoints (multiples of the cell edge, exact in binary) put rays
  // exactly on cell edges and through cell corners, where the tie rule decides.
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 12, 10, 3, 4);
  Rays r;
  std::mt19937 rng(7);
  for (int i = 0; i < 400; ++i) {
    const float ox = float(rng() % 60) * 0.0625f - 0.5f, oy = float(rng() % 52) * 0.0625f - 0.5f;
    const float oz = float(rng() % 16) * 0.125f;
    const int kind = i % 5;
    const float len = float(1 + rng() % 12) * 0.25f, sign = rng() % 2 ? 1.f : -1.f;
    const float pz = float(rng() % 16) * 0.125f - 1.f;
    if (kind == 0) r.add(ox, oy, oz, ox + sign * len, oy, pz);            // along x
    if (kind == 1) r.add(ox, oy, oz, ox, oy + sign * len, pz);            // along y
    if (kind == 2) r.add(ox, oy, oz, ox + sign * len, oy + len, pz);      // 45 degrees: corners
    if (kind == 3) r.add(ox, oy, oz, ox + 2 * sign * len, oy - len, pz);  // slope 1/2
    if (kind == 4) r.add(ox, oy, oz, ox - len, oy + 2 * sign * len, pz);  // slope 2
  }
  // Along the ROI's edges and corners.
  r.add(0.f, 0.f, 1.f, 3.f, 0.f, 0.f);
  r.add(0.f, 2.5f, 1.f, 0.f, 0.f, 0.f);
  r.add(3.f, 2.5f, 1.f, 0.f, 0.f, 0.f);
  r.add(3.f, 0.f, 1.f, 3.f, 2.5f, 0.f);
  r.add(-1.f, -1.f, 1.f, 4.f, 4.f, 0.f);
  check_scan(s, r);
}

TEST_P(Elevation, RaysFromOutsideTheRoi) {
  const Setup s = grid({-2.f, -1.f, 0.f}, 0.25f, 19, 21, 18, 1);
  Rays r;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> in_x(-2.f, 2.75f), in_y(-1.f, 4.25f), z(-1.f, 2.f);
  for (int i = 0; i < 500; ++i) {
    const float px = in_x(rng), py = in_y(rng);
    switch (i % 6) {
      case 0:
        r.add(-7.f, py + 0.3f, z(rng), px, py, z(rng));
        break;  // from -x
      case 1:
        r.add(9.f, py - 0.1f, z(rng), px, py, z(rng));
        break;  // from +x
      case 2:
        r.add(px, -6.f, z(rng), px + 0.7f, py, z(rng));
        break;  // from -y
      case 3:
        r.add(px, 11.f, z(rng), px, py, z(rng));
        break;  // from +y, parallel to y
      case 4:
        r.add(-8.f, -9.f, z(rng), px, py, z(rng));
        break;  // from a corner's side
      default:
        r.add(-8.f, py, z(rng), 12.f, py + 0.5f, z(rng));
        break;  // through and out
    }
  }
  // Entering exactly at the high boundary moving down, and on the boundary line.
  r.add(2.75f, 0.5f, 1.f, 1.f, 0.5f, 0.f);
  r.add(4.f, 4.25f, 1.f, 0.f, 0.25f, 0.f);
  r.add(-3.f, 4.25f, 1.f, 3.f, 4.25f, 0.f);  // along y = roi end: outside
  const naive::ElevScan want = check_scan(s, r);
  EXPECT_GT(want.stats[3], 0u);
  // Entering through y = 0 exactly where x crosses a cell edge: the walk starts
  // in the cell of the entry point, (5, 0), not in (4, 0), which the ray only
  // touches at a corner; likewise from +y.
  Rays corner;
  corner.add(-0.875f, -1.125f, 1.f, -0.375f, -0.625f, 0.f);
  corner.add(-0.875f, 4.375f, 1.f, -0.375f, 3.875f, 0.f);
  const naive::ElevScan wc = check_scan(s, corner);
  EXPECT_EQ(wc.agg[s.ref.index(4, 0)], naive::kElevNoneLo);
  EXPECT_EQ(wc.agg[s.ref.index(5, 0)], std::int32_t(0.75f * 4 * 32768));
  EXPECT_EQ(wc.agg[s.ref.index(4, 20)], naive::kElevNoneLo);
  EXPECT_NE(wc.agg[s.ref.index(5, 20)], naive::kElevNoneLo);
}

TEST_P(Elevation, VerticalRaysTouchOnlyTheEndpointCell) {
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 9, 9, 2, 7);
  Rays r;
  r.add(1.1f, 1.2f, 3.f, 1.1f, 1.2f, 0.5f);
  r.add(1.1f, 1.2f, -3.f, 1.1f, 1.2f, 0.7f);  // from below
  r.add(0.f, 2.f, 2.f, 0.f, 2.f, 0.25f);      // on a cell corner
  const naive::ElevScan want = check_scan(s, r);
  const std::size_t n = s.ref.storage(), c = s.ref.index(4, 4), k = s.ref.index(0, 8);
  EXPECT_EQ(want.agg[n + c], std::int32_t(std::floor(0.7f * 4.f * 32768.f)));  // highest endpoint: 0.7 m = 2.8 cells
  EXPECT_EQ(want.agg[2 * n + c], 2 * 32768);
  EXPECT_EQ(want.agg[n + k], 32768);
  const std::size_t passed = std::count_if(want.agg.begin(), want.agg.begin() + std::ptrdiff_t(n),
                                           [](std::int32_t v) { return v != naive::kElevNoneLo; });
  EXPECT_EQ(passed, 0u);
  // Cut at max range, a vertical ray only passes over its cell, down to the cut.
  Rays cut;
  cut.add(1.1f, 1.2f, 3.f, 1.1f, 1.2f, 0.f);
  const naive::ElevScan w2 = check_scan(s, cut, {0.f, 1.f});
  EXPECT_EQ(w2.agg[c], 3 * 4 * 32768);  // the pass height: the ray's highest z in the cell
  EXPECT_EQ(w2.stats[2], 1u);
}

TEST_P(Elevation, HandCheckedDescendingRay) {
  // From (0.125, 0.125, 1.0) to (1.125, 0.125, 0.0): cells x = 0..4 of row 0,
  // z falls 0.25 m per cell; crossings at x = 0.25, 0.5, 0.75, 1.0.
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 8, 8);
  Rays r;
  r.add(0.125f, 0.125f, 1.f, 1.125f, 0.125f, 0.f);
  const naive::ElevScan want = check_scan(s, r);
  const std::int32_t one = 32768;  // one cell (0.25 m) in fixed point
  const std::int32_t z[5] = {4 * one, 4 * one - one / 2, 3 * one - one / 2, 2 * one - one / 2, one - one / 2};
  for (int x = 0; x < 4; ++x) EXPECT_EQ(want.agg[s.ref.index(x, 0)], z[x]) << x;  // entry height: the higher
  EXPECT_EQ(want.agg[s.ref.index(4, 0)], naive::kElevNoneLo);
  EXPECT_EQ(want.agg[64 + s.ref.index(4, 0)], 0);
}

TEST_P(Elevation, MinAndMaxRange) {
  const Setup s = grid({-3.f, -3.f, -1.f}, 0.25f, 24, 24, 7, 0);
  const Rays r = random_rays(s, 2000, 21);
  const naive::ElevScan want = check_scan(s, r, {1.f, 3.f});
  EXPECT_GT(want.stats[1], 0u);
  EXPECT_GT(want.stats[2], 0u);
  std::vector<float> min_z, max_z;
  some_map(s.geo.storage_size(), 4, min_z, max_z);
  check_merge(s, want, min_z, max_z);
}

TEST_P(Elevation, SameMapWhateverTheRayOrder) {
  const Setup s = grid({-3.1f, 2.7f, -1.3f}, 0.25f, 37, 29, 5, 11);
  const Rays r = random_rays(s, 4000, 9);
  Rays shuffled;
  std::vector<std::size_t> perm(r.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937(3));
  for (std::size_t i : perm)
    shuffled.add(r.org[3 * i], r.org[3 * i + 1], r.org[3 * i + 2], r.pts[3 * i], r.pts[3 * i + 1], r.pts[3 * i + 2]);
  const std::size_t n = s.geo.storage_size();
  auto map_of = [&](const Rays& rays, bool split) {
    Tensor scan = ctx().tensor(DType::i32, {3, n}), stats = ctx().tensor(DType::u32, {4});
    Tensor tmin = ctx().tensor(DType::f32, {n}), tmax = ctx().tensor(DType::f32, {n});
    ops::elevation_map_clear(ctx(), tmin, tmax);
    ops::elevation_scan_clear(ctx(), scan);
    ops::fill(ctx(), stats, 0u);
    Tensor to = ctx().tensor(DType::f32, {rays.size(), 3}), tp = ctx().tensor(DType::f32, {rays.size(), 3});
    to.upload(rays.org);
    tp.upload(rays.pts);
    if (split) {  // the scan in two calls
      const std::size_t h = rays.size() / 3;
      ops::elevation_rays(ctx(), s.geo, tp.slice(0, h, rays.size()), to.slice(0, h, rays.size()), scan, stats);
      ops::elevation_rays(ctx(), s.geo, tp.slice(0, 0, h), to.slice(0, 0, h), scan, stats);
    } else {
      ops::elevation_rays(ctx(), s.geo, tp, to, scan, stats);
    }
    ops::elevation_merge(ctx(), s.geo, scan, tmin, tmax);
    std::vector<float> m = tmin.download<float>(), x = tmax.download<float>();
    m.insert(m.end(), x.begin(), x.end());
    return m;
  };
  const std::vector<float> a = map_of(r, false);
  EXPECT_TRUE(all_same(map_of(shuffled, false), a));
  EXPECT_TRUE(all_same(map_of(shuffled, true), a));
  // And equal to the oracle's map.
  std::vector<float> min_z(n, kInf), max_z(n, -kInf);
  naive::elev_merge(s.ref, oracle(s, r), min_z, max_z);
  min_z.insert(min_z.end(), max_z.begin(), max_z.end());
  EXPECT_TRUE(all_same(a, min_z));
}

TEST_P(Elevation, ExtremeCoordinates) {
  // A 16384-cell strip and rays between grid coordinates close to +-2^14 on
  // every axis: the largest products the fixed-point arithmetic promises to hold.
  const Setup s = grid({-8192.f, -3.f, 0.f}, 1.f, 16384, 5, 100, 2);
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> far(-16383.9f, 16383.9f), y(-16383.9f, 16383.9f), near_y(-4.f, 9.f);
  Rays r;
  for (int i = 0; i < 120; ++i) {
    const float ya = i % 2 ? near_y(rng) : y(rng), yb = near_y(rng);
    r.add(far(rng) - 8192.f, ya - 3.f, far(rng), far(rng) - 8192.f, yb - 3.f, far(rng));
  }
  r.add(-8192.f - 16383.9f, -1.f, -16383.9f, -8192.f + 16383.9f, 0.5f, 16383.9f);  // corner to corner
  const naive::ElevScan want = check_scan(s, r);
  check_scan(s, r, {0.f, 20000.f});  // max range cuts long rays
  std::vector<float> min_z(s.geo.storage_size(), kInf), max_z(s.geo.storage_size(), -kInf);
  check_merge(s, want, min_z, max_z);
}

TEST_P(Elevation, OneOriginForAllRays) {
  // origins [1, 3] is the same as the origin repeated for every point.
  const Setup s = grid({-3.1f, 2.7f, -1.3f}, 0.25f, 37, 29, 5, 11);
  Rays r = random_rays(s, 1000, 31);
  for (std::size_t i = 0; i < r.size(); ++i) {
    r.org[3 * i] = -1.f;
    r.org[3 * i + 1] = 5.5f;
    r.org[3 * i + 2] = 0.5f;
  }
  const naive::ElevScan want = check_scan(s, r);
  const std::size_t n = s.geo.storage_size();
  Tensor scan = ctx().tensor(DType::i32, {3, n}), stats = ctx().tensor(DType::u32, {4});
  Tensor to = ctx().tensor(DType::f32, {1, 3}), tp = ctx().tensor(DType::f32, {r.size(), 3});
  to.upload(std::vector<float>{-1.f, 5.5f, 0.5f});
  tp.upload(r.pts);
  ops::elevation_scan_clear(ctx(), scan);
  ops::fill(ctx(), stats, 0u);
  ops::elevation_rays(ctx(), s.geo, tp, to, scan, stats);
  EXPECT_TRUE(all_equal(scan.download<std::int32_t>(), want.agg));
  // No points: nothing to do.
  EXPECT_NO_THROW(ops::elevation_rays(ctx(), s.geo, ctx().tensor(DType::f32, {0, 3}), to, scan, stats));
  EXPECT_TRUE(all_equal(scan.download<std::int32_t>(), want.agg));
}

TEST_P(Elevation, BadInputIsCountedAndHarmless) {
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 16, 16, 1, 2);
  const Rays good = random_rays(s, 300, 5);
  Rays mixed = good;
  const float big = 16384.f * 0.25f;
  mixed.add(kNaN, 1.f, 1.f, 2.f, 2.f, 0.f);
  mixed.add(1.f, 1.f, 1.f, 2.f, kInf, 0.f);
  mixed.add(1.f, 1.f, -kInf, 2.f, 2.f, 0.f);
  mixed.add(1.f, 1.f, 1.f, big, 2.f, 0.f);  // |grid coordinate| = 2^14: refused
  mixed.add(1.f, 1.f, 1.f, 2.f, 2.f, -big);
  mixed.add(1.f, 1.f, 1.f, 1.f, 1.f, 1.f);          // zero length
  mixed.add(1.f, 1.f, 1.f, 1.f + 1e-6f, 1.f, 1.f);  // zero length in fixed point
  const naive::ElevScan want = check_scan(s, mixed);
  EXPECT_EQ(want.stats[0], 7u);
  EXPECT_TRUE(all_equal(want.agg, oracle(s, good).agg));
}

TEST_P(Elevation, SecondScanPassingBelowAnObstacleLowersIt) {
  // Scan 1 sees the top of an obstacle at 1.5 m in cell (10, 4); scan 2's ray
  // passes over that cell at about 0.33 m (the obstacle has moved away).
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 16, 8, 3, 5);
  const std::size_t n = s.geo.storage_size();
  Tensor scan = ctx().tensor(DType::i32, {3, n}), stats = ctx().tensor(DType::u32, {4});
  Tensor tmin = ctx().tensor(DType::f32, {n}), tmax = ctx().tensor(DType::f32, {n});
  ops::elevation_map_clear(ctx(), tmin, tmax);
  Rays scan1;
  scan1.add(0.1f, 1.1f, 2.f, 2.6f, 1.1f, 1.5f);
  scan1.add(0.1f, 1.1f, 2.f, 2.6f, 1.1f, 1.25f);
  Rays scan2;
  scan2.add(0.1f, 1.1f, 0.5f, 3.6f, 1.1f, 0.25f);
  run_rays(s, scan1, scan, stats);
  ops::elevation_merge(ctx(), s.geo, scan, tmin, tmax);
  const std::size_t c = s.ref.index(10, 4);
  EXPECT_EQ(tmax.download<float>()[c], 1.5f);
  EXPECT_EQ(tmin.download<float>()[c], 1.25f);
  run_rays(s, scan2, scan, stats);
  ops::elevation_merge(ctx(), s.geo, scan, tmin, tmax);
  // Oracle for both scans.
  std::vector<float> min_z(n, kInf), max_z(n, -kInf);
  naive::elev_merge(s.ref, oracle(s, scan1), min_z, max_z);
  naive::elev_merge(s.ref, oracle(s, scan2), min_z, max_z);
  const std::vector<float> got_max = tmax.download<float>(), got_min = tmin.download<float>();
  EXPECT_TRUE(all_same(got_max, max_z));
  EXPECT_TRUE(all_same(got_min, min_z));
  EXPECT_LT(got_max[c], 0.34f);
  EXPECT_GT(got_max[c], 0.32f);
  EXPECT_EQ(got_min[c], got_max[c]);
  // Cells only passed over in scan 2 stay unknown.
  EXPECT_EQ(got_max[s.ref.index(2, 4)], -kInf);
}

TEST_P(Elevation, RejectsBadArguments) {
  const Setup s = grid({0.f, 0.f, 0.f}, 0.25f, 8, 8);
  const std::size_t n = s.geo.storage_size();
  Tensor scan = ctx().tensor(DType::i32, {3, n}), stats = ctx().tensor(DType::u32, {4});
  Tensor pts = ctx().tensor(DType::f32, {5, 3}), org = ctx().tensor(DType::f32, {1, 3});
  Tensor m = ctx().tensor(DType::f32, {n});
  ops::fill(ctx(), pts, 0.f);
  ops::fill(ctx(), org, 0.f);
  EXPECT_NO_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, scan, stats));
  GridGeometry g3 = s.geo;
  g3.dims[2] = 2;
  EXPECT_THROW(ops::elevation_rays(ctx(), g3, pts, org, scan, stats), Error);
  GridGeometry gr = s.geo;
  gr.ring[0] = 8;
  EXPECT_THROW(ops::elevation_rays(ctx(), gr, pts, org, scan, stats), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, ctx().tensor(DType::f32, {2, 3}), scan, stats), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, ctx().tensor(DType::f32, {5, 2}), org, scan, stats), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, ctx().tensor(DType::i32, {3, n + 1}), stats), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, scan, ctx().tensor(DType::u32, {3})), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, scan, stats, {2.f, 1.f}), Error);
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, scan, stats, {1e9f, 0.f}), Error);  // beyond any ray
  EXPECT_THROW(ops::elevation_rays(ctx(), s.geo, pts, org, scan, stats, {kNaN, 0.f}), Error);
  EXPECT_THROW(ops::elevation_merge(ctx(), s.geo, scan, m, ctx().tensor(DType::f32, {n - 1})), Error);
  EXPECT_THROW(ops::elevation_merge(ctx(), s.geo, scan, ctx().tensor(DType::i32, {n}), m), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Elevation);

}  // namespace
}  // namespace umwelt::test
