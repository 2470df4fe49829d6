// Conformance of the raycast family on every backend: exact voxel lists
// (ray_visits) and exact counters (ray_count, point_count, stats) against the
// naive oracle in tests/reference/naive_raycast.hpp, including rays through
// voxel edges and corners, clipping, ranges and bad input; per-scan log-odds
// (ray_count with marks + scan_logodds) and independence of ray order.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "reference/naive_raycast.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

namespace nr = umwelt::naive::ray;

struct Case {
  GridGeometry geo;
  std::vector<float> pts, org;  // org: 3 floats (one origin) or 3 per point
  ops::RayOptions opt;
};

nr::Geo to_naive(const GridGeometry& g) {
  nr::Geo n;
  n.lo = g.roi_min;
  n.res = g.resolution;
  n.dims = g.dims;
  n.ring = g.ring;
  return n;
}

nr::Options to_naive(const ops::RayOptions& o) { return {o.min_range, o.max_range, o.ignore_endpoint}; }

GridGeometry test_grid() {
  GridGeometry g;
  g.roi_min = {-3.0f, 2.75f, -1.25f};
  g.resolution = 0.25f;
  g.dims = {40, 36, 20};
  g.ring = {5, 0, 7};
  return g;
}

// World coordinate of grid coordinate c (voxels) on axis a.
float world(const GridGeometry& g, int a, double c) {
  return static_cast<float>(g.roi_min[std::size_t(a)] + c * g.resolution);
}

std::string describe_ray(const Case& c, std::size_t i) {
  std::ostringstream s;
  s.precision(9);
  const std::size_t o = c.org.size() == 3 ? 0 : 3 * i;
  s << "ray " << i << " (" << c.org[o] << ", " << c.org[o + 1] << ", " << c.org[o + 2] << ") -> (" << c.pts[3 * i]
    << ", " << c.pts[3 * i + 1] << ", " << c.pts[3 * i + 2] << ")";
  return s.str();
}

class Raycast : public BackendTest {
 protected:
  Tensor upload(const std::vector<float>& v, std::size_t n) {
    Tensor t = ctx().tensor(DType::f32, {n, 3});
    if (n) t.upload(v);
    return t;
  }
  Tensor zeros(std::size_t n) {
    Tensor t = ctx().tensor(DType::u32, {n});
    ops::fill(ctx(), t, 0u);
    return t;
  }

  // ray_visits on the device equals the oracle's list for every ray; returns mismatches.
  int check_visits(const Case& c, std::size_t max_visits = 256) {
    const std::size_t n = c.pts.size() / 3;
    Tensor tp = upload(c.pts, n), to = upload(c.org, c.org.size() / 3);
    Tensor visits = ctx().tensor(DType::u32, {n, max_visits, 3}), info = ctx().tensor(DType::u32, {n, 2});
    Tensor stats = zeros(ops::kRayStats);
    ops::ray_visits(ctx(), c.geo, tp, to, c.opt, visits, info, stats);
    const auto vis = visits.download<std::uint32_t>();
    const auto inf = info.download<std::uint32_t>();
    const nr::Geo g = to_naive(c.geo);
    const nr::Options o = to_naive(c.opt);
    int bad = 0;
    std::array<std::uint32_t, nr::kStats> want_stats{};
    for (std::size_t i = 0; i < n; ++i) {
      const nr::Result r = nr::walk(g, &c.pts[3 * i], &c.org[c.org.size() == 3 ? 0 : 3 * i], o);
      nr::count_flags(want_stats, r.flags);
      for (std::size_t k = 0; k < r.visits.size(); ++k) ++want_stats[(r.flags & nr::hit) && k + 1 == r.visits.size() ? 8 : 7];
      std::uint32_t want_flags = r.flags | (r.visits.size() > max_visits ? ops::kRayTruncated : 0u);
      bool ok = inf[2 * i] == r.visits.size() && inf[2 * i + 1] == want_flags;
      for (std::size_t k = 0; ok && k < std::min(r.visits.size(), max_visits); ++k)
        for (int a = 0; a < 3; ++a)
          ok = ok && vis[(i * max_visits + k) * 3 + std::size_t(a)] == std::uint32_t(r.visits[k][std::size_t(a)]);
      if (!ok && ++bad <= 5) {
        std::ostringstream s;
        s << describe_ray(c, i) << ": got " << inf[2 * i] << " visits flags " << inf[2 * i + 1] << ":";
        for (std::size_t k = 0; k < std::min<std::size_t>(inf[2 * i], max_visits); ++k)
          s << " (" << vis[(i * max_visits + k) * 3] << "," << vis[(i * max_visits + k) * 3 + 1] << ","
            << vis[(i * max_visits + k) * 3 + 2] << ")";
        s << "; want " << r.visits.size() << " flags " << want_flags << ":";
        for (const auto& v : r.visits) s << " (" << v[0] << "," << v[1] << "," << v[2] << ")";
        ADD_FAILURE() << s.str();
      }
    }
    const auto got_stats = stats.download<std::uint32_t>();
    for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ(got_stats[k], want_stats[k]) << "ray_visits stats[" << k << "]";
    return bad;
  }

