// Ray casting against OctoMap (Debian liboctomap-dev) on every backend: the
// voxels a ray visits equal OctoMap's computeRayKeys plus the endpoint key, and
// occupancy after inserting the same scans equals OctoMap's node log-odds to
// 1e-5. The two differences docs/RAYCAST.md allows have their own tests:
//   - ties: rays through voxel edges or corners (decisions within 1e-4 voxel of
//     a tie), where our exact rule may choose differently from OctoMap's float
//     arithmetic. Random rays that are not ties must all agree; the tie rays
//     that differ are counted and printed.
//   - ROI clipping: a ray visits only the ROI, entering where it crosses it.
// Without OctoMap the tests skip, and fail under UMWELT_REQUIRE_PEERS=1 (CI).
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "reference/ray_tie.hpp"
#include "support/backends.hpp"
#include "umwelt/umwelt.hpp"

#if UMWELT_HAVE_OCTOMAP
#include <octomap/octomap.h>
#endif

namespace umwelt::test {
namespace {

using Voxel = std::array<int, 3>;
struct Ray {
  float o[3], e[3];
};

constexpr float kRes = 0.25f;
constexpr int kTreeMax = 32768;  // OctoMap's key of the voxel at coordinate 0

// Our visits (ROI coordinates, in order, endpoint last when it is a hit) for each ray.
std::vector<std::vector<Voxel>> our_visits(Context& ctx, const GridGeometry& g, const std::vector<Ray>& rays,
                                           const ops::RayOptions& opt) {
  const std::size_t n = rays.size(), cap = 4 * (g.dims[0] + g.dims[1] + g.dims[2]);
  std::vector<float> pts, org;
  for (const Ray& r : rays) {
    pts.insert(pts.end(), r.e, r.e + 3);
    org.insert(org.end(), r.o, r.o + 3);
  }
  Tensor tp = ctx.tensor(DType::f32, {n, 3}), to = ctx.tensor(DType::f32, {n, 3});
  Tensor visits = ctx.tensor(DType::u32, {n, cap, 3}), info = ctx.tensor(DType::u32, {n, 2});
  Tensor stats = ctx.tensor(DType::u32, {ops::kRayStats});
  tp.upload(pts);
  to.upload(org);
  ops::fill(ctx, stats, 0u);
  ops::ray_visits(ctx, g, tp, to, opt, visits, info, stats);
  const auto v = visits.download<std::uint32_t>();
  const auto in = info.download<std::uint32_t>();
  std::vector<std::vector<Voxel>> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(in[2 * i + 1] & ops::kRayTruncated, 0u) << "ray " << i;
    for (std::uint32_t k = 0; k < std::min<std::uint32_t>(in[2 * i], static_cast<std::uint32_t>(cap)); ++k) {
      const std::uint32_t* p = &v[(i * cap + k) * 3];
      out[i].push_back({int(p[0]), int(p[1]), int(p[2])});
    }
  }
  return out;
}

GridGeometry roi(float min, std::uint32_t dim) {
  GridGeometry g;
  g.roi_min = {min, min, min};
  g.resolution = kRes;
  g.dims = {dim, dim, dim};
  return g;
}

// Decision gap of a ray in voxels (reference/ray_tie.hpp) on its grid coordinates.
double tie_gap(const GridGeometry& g, const float* o, const float* e) {
  double a[3], b[3];
  for (int i = 0; i < 3; ++i) {
    a[i] = (double(o[i]) - g.roi_min[static_cast<std::size_t>(i)]) / g.resolution;
    b[i] = (double(e[i]) - g.roi_min[static_cast<std::size_t>(i)]) / g.resolution;
  }
  return reference::ray_tie_gap(a, b);
}

constexpr double kTie = 1e-4;  // voxels: closer than this to an edge or corner is a tie

#if UMWELT_HAVE_OCTOMAP
octomap::OcTree make_tree() {
  octomap::OcTree tree(kRes);
  tree.setProbHit(1.0 / (1.0 + std::exp(-1.38)));
  tree.setProbMiss(1.0 / (1.0 + std::exp(1.38)));
  tree.setClampingThresMin(1.0 / (1.0 + std::exp(4.0)));
  tree.setClampingThresMax(1.0 / (1.0 + std::exp(-4.0)));
  return tree;
}

// OctoMap's visits of a ray in our ROI coordinates: computeRayKeys, then the
// endpoint key (OctoMap's insertPointCloud marks it occupied) unless cut.
std::vector<Voxel> octomap_visits(octomap::OcTree& tree, const GridGeometry& g, const Ray& r, bool with_end) {
  const octomap::point3d o(r.o[0], r.o[1], r.o[2]), e(r.e[0], r.e[1], r.e[2]);
  octomap::KeyRay ray;
  std::vector<Voxel> out;
  if (!tree.computeRayKeys(o, e, ray)) return out;
  const int shift[3] = {kTreeMax + int(std::lround(g.roi_min[0] / kRes)), kTreeMax + int(std::lround(g.roi_min[1] / kRes)),
                        kTreeMax + int(std::lround(g.roi_min[2] / kRes))};
  auto add = [&](const octomap::OcTreeKey& k) {
    const Voxel v{int(k[0]) - shift[0], int(k[1]) - shift[1], int(k[2]) - shift[2]};
    for (int i = 0; i < 3; ++i)
      if (v[static_cast<std::size_t>(i)] < 0 || v[static_cast<std::size_t>(i)] >= int(g.dims[static_cast<std::size_t>(i)])) return;
    out.push_back(v);
  };
  for (const auto& k : ray) add(k);
  if (with_end) add(tree.coordToKey(e));
  return out;
}
#endif

class RaycastOctomap : public BackendTest {
 protected:
  void SetUp() override {
#if !UMWELT_HAVE_OCTOMAP
    if (peers_required()) GTEST_FAIL() << "UMWELT_REQUIRE_PEERS=1 but this build has no OctoMap (install liboctomap-dev)";
    GTEST_SKIP() << "OctoMap not found at configure time (install liboctomap-dev)";
#endif
  }

#if UMWELT_HAVE_OCTOMAP
  // Compares every ray; returns {differing tie rays, tie rays}. A differing
  // ray that is not a tie fails the test.
  std::pair<int, int> compare(const GridGeometry& g, const std::vector<Ray>& rays, const ops::RayOptions& opt,
                              const char* what) {
    octomap::OcTree tree = make_tree();
    const auto ours = our_visits(ctx(), g, rays, opt);
    int differ = 0, ties = 0, bad = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      Ray r = rays[i];
      bool cut = false;
      if (opt.max_range > 0) {  // OctoMap's own cut: origin + normalized direction * maxrange
        const octomap::point3d o(r.o[0], r.o[1], r.o[2]), e(r.e[0], r.e[1], r.e[2]);
        if ((e - o).norm() > opt.max_range) {
          const octomap::point3d ne = o + (e - o).normalized() * opt.max_range;
          r.e[0] = ne.x();
          r.e[1] = ne.y();
          r.e[2] = ne.z();
          cut = true;
        }
      }
      const auto theirs = octomap_visits(tree, g, r, !cut);
      const bool tie = tie_gap(g, r.o, r.e) < kTie;
      ties += tie;
      if (ours[i] == theirs) continue;
      if (tie) {
        ++differ;
      } else if (++bad <= 5) {
        ADD_FAILURE() << what << ": ray " << i << " (" << r.o[0] << "," << r.o[1] << "," << r.o[2] << ") -> (" << r.e[0]
                      << "," << r.e[1] << "," << r.e[2] << ") is no tie (gap " << tie_gap(g, r.o, r.e)
                      << " voxels) but visits " << ours[i].size() << " voxels here and " << theirs.size()
                      << " in OctoMap";
      }
    }
    EXPECT_EQ(bad, 0) << what;
    std::printf("[ octomap  ] %s on %s: %zu rays, %d ties, %d of them differ from OctoMap\n", what,
                GetParam().name.c_str(), rays.size(), ties, differ);
    return {differ, ties};
  }
#endif
};

