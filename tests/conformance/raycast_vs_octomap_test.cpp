// The raycast traversal against a real peer, OctoMap (Debian liboctomap-dev):
// on every backend, the voxels ray_visits lists for a ray equal OctoMap's
// computeRayKeys plus the end key, at the same resolution, with the ROI large
// enough that nothing is clipped. Allowed to differ, and counted: rays that
// pass within 1e-4 voxel of a voxel edge or corner, or end that close to a
// boundary, where OctoMap's float/double arithmetic and our 2^-15-voxel
// fixed point may order the steps differently (exact ties: the documented
// tie rule z, y, x; OctoMap's comparisons prefer the same order).
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "support/backends.hpp"

namespace umwelt::test {
namespace {

constexpr double kNearTie = 1e-4;  // voxels

// True when the ray (grid coordinates, voxel units) passes within kNearTie
// of a voxel edge (where it crosses a boundary plane of one axis, another
// axis' coordinate is that close to a boundary), or an end lies that close to
// a boundary: there float arithmetic may order the steps either way.
bool near_tie(const double o[3], const double e[3]) {
  auto off = [](double c) { return std::fabs(c - std::round(c)); };
  for (int a = 0; a < 3; ++a)
    if (off(o[a]) < kNearTie || off(e[a]) < kNearTie) return true;
  for (int a = 0; a < 3; ++a) {
    const double d = e[a] - o[a];
    if (d == 0) continue;
    const double lo = std::min(o[a], e[a]), hi = std::max(o[a], e[a]);
    for (double b = std::floor(lo) + 1; b <= hi; b += 1) {
      const double t = (b - o[a]) / d;
      for (int c = 0; c < 3; ++c)
        if (c != a && off(o[c] + t * (e[c] - o[c])) < kNearTie) return true;
    }
  }
  return false;
}

class RaycastVsOctomap : public BackendTest {
 protected:
  // Compares n rays; returns {compared, differing among near-tie rays}; fails on
  // any difference of a ray that is not near a tie.
  // max_range > 0: rays longer than it are compared with OctoMap's
  // insertPointCloud cut, computeRayKeys(origin, origin + direction * max_range)
  // without an end key.
  std::pair<int, int> compare(const std::vector<float>& org, const std::vector<float>& pts, const GridGeometry& g,
                              float max_range = 0.f) {
    const std::size_t n = pts.size() / 3, max_visits = 3 * 64 + 4;
    Tensor tp = ctx().tensor(DType::f32, {n, 3}), to = ctx().tensor(DType::f32, {n, 3});
    tp.upload(pts);
    to.upload(org);
    Tensor visits = ctx().tensor(DType::u32, {n, max_visits, 3}), info = ctx().tensor(DType::u32, {n, 2});
    Tensor stats = ctx().tensor(DType::u32, {ops::kRayStats});
    ops::fill(ctx(), stats, 0u);
    ops::RayOptions opt;
    opt.max_range = max_range;
    ops::ray_visits(ctx(), g, tp, to, opt, visits, info, stats);
    const auto vis = visits.download<std::uint32_t>();
    const auto inf = info.download<std::uint32_t>();
    octomap::OcTree tree(g.resolution);
    int key0[3];
    for (int a = 0; a < 3; ++a)
      key0[a] = int(std::lround(g.roi_min[std::size_t(a)] / g.resolution)) + 32768;  // roi_min on the lattice
    int compared = 0, tie_diff = 0, bad = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const octomap::point3d po(org[3 * i], org[3 * i + 1], org[3 * i + 2]);
      octomap::point3d pe(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
      const float len = (pe - po).norm();
      const bool cut = max_range > 0.f && len > max_range;
      if (cut) pe = po + (pe - po).normalized() * max_range;  // as insertPointCloud does
      octomap::KeyRay ray;
      octomap::OcTreeKey end_key;
      if (!tree.computeRayKeys(po, pe, ray) || !tree.coordToKeyChecked(pe, end_key)) continue;
      if ((inf[2 * i + 1] & (ops::kRayNonFinite | ops::kRayFar | ops::kRayZero)) != 0) continue;
      std::vector<std::array<int, 3>> want;
      for (const auto& k : ray) want.push_back({int(k[0]), int(k[1]), int(k[2])});
      if (!cut) want.push_back({int(end_key[0]), int(end_key[1]), int(end_key[2])});
      std::vector<std::array<int, 3>> got;
      for (std::size_t k = 0; k < std::min<std::size_t>(inf[2 * i], max_visits); ++k)
        got.push_back({int(vis[(i * max_visits + k) * 3]) + key0[0], int(vis[(i * max_visits + k) * 3 + 1]) + key0[1],
                       int(vis[(i * max_visits + k) * 3 + 2]) + key0[2]});
      ++compared;
      const bool flags_ok = cut ? (inf[2 * i + 1] & ops::kRayCut) != 0 : (inf[2 * i + 1] & ops::kRayHit) != 0;
      if (got == want && flags_ok) continue;
      double go[3], ge[3];
      for (int a = 0; a < 3; ++a) {
        go[a] = (double(po(unsigned(a))) - g.roi_min[std::size_t(a)]) / g.resolution;
        ge[a] = (double(pe(unsigned(a))) - g.roi_min[std::size_t(a)]) / g.resolution;
      }
      // Also ambiguous: a length within 1e-4 voxel of max_range (cut or not).
      const bool at_range = max_range > 0.f && std::fabs(double(len) - max_range) < kNearTie * g.resolution;
      if (at_range || near_tie(go, ge)) {
        ++tie_diff;
      } else if (++bad <= 5) {
        ADD_FAILURE() << "ray " << i << " (" << po << ") -> (" << pe << "): " << got.size() << " voxels, OctoMap "
                      << want.size();
      }
    }
    EXPECT_EQ(bad, 0);
    return {compared, tie_diff};
  }
};

GridGeometry roi() {
  GridGeometry g;
  g.roi_min = {-8.0f, -6.0f, -4.0f};  // on OctoMap's lattice (multiples of the resolution)
  g.resolution = 0.25f;
  g.dims = {64, 64, 64};
  return g;
}

TEST_P(RaycastVsOctomap, RandomRaysEqualComputeRayKeys) {
  const GridGeometry g = roi();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.02f, 0.98f);
  std::vector<float> org, pts;
  for (int i = 0; i < 3000; ++i)
    for (int a = 0; a < 3; ++a) {
      const float lo = g.roi_min[std::size_t(a)], span = 64 * g.resolution;
      org.push_back(lo + u(rng) * span);
      pts.push_back(lo + u(rng) * span);
    }
  const auto [compared, tie_diff] = compare(org, pts, g);
  EXPECT_GE(compared, 2990);
  // Random rays: near-tie differences are rare (counted, printed).
  EXPECT_LE(tie_diff, compared / 100);
  std::printf("[ octomap  ] random rays: %d compared, %d near-tie rays differ\n", compared, tie_diff);
  const auto [cut_compared, cut_tie_diff] = compare(org, pts, g, 4.0f);
  EXPECT_GE(cut_compared, 2990);
  EXPECT_LE(cut_tie_diff, cut_compared / 100);
  std::printf("[ octomap  ] random rays, max range 4 m: %d compared, %d near-tie rays differ\n", cut_compared,
              cut_tie_diff);
}

TEST_P(RaycastVsOctomap, AxisAlignedAndLatticeRays) {
  // Rays along axes and between voxel centres (no exact ties), and rays
  // through voxel corners and edges (exact ties: the tie rule may differ from
  // OctoMap's float arithmetic; counted).
  const GridGeometry g = roi();
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> c(2, 61);
  std::vector<float> org, pts;
  for (int i = 0; i < 1500; ++i) {
    const bool centres = i % 2 == 0;
    const int axis = int(rng() % 3);
    for (int a = 0; a < 3; ++a) {
      const float lo = g.roi_min[std::size_t(a)];
      const double off = centres ? 0.5 : 0.0;
      const int s = c(rng);
      const int e = (i % 3 == 0 && a != axis) ? s : c(rng);  // every third ray along an axis
      org.push_back(static_cast<float>(lo + (s + off) * g.resolution));
      pts.push_back(static_cast<float>(lo + (e + off) * g.resolution));
    }
  }
  const auto [compared, tie_diff] = compare(org, pts, g);
  EXPECT_GE(compared, 1400);
  std::printf("[ octomap  ] lattice rays: %d compared, %d (exact or near) tie rays differ\n", compared, tie_diff);
}

// Per-scan log-odds: the same scans through insertPointCloud and through
// ray_count with marks + scan_logodds, with OctoMap's own log-odds and
// clamping values, give the same log-odds in every ROI voxel to 1e-5 (0 where
// OctoMap has no node). Rays near a tie are left out of both (see above).
TEST_P(RaycastVsOctomap, PerScanLogOddsEqualInsertPointCloud) {
  const GridGeometry g = roi();
  const std::size_t size = g.storage_size();
  octomap::OcTree tree(g.resolution);
  tree.setProbHit(0.799f);   // log-odds ~1.38
  tree.setProbMiss(0.201f);  // ~ -1.38
  tree.setClampingThresMin(0.12f);
  tree.setClampingThresMax(0.97f);
  ops::LogOddsParams lp;
  lp.l_occ = tree.getProbHitLog();
  lp.l_free = tree.getProbMissLog();
  lp.l_min = tree.getClampingThresMinLog();
  lp.l_max = tree.getClampingThresMaxLog();
  Tensor marks = ctx().tensor(DType::u32, {size}), touched = ctx().tensor(DType::u32, {size});
  Tensor L = ctx().tensor(DType::f32, {size});
  ops::fill(ctx(), marks, 0u);
  ops::fill(ctx(), L, 0.0f);
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(0.05f, 0.95f), c(0.35f, 0.65f);
  const float span = 64 * g.resolution;
  int used = 0;
  for (std::uint32_t scan = 1; scan <= 6; ++scan) {
    float o[3];
    for (int a = 0; a < 3; ++a) o[a] = g.roi_min[std::size_t(a)] + c(rng) * span;
    octomap::Pointcloud cloud;
    std::vector<float> pts;
    for (int i = 0; i < 1500; ++i) {
      float p[3];
      double go[3], ge[3];
      for (int a = 0; a < 3; ++a) {
        p[a] = g.roi_min[std::size_t(a)] + u(rng) * span;
        go[a] = (double(o[a]) - g.roi_min[std::size_t(a)]) / g.resolution;
        ge[a] = (double(p[a]) - g.roi_min[std::size_t(a)]) / g.resolution;
      }
      if (near_tie(go, ge)) continue;
      cloud.push_back(p[0], p[1], p[2]);
      pts.insert(pts.end(), p, p + 3);
    }
    used += int(cloud.size());
    tree.insertPointCloud(cloud, octomap::point3d(o[0], o[1], o[2]));
    const std::size_t n = pts.size() / 3;
    Tensor tp = ctx().tensor(DType::f32, {n, 3}), to = ctx().tensor(DType::f32, {1, 3});
    tp.upload(pts);
    to.upload(std::vector<float>(o, o + 3));
    Tensor stats = ctx().tensor(DType::u32, {ops::kRayStats});
    ops::fill(ctx(), stats, 0u);
    ops::ScanMarks m{marks, touched, scan};
    ops::ray_count(ctx(), g, tp, to, {}, Tensor(), Tensor(), stats, &m);
    ops::scan_logodds(ctx(), g, m, stats, L, lp);
  }
  EXPECT_GT(used, 8500);
  const auto got = L.download<float>();
  int key0[3];
  for (int a = 0; a < 3; ++a) key0[a] = int(std::lround(g.roi_min[std::size_t(a)] / g.resolution)) + 32768;
  int bad = 0, nodes = 0;
  for (std::uint32_t z = 0; z < g.dims[2]; ++z)
    for (std::uint32_t y = 0; y < g.dims[1]; ++y)
      for (std::uint32_t x = 0; x < g.dims[0]; ++x) {
        const octomap::OcTreeKey key(octomap::key_type(int(x) + key0[0]), octomap::key_type(int(y) + key0[1]),
                                     octomap::key_type(int(z) + key0[2]));
        const octomap::OcTreeNode* node = tree.search(key);
        const float want = node ? node->getLogOdds() : 0.0f;
        nodes += node != nullptr;
        const float have = got[g.index(x, y, z)];
        if (!(std::fabs(have - want) <= 1e-5f) && ++bad <= 5)
          ADD_FAILURE() << "voxel (" << x << ", " << y << ", " << z << "): " << have << ", OctoMap " << want;
      }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(nodes, 10000);
}

UMWELT_INSTANTIATE_BACKENDS(RaycastVsOctomap);

}  // namespace
}  // namespace umwelt::test