  // ray_count's hits, passes and stats equal the oracle's; the grids start
  // from `seed` so voxels no ray visits must keep their values.
  void check_counts(const Case& c) {
    const std::size_t n = c.pts.size() / 3, size = c.geo.storage_size();
    Tensor tp = upload(c.pts, n), to = upload(c.org, c.org.size() / 3);
    std::vector<std::uint32_t> h0(size), p0(size);
    std::mt19937 rng(7);
    for (std::size_t i = 0; i < size; ++i) {
      h0[i] = rng() % 5;
      p0[i] = rng() % 7;
    }
    Tensor hits = ctx().tensor(DType::u32, {size}), passes = ctx().tensor(DType::u32, {size});
    hits.upload(h0);
    passes.upload(p0);
    Tensor stats = zeros(ops::kRayStats);
    ops::ray_count(ctx(), c.geo, tp, to, c.opt, hits, passes, stats);
    nr::Counts want = nr::count(to_naive(c.geo), c.pts, c.org, to_naive(c.opt));
    for (std::size_t i = 0; i < size; ++i) {
      want.hits[i] += h0[i];
      want.passes[i] += p0[i];
    }
    EXPECT_TRUE(all_equal(hits.download<std::uint32_t>(), want.hits)) << "hits";
    EXPECT_TRUE(all_equal(passes.download<std::uint32_t>(), want.passes)) << "passes";
    const auto s = stats.download<std::uint32_t>();
    for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ(s[k], want.stats[k]) << "ray_count stats[" << k << "]";
    EXPECT_EQ(s[9], 0u);
    EXPECT_EQ(s[10], 0u);
  }

  void check(const Case& c) {
    EXPECT_EQ(check_visits(c), 0);
    check_counts(c);
  }
};

Case random_case(std::uint32_t seed, std::size_t n, bool one_origin) {
  std::mt19937 rng(seed);
  Case c;
  c.geo = test_grid();
  std::uniform_real_distribution<double> u(-0.4, 1.4);
  auto pick = [&](std::vector<float>& out) {
    for (int a = 0; a < 3; ++a) out.push_back(world(c.geo, a, u(rng) * c.geo.dims[std::size_t(a)]));
  };
  if (one_origin) pick(c.org);
  for (std::size_t i = 0; i < n; ++i) {
    pick(c.pts);
    if (!one_origin) pick(c.org);
  }
  return c;
}

TEST_P(Raycast, RandomRaysMatchTheOracle) {
  Case c = random_case(1, 1500, false);
  check(c);
  Case d = random_case(2, 5000, true);  // one origin, reordered on the CPU backend
  d.geo.ring = {0, 11, 0};
  check(d);
}

TEST_P(Raycast, RaysThroughEdgesCornersAndAlongAxes) {
  // Grid coordinates on voxel boundaries, half voxels and quarter voxels (all
  // exact in f32 with 0.25 m voxels): axis-aligned rays, diagonals through
  // corners, rays along faces and edges, in every direction.
  Case c;
  c.geo = test_grid();
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> cell(-6, 46);
  std::uniform_int_distribution<int> frac(0, 3);
  auto coord = [&](int a) {
    const int lim = int(c.geo.dims[std::size_t(a)]);
    const double v = (cell(rng) % (lim + 12)) - 6 + frac(rng) * 0.5 * (rng() % 2);
    return v;
  };
  for (int i = 0; i < 2000; ++i) {
    double o[3], p[3];
    for (int a = 0; a < 3; ++a) o[a] = coord(a);
    const int kind = i % 5;
    for (int a = 0; a < 3; ++a) p[a] = o[a];
    if (kind == 0) {  // axis aligned
      p[rng() % 3] += double(int(rng() % 40) - 20);
    } else if (kind == 1) {  // diagonal through corners
      const double k = double(int(rng() % 30) - 15);
      for (int a = 0; a < 3; ++a) p[a] += (rng() % 2 ? k : -k);
    } else if (kind == 2) {  // in a plane, 2:1 slope through edges
      const int a = int(rng() % 3), b = (a + 1) % 3;
      const double k = double(int(rng() % 20) - 10);
      p[a] += 2 * k;
      p[b] += k;
    } else if (kind == 3) {  // small integer direction
      for (int a = 0; a < 3; ++a) p[a] += double(int(rng() % 7) - 3) * double(1 + rng() % 4);
    } else {  // endpoint anywhere on the lattice
      for (int a = 0; a < 3; ++a) p[a] = coord(a);
    }
    for (int a = 0; a < 3; ++a) {
      c.org.push_back(world(c.geo, a, o[a]));
      c.pts.push_back(world(c.geo, a, p[a]));
    }
  }
  check(c);
}