std::vector<Ray> random_rays(std::uint32_t seed, std::size_t n, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<Ray> rays(n);
  for (auto& r : rays)
    for (int i = 0; i < 3; ++i) {
      r.o[i] = u(rng);
      r.e[i] = u(rng);
    }
  return rays;
}

TEST_P(RaycastOctomap, RandomRaysVisitOctomapsVoxels) {
#if UMWELT_HAVE_OCTOMAP
  const GridGeometry g = roi(-8.f, 64);
  const auto rays = random_rays(11, 3000, -7.99f, 7.99f);
  const auto [differ, ties] = compare(g, rays, {}, "random rays");
  EXPECT_LT(ties, 100) << "random rays should rarely be ties (59 of 3000 here)";
  EXPECT_LE(differ, ties);
#endif
}

TEST_P(RaycastOctomap, MaxRangeCutsLikeOctomap) {
#if UMWELT_HAVE_OCTOMAP
  const GridGeometry g = roi(-8.f, 64);
  ops::RayOptions opt;
  opt.max_range = 3.f;
  compare(g, random_rays(12, 2000, -7.99f, 7.99f), opt, "max range 3 m");
#endif
}

TEST_P(RaycastOctomap, EdgeAndCornerRaysAreTheOnlyOnesAllowedToDiffer) {
#if UMWELT_HAVE_OCTOMAP
  const GridGeometry g = roi(-8.f, 64);
  std::vector<Ray> rays;
  std::mt19937 rng(13);
  std::uniform_int_distribution<int> cell(-28, 27), len(-12, 12);
  for (int k = 0; k < 400; ++k) {
    Ray r;
    const int kind = k % 4;
    for (int i = 0; i < 3; ++i) r.o[i] = float(cell(rng)) * kRes;  // a voxel corner
    int d[3] = {len(rng), len(rng), len(rng)};
    if (kind == 0) d[1] = d[2] = 0, d[0] = d[0] ? d[0] : 3;          // along x, on an edge line
    if (kind == 1) {  // the diagonal: through voxel corners
      const int v = d[0] ? d[0] : 5;
      d[0] = d[1] = d[2] = v;
    }
    if (kind == 2) d[2] = 0;                                          // in a voxel face plane
    for (int i = 0; i < 3; ++i) r.e[i] = r.o[i] + float(d[i]) * kRes + (kind == 3 ? 0.5f * kRes : 0.f);
    if (kind == 3) for (int i = 0; i < 3; ++i) r.o[i] += 0.5f * kRes;  // voxel centres: ties mid-ray
    bool zero = true;
    for (int i = 0; i < 3; ++i) zero = zero && r.o[i] == r.e[i];
    if (!zero) rays.push_back(r);
  }
  // Axis-aligned rays off every boundary have no decision to tie on: all agree.
  for (int k = 0; k < 100; ++k) {
    Ray r;
    for (int i = 0; i < 3; ++i) r.o[i] = r.e[i] = (float(cell(rng)) + 0.3f) * kRes;
    r.e[k % 3] += float(len(rng) + 13) * 0.37f * kRes;
    rays.push_back(r);
  }
  const auto [differ, ties] = compare(g, rays, {}, "edge, corner and axis rays");
  EXPECT_GT(ties, 300) << "the constructed rays should be ties";
  EXPECT_LE(differ, ties);
#endif
}