TEST_P(Raycast, ClippingFromOutsideAndMisses) {
  Case c;
  c.geo = test_grid();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> far(-3.0, 4.0), in(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double d = c.geo.dims[std::size_t(a)];
      c.org.push_back(world(c.geo, a, far(rng) * d));
      c.pts.push_back(world(c.geo, a, (i % 2 ? in(rng) : far(rng)) * d));
    }
  }
  // Rays that touch the ROI only at a face, an edge or a corner.
  const double D[3] = {40, 36, 20};
  const double graze[][6] = {{-5, 0, 0, 45, 0, 0},    {-5, -1, -1, 45, 1, 1}, {-5, 36, 5, 45, 36, 5},
                             {40, 36, 20, 50, 46, 30}, {-1, -1, -1, 41, 37, 21}, {0, 0, 0, -3, -3, -3},
                             {40, 5, 5, 41, 5, 5},     {20, 18, 20, 20, 18, 25}, {-2, 38, 10, 42, -2, 10}};
  for (const auto& r : graze)
    for (int a = 0; a < 3; ++a) {
      c.org.push_back(world(c.geo, a, r[a]));
      c.pts.push_back(world(c.geo, a, r[3 + a]));
    }
  (void)D;
  check(c);
}

TEST_P(Raycast, LongRaysNearTheCoordinateLimit) {
  // Ends up to 16383 voxels from roi_min (the largest accepted), where the
  // exact products of the clipping and the walk are largest; with and without
  // a max-range cut (exact integer square root of |d|^2 near 2^61).
  for (int mode = 0; mode < 2; ++mode) {
    Case c;
    c.geo = test_grid();
    std::mt19937 rng(8 + std::uint32_t(mode));
    std::uniform_real_distribution<double> far(-16383.0, 16383.0), in(0.0, 1.0);
    for (int i = 0; i < 60; ++i)
      for (int a = 0; a < 3; ++a) {
        c.org.push_back(world(c.geo, a, far(rng)));
        c.pts.push_back(world(c.geo, a, i % 3 == 0 ? far(rng) : in(rng) * c.geo.dims[std::size_t(a)]));
      }
    if (mode == 1) c.opt.max_range = 3000.0f;
    SCOPED_TRACE(mode);
    check(c);
  }
}

TEST_P(Raycast, RangesAndIgnoreEndpoint) {
  for (int mode = 0; mode < 4; ++mode) {
    Case c = random_case(10 + std::uint32_t(mode), 700, mode % 2 == 1);
    if (mode == 0) c.opt.max_range = 3.0f;
    if (mode == 1) c.opt.min_range = 2.5f;
    if (mode == 2) c.opt.ignore_endpoint = true;
    if (mode == 3) {
      c.opt.min_range = 1.0f;
      c.opt.max_range = 4.0f;
      c.opt.ignore_endpoint = true;
    }
    SCOPED_TRACE(mode);
    check(c);
  }
}

TEST_P(Raycast, ShortRaysZeroLengthAndOneVoxel) {
  Case c;
  c.geo = test_grid();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 41.0), tiny(-0.6, 0.6);
  for (int i = 0; i < 600; ++i) {
    double o[3];
    for (int a = 0; a < 3; ++a) o[a] = u(rng) * c.geo.dims[std::size_t(a)] / 40.0;
    for (int a = 0; a < 3; ++a) {
      c.org.push_back(world(c.geo, a, o[a]));
      // i % 3 == 0: the same point (zero length); else within about a voxel.
      c.pts.push_back(world(c.geo, a, i % 3 == 0 ? o[a] : o[a] + tiny(rng)));
    }
  }
  check(c);
}

TEST_P(Raycast, BadInputIsDroppedAndCounted) {
  Case c = random_case(6, 300, false);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float bad[] = {nan, inf, -inf, 1e30f, -1e30f, 4200.0f, -4200.0f, 3e38f};
  // Replace one coordinate of some points or origins with a bad value (4200 m
  // is over 16384 voxels at 0.25 m from roi_min on every axis: refused).
  for (std::size_t i = 0; i < 300; i += 3) {
    auto& v = (i % 2 ? c.pts : c.org)[3 * i + i % 3];
    v = bad[(i / 3) % 8];
  }
  check(c);
  // Every bad ray is counted, none reaches the grid (check_counts compared the
  // whole grid against the oracle, which visits nothing for them).
  const nr::Geo g = to_naive(c.geo);
  int dropped = 0;
  for (std::size_t i = 0; i < 300; ++i)
    if (nr::walk(g, &c.pts[3 * i], &c.org[3 * i], {}).flags & (nr::nonfinite | nr::far)) ++dropped;
  EXPECT_EQ(dropped, 100);
}

TEST_P(Raycast, GridShapesAndRings) {
  // Non-multiple-of-8 dims, ring offsets on every axis, a one-voxel-thick grid
  // (2-D storage: 8 x 8 x 1 bricks).
  const std::array<std::uint32_t, 3> dims[] = {{13, 9, 11}, {17, 8, 3}, {12, 10, 1}};
  const std::array<std::uint32_t, 3> rings[] = {{12, 8, 10}, {3, 0, 2}, {7, 9, 0}};
  for (int k = 0; k < 3; ++k) {
    Case c = random_case(20 + std::uint32_t(k), 400, k == 1);
    c.geo.dims = dims[k];
    c.geo.ring = rings[k];
    c.geo.roi_min = {0.5f, -0.25f, 1.0f};
    c.geo.resolution = 0.5f;
    SCOPED_TRACE(k);
    check(c);
  }
}

TEST_P(Raycast, TruncatedVisitListsAreFlagged) {
  Case c = random_case(30, 200, false);
  EXPECT_EQ(check_visits(c, 5), 0);
}

TEST_P(Raycast, SameGridsWhateverTheRayOrder) {
  // 6000 rays: above the batch size from which the CPU backend reorders rays.
  const std::size_t n = 6000;
  Case c = random_case(40, n, false);
  check_counts(c);
  std::vector<std::size_t> perm(n);
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), std::mt19937(41));
  Case d = c;
  for (std::size_t i = 0; i < perm.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      d.pts[3 * i + std::size_t(a)] = c.pts[3 * perm[i] + std::size_t(a)];
      d.org[3 * i + std::size_t(a)] = c.org[3 * perm[i] + std::size_t(a)];
    }
  const std::size_t size = c.geo.storage_size();
  auto run = [&](const Case& k) {
    Tensor tp = upload(k.pts, n), to = upload(k.org, n);
    Tensor hits = zeros(size), passes = zeros(size), stats = zeros(ops::kRayStats);
    ops::ray_count(ctx(), k.geo, tp, to, k.opt, hits, passes, stats);
    auto out = hits.download<std::uint32_t>();
    for (auto v : passes.download<std::uint32_t>()) out.push_back(v);
    for (auto v : stats.download<std::uint32_t>()) out.push_back(v);
    return out;
  };
  const auto a = run(c);
  EXPECT_TRUE(all_equal(run(d), a));
  EXPECT_TRUE(all_equal(run(c), a));
}