TEST_P(RaycastOctomap, RaysCrossingTheRoiVisitOnlyItsVoxels) {
#if UMWELT_HAVE_OCTOMAP
  // A 32^3 ROI in the middle of the rays' 64^3 box: most rays start or end outside.
  const GridGeometry g = roi(-4.f, 32);
  const auto [differ, ties] = compare(g, random_rays(14, 3000, -7.99f, 7.99f), {}, "rays crossing a smaller ROI");
  EXPECT_LE(differ, ties);
#endif
}

TEST_P(RaycastOctomap, OccupancyAfterScansMatchesOctomap) {
#if UMWELT_HAVE_OCTOMAP
  const GridGeometry g = roi(-8.f, 64);
  octomap::OcTree tree = make_tree();
  Tensor hits = ctx().tensor(DType::u32, {g.storage_size()}), passes = ctx().tensor(DType::u32, {g.storage_size()});
  Tensor marks = ctx().tensor(DType::u32, {g.storage_size()}), logodds = ctx().tensor(DType::f32, {g.storage_size()});
  Tensor touched = ctx().tensor(DType::u32, {std::size_t{1} << 16}), stats = ctx().tensor(DType::u32, {ops::kRayStats});
  for (const Tensor* t : {&hits, &passes, &marks}) ops::fill(ctx(), *t, 0u);
  ops::fill(ctx(), logodds, 0.f);
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> u(-7.5f, 7.5f), dir(-1.f, 1.f), range(0.3f, 9.f);
  const float max_range = 6.f;
  int clamped_scans = 0;
  for (std::uint32_t scan = 1; scan <= 7; ++scan) {
    const float o[3] = {u(rng) * 0.5f, u(rng) * 0.5f, u(rng) * 0.5f};
    std::vector<float> pts;
    octomap::Pointcloud cloud;
    auto add = [&](const float* e) {
      // Ties (also at the max-range cut point) are compared in their own test.
      float d2 = 0, cut[3];
      for (int i = 0; i < 3; ++i) d2 += (e[i] - o[i]) * (e[i] - o[i]);
      for (int i = 0; i < 3; ++i) cut[i] = o[i] + (e[i] - o[i]) / std::sqrt(d2) * max_range;
      if (tie_gap(g, o, e) < kTie || (d2 > max_range * max_range && tie_gap(g, o, cut) < kTie)) return;
      for (int i = 0; i < 3; ++i) pts.push_back(e[i]);
      cloud.push_back(e[0], e[1], e[2]);
    };
    for (int k = 0; k < 500; ++k) {
      float d[3] = {dir(rng), dir(rng), dir(rng)};
      const float n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1e-3f, r = range(rng);
      float e[3];
      for (int i = 0; i < 3; ++i) e[i] = std::clamp(o[i] + d[i] / n * r, -7.9f, 7.9f);
      add(e);
    }
    const float wall[3] = {3.1f, -2.2f, 1.3f};  // hit by every scan: clamps at +4
    add(wall);
    clamped_scans += 1;
    octomap::point3d origin(o[0], o[1], o[2]);
    tree.insertPointCloud(cloud, origin, max_range);

    Tensor tp = ctx().tensor(DType::f32, {pts.size() / 3, 3}), to = ctx().tensor(DType::f32, {1, 3});
    tp.upload(pts);
    to.upload(std::vector<float>(o, o + 3));
    ops::fill(ctx(), stats, 0u);
    ops::RayOptions opt;
    opt.max_range = max_range;
    ops::ScanMarks m{marks, touched, scan};
    ops::ray_count(ctx(), g, tp, to, opt, hits, passes, stats, &m);
    ops::scan_logodds(ctx(), g, m, stats, logodds, {});
  }
  const auto ours = logodds.download<float>();
  int mismatched = 0, occupied = 0, free_ = 0, at_max = 0;
  for (std::uint32_t z = 0; z < g.dims[2]; ++z)
    for (std::uint32_t y = 0; y < g.dims[1]; ++y)
      for (std::uint32_t x = 0; x < g.dims[0]; ++x) {
        const octomap::point3d c(g.roi_min[0] + (float(x) + 0.5f) * kRes, g.roi_min[1] + (float(y) + 0.5f) * kRes,
                                 g.roi_min[2] + (float(z) + 0.5f) * kRes);
        const octomap::OcTreeNode* node = tree.search(c);
        const float want = node ? node->getLogOdds() : 0.f, got = ours[g.index(x, y, z)];
        if (std::fabs(want - got) > 1e-5f && ++mismatched <= 5)
          ADD_FAILURE() << "voxel " << x << "," << y << "," << z << ": log-odds " << got << ", OctoMap " << want;
        occupied += got > 0;
        free_ += got < 0;
        at_max += got >= 4.f - 1e-6f;
      }
  EXPECT_EQ(mismatched, 0);
  EXPECT_GT(occupied, 1000);
  EXPECT_GT(free_, 10000);
  EXPECT_GE(at_max, 1) << "the wall voxel is hit by all " << clamped_scans << " scans and must clamp at +4";
  std::printf("[ octomap  ] occupancy on %s: %d occupied, %d free voxels after 7 scans, all equal to OctoMap's\n",
              GetParam().name.c_str(), occupied, free_);
#endif
}

UMWELT_INSTANTIATE_BACKENDS(RaycastOctomap);

}  // namespace
}  // namespace umwelt::test