// Several scans of rays into one log-odds grid through marks + scan_logodds,
// against OctoMap's per-scan rule in the oracle; shuffled scans give the same
// grid; a touched list that is too short takes the full-grid path.
TEST_P(Raycast, PerScanLogOdds) {
  const GridGeometry geo = test_grid();
  const std::size_t size = geo.storage_size();
  const nr::Geo g = to_naive(geo);
  for (std::size_t cap : {std::size_t{200000}, std::size_t{50}}) {
    SCOPED_TRACE(cap);
    Tensor marks = zeros(size), touched = zeros(cap), hits = zeros(size), passes = zeros(size);
    Tensor L = ctx().tensor(DType::f32, {size}), L2 = ctx().tensor(DType::f32, {size});
    Tensor marks2 = zeros(size);
    ops::fill(ctx(), L, 0.0f);
    ops::fill(ctx(), L2, 0.0f);
    std::vector<float> want(size, 0.0f);
    ops::LogOddsParams lp;
    lp.l_min = -2.0f;  // reached within the test's scans
    lp.l_max = 3.5f;
    for (std::uint32_t scan = 1; scan <= 5; ++scan) {
      Case c = random_case(50 + scan, 400, scan % 2 == 0);
      c.opt.max_range = scan == 3 ? 4.0f : 0.0f;
      const std::size_t n = c.pts.size() / 3;
      Tensor tp = upload(c.pts, n), to = upload(c.org, c.org.size() / 3);
      Tensor stats = zeros(ops::kRayStats);
      ops::ScanMarks m{marks, touched, scan};
      // Marks only (stats counted by ray_mark), in two batches of the same scan.
      Tensor tp1 = tp.slice(0, 0, n / 2), tp2 = tp.slice(0, n / 2, n);
      Tensor to1 = c.org.size() == 3 ? to : to.slice(0, 0, n / 2), to2 = c.org.size() == 3 ? to : to.slice(0, n / 2, n);
      ops::ray_count(ctx(), geo, tp1, to1, c.opt, Tensor(), Tensor(), stats, &m);
      ops::ray_count(ctx(), geo, tp2, to2, c.opt, Tensor(), Tensor(), stats, &m);
      ops::scan_logodds(ctx(), geo, m, stats, L, lp);
      // The same scan shuffled, with counters too, into the second grid.
      Case d = c;
      std::mt19937 rng(scan);
      std::vector<std::size_t> perm(n);
      for (std::size_t i = 0; i < n; ++i) perm[i] = i;
      std::shuffle(perm.begin(), perm.end(), rng);
      for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
          d.pts[3 * i + std::size_t(a)] = c.pts[3 * perm[i] + std::size_t(a)];
          if (c.org.size() != 3) d.org[3 * i + std::size_t(a)] = c.org[3 * perm[i] + std::size_t(a)];
        }
      Tensor dp = upload(d.pts, n), dO = upload(d.org, d.org.size() / 3);
      Tensor stats2 = zeros(ops::kRayStats);
      ops::ScanMarks m2{marks2, touched, scan};
      ops::ray_count(ctx(), geo, dp, dO, d.opt, hits, passes, stats2, &m2);
      ops::scan_logodds(ctx(), geo, m2, stats2, L2, lp);

      nr::scan_logodds(g, c.pts, c.org, to_naive(c.opt), want, lp.l_occ, lp.l_free, lp.l_min, lp.l_max);
      const auto s = stats.download<std::uint32_t>();
      const auto s2 = stats2.download<std::uint32_t>();
      for (std::size_t k = 0; k < ops::kRayStats; ++k) EXPECT_EQ(s[k], s2[k]) << "stats[" << k << "] scan " << scan;
      std::size_t touched_want = 0;
      {
        std::vector<float> probe(size, 0.0f);
        nr::scan_logodds(g, c.pts, c.org, to_naive(c.opt), probe, 1.0f, 1.0f, 0.0f, 1.0f);
        for (float v : probe) touched_want += v != 0.0f;
      }
      EXPECT_EQ(s[ops::kTouched], touched_want) << "scan " << scan;
      EXPECT_EQ(s[ops::kTouchedOverflow], touched_want > cap ? touched_want - cap : 0) << "scan " << scan;
      EXPECT_TRUE(all_equal(L.download<float>(), want)) << "scan " << scan;
      EXPECT_TRUE(all_equal(L2.download<float>(), want)) << "shuffled, scan " << scan;
    }
  }
}

TEST_P(Raycast, PointCount) {
  Case c = random_case(60, 3000, true);
  c.geo.ring = {3, 35, 19};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.pts[7] = nan;
  c.pts[100] = std::numeric_limits<float>::infinity();
  c.pts[200] = 1e9f;
  // Points exactly on voxel boundaries (the voxel above) and on the ROI's far faces (outside).
  for (int i = 0; i < 20; ++i)
    for (int a = 0; a < 3; ++a) c.pts[3 * std::size_t(300 + i) + std::size_t(a)] = world(c.geo, a, i % 2 ? i : int(c.geo.dims[std::size_t(a)]) * (i % 4 == 0));
  const std::size_t n = 3000, size = c.geo.storage_size();
  Tensor tp = upload(c.pts, n), hits = zeros(size), stats = zeros(ops::kRayStats);
  ops::point_count(ctx(), c.geo, tp, hits, stats);
  const nr::Geo g = to_naive(c.geo);
  std::vector<std::uint32_t> want(size, 0);
  std::array<std::uint32_t, nr::kStats> ws{};
  for (std::size_t i = 0; i < n; ++i) {
    ++ws[0];
    nr::i64 q[3];
    const std::uint32_t f = nr::quantize(g, &c.pts[3 * i], q);
    if (f) {
      ++ws[f == nr::nonfinite ? 1 : 2];
      continue;
    }
    std::array<int, 3> v;
    for (int a = 0; a < 3; ++a) v[std::size_t(a)] = int(nr::floordiv(q[a], nr::kOne));
    if (!nr::inside(g, v)) {
      ++ws[6];
      continue;
    }
    ++ws[8];
    ++want[g.index(std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[2]))];
  }
  EXPECT_TRUE(all_equal(hits.download<std::uint32_t>(), want));
  const auto s = stats.download<std::uint32_t>();
  for (std::size_t k = 0; k < nr::kStats; ++k) EXPECT_EQ(s[k], ws[k]) << "stats[" << k << "]";
  EXPECT_EQ(ws[1], 2u);
  EXPECT_EQ(ws[2], 1u);
}

TEST_P(Raycast, EmptyBatch) {
  const GridGeometry geo = test_grid();
  const std::size_t size = geo.storage_size();
  Tensor tp = ctx().tensor(DType::f32, {0, 3}), to = ctx().tensor(DType::f32, {1, 3});
  to.upload(std::vector<float>{0, 0, 0});
  Tensor hits = zeros(size), passes = zeros(size), stats = zeros(ops::kRayStats);
  ops::ray_count(ctx(), geo, tp, to, {}, hits, passes, stats);
  for (auto v : stats.download<std::uint32_t>()) EXPECT_EQ(v, 0u);
}

TEST_P(Raycast, RejectsBadViews) {
  const GridGeometry geo = test_grid();
  const std::size_t size = geo.storage_size();
  Tensor tp = ctx().tensor(DType::f32, {4, 3}), to = ctx().tensor(DType::f32, {4, 3});
  Tensor hits = zeros(size), passes = zeros(size), stats = zeros(ops::kRayStats);
  EXPECT_NO_THROW(ops::ray_count(ctx(), geo, tp, to, {}, hits, passes, stats));
  EXPECT_THROW(ops::ray_count(ctx(), geo, ctx().tensor(DType::f32, {4, 2}), to, {}, hits, passes, stats), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, ctx().tensor(DType::f32, {3, 3}), {}, hits, passes, stats), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, ctx().tensor(DType::u32, {4, 3}), to, {}, hits, passes, stats), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, {}, zeros(size - 1), passes, stats), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, {}, ctx().tensor(DType::f32, {size}), passes, stats), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, {}, hits, passes, zeros(5)), Error);
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, {}, Tensor(), Tensor(), stats), Error);
  ops::RayOptions o;
  o.max_range = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, o, hits, passes, stats), Error);
  GridGeometry g2 = geo;
  g2.ring[1] = g2.dims[1];
  EXPECT_THROW(ops::ray_count(ctx(), g2, tp, to, {}, hits, passes, stats), Error);
  g2 = geo;
  g2.resolution = 0.f;
  EXPECT_THROW(ops::ray_count(ctx(), g2, tp, to, {}, hits, passes, stats), Error);
  ops::ScanMarks m{zeros(size), zeros(10), 0};
  EXPECT_THROW(ops::ray_count(ctx(), geo, tp, to, {}, Tensor(), Tensor(), stats, &m), Error);
  EXPECT_THROW(ops::ray_visits(ctx(), geo, tp, to, {}, ctx().tensor(DType::u32, {4, 3, 2}),
                               ctx().tensor(DType::u32, {4, 2}), stats),
               Error);
  EXPECT_THROW(ops::point_count(ctx(), geo, tp, zeros(size + 1), stats), Error);
  Tensor L = ctx().tensor(DType::u32, {size});
  m.scan = 1;
  EXPECT_THROW(ops::scan_logodds(ctx(), geo, m, stats, L), Error);
}

UMWELT_INSTANTIATE_BACKENDS(Raycast);

}  // namespace
}  // namespace umwelt::test
