// Conformance of the label family on every backend: frame sums, stats, merged
// class sums, counts and labels equal the exact-rational oracle
// (tests/reference/label.hpp) bit for bit, whatever the pixel order; bad
// pixels are counted and change nothing; bad arguments throw and name the input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "reference/label.hpp"
#include "support/backends.hpp"
#include "support/compare.hpp"

namespace umwelt::test {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::uint32_t kW = 64, kH = 48;

struct Scene {
  GridGeometry geo;
  naive::ElevGrid ref;
  std::vector<float> max_z;  // storage order
};

struct Pose {
  ops::PinholeCamera cam;
  naive::LabelCamera ref;
};

// R = [right | down | forward] for a camera at (x, y, z) heading `yaw`
// (radians from +x), pitched `pitch` down (negative: up), rolled `roll`.
Pose pose(float x, float y, float z, double yaw, double pitch, double roll, float fx, float fy, float cx, float cy) {
  const double f[3] = {std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), -std::sin(pitch)};
  const double r0[3] = {std::sin(yaw), -std::cos(yaw), 0.0};
  const double d0[3] = {f[1] * r0[2] - f[2] * r0[1], f[2] * r0[0] - f[0] * r0[2], f[0] * r0[1] - f[1] * r0[0]};
  double r[3], d[3];
  for (int a = 0; a < 3; ++a) {  // roll about the forward axis
    r[a] = std::cos(roll) * r0[a] + std::sin(roll) * d0[a];
    d[a] = -std::sin(roll) * r0[a] + std::cos(roll) * d0[a];
  }
  Pose p;
  p.cam.fx = p.ref.fx = fx;
  p.cam.fy = p.ref.fy = fy;
  p.cam.cx = p.ref.cx = cx;
  p.cam.cy = p.ref.cy = cy;
  const float t[3] = {x, y, z};
  for (std::size_t a = 0; a < 3; ++a) {
    p.cam.world_from_camera[4 * a + 0] = float(r[a]);
    p.cam.world_from_camera[4 * a + 1] = float(d[a]);
    p.cam.world_from_camera[4 * a + 2] = float(f[a]);
    p.cam.world_from_camera[4 * a + 3] = t[a];
  }
  p.ref.m = p.cam.world_from_camera;
  return p;
}

class LabelProjection : public BackendTest {
 protected:
  static Scene grid(std::array<float, 3> roi, float res, std::uint32_t nx, std::uint32_t ny, std::uint32_t rx,
                    std::uint32_t ry) {
    Scene s;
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
    s.max_z.assign(s.ref.storage(), -kInf);
    return s;
  }

  // A sloped ground with unknown cells and a box obstacle.
  static Scene random_scene(std::uint32_t seed) {
    std::mt19937 rng(seed);
    Scene s = grid({-3.1f, 2.7f, -1.3f}, seed % 2 ? 0.25f : 0.2f, 37 + seed % 5, 29 + seed % 3, 5, 11);
    std::uniform_real_distribution<float> noise(-0.05f, 0.05f), slope(-0.15f, 0.15f);
    const float sx = slope(rng), sy = slope(rng);
    const std::uint32_t bx = rng() % 20, by = rng() % 15;
    for (std::uint32_t y = 0; y < s.ref.dims[1]; ++y)
      for (std::uint32_t x = 0; x < s.ref.dims[0]; ++x) {
        if (rng() % 5 == 0) continue;  // unknown
        float z = sx * float(x) * s.ref.res + sy * float(y) * s.ref.res + noise(rng) - 1.f;
        if (x >= bx && x < bx + 6 && y >= by && y < by + 4) z += 1.5f;  // the box
        s.max_z[s.ref.index(x, y)] = z;
      }
    return s;
  }

  static Pose random_pose(const Scene& s, std::mt19937& rng) {
    const float w = float(s.geo.dims[0]) * s.geo.resolution, h = float(s.geo.dims[1]) * s.geo.resolution;
    // Inside the ROI and up to 6 m outside it (looking in, or away).
    std::uniform_real_distribution<float> ux(s.geo.roi_min[0] - 6.f, s.geo.roi_min[0] + w + 6.f),
        uy(s.geo.roi_min[1] - 6.f, s.geo.roi_min[1] + h + 6.f), uz(0.f, 3.f), uf(25.f, 70.f), uc(-4.f, 4.f);
    std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi), pitch(-0.5, 1.2),
        roll(-0.2, 0.2);
    const float fx = uf(rng);
    return pose(ux(rng), uy(rng), uz(rng), yaw(rng), pitch(rng), roll(rng), fx, fx * (0.9f + 0.2f * float(rng() % 2)),
                float(kW) / 2 + uc(rng), float(kH) / 2 + uc(rng));
  }

  // Log-probabilities in [-20, 1] (both clamps), some pixels NaN or +-Inf.
  static std::vector<float> random_logp(std::size_t k, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-20.f, 1.f);
    std::vector<float> lp(k * kW * kH);
    for (float& x : lp) x = u(rng);
    const float odd[3] = {kNaN, kInf, -kInf};
    for (int i = 0; i < 60; ++i) lp[rng() % lp.size()] = odd[i % 3];
    return lp;
  }

  Tensor upload_f32(const std::vector<float>& v, Shape shape) {
    Tensor t = ctx().tensor(DType::f32, shape);
    t.upload(v);
    return t;
  }
  Tensor upload_u32(const std::vector<std::uint32_t>& v, Shape shape) {
    Tensor t = ctx().tensor(DType::u32, shape);
    t.upload(v);
    return t;
  }

  struct Device {
    Tensor max_z, frame, stats;
  };
  Device device(const Scene& s, std::size_t k) {
    const std::size_t n = s.geo.storage_size();
    Device d{upload_f32(s.max_z, {n}), ctx().tensor(DType::i32, {k + 1, n}), ctx().tensor(DType::u32, {4})};
    ops::label_frame_clear(ctx(), d.frame);
    ops::fill(ctx(), d.stats, 0u);
    return d;
  }

  static std::vector<std::uint32_t> stats_of(const naive::LabelFrame& f) {
    return std::vector<std::uint32_t>(f.stats, f.stats + 4);
  }
};

TEST_P(LabelProjection, RandomScenesMatchTheOracle) {
  std::uint32_t totals[4] = {0, 0, 0, 0};
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    const Scene s = random_scene(seed);
    std::mt19937 rng(seed * 7919u);
    const std::size_t k = seed % 3 == 0 ? 32 : (seed % 3 == 1 ? 8 : 3);
    const std::uint32_t stride = seed % 2 ? 1 : 3;
    const float depth = 4.f + float(rng() % 12);
    const Pose p = random_pose(s, rng);
    const std::vector<float> lp = random_logp(k, seed);
    Device d = device(s, k);
    const Tensor logp = upload_f32(lp, seed % 2 ? Shape{k, kH, kW} : Shape{1, k, kH, kW});
    ops::label_project(ctx(), s.geo, d.max_z, logp, p.cam, d.frame, d.stats, {depth, stride});
    naive::LabelFrame want(k, s.ref.storage());
    naive::label_project_logp(s.ref, s.max_z, p.ref, depth, lp, kW, kH, stride, want);
    EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums)) << "seed " << seed;
    EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), stats_of(want))) << "seed " << seed;
    for (int i = 0; i < 4; ++i) totals[i] += want.stats[i];
  }
  // The test means something: pixels landed, met nothing, were bad, missed the ROI.
  for (int i = 0; i < 4; ++i) EXPECT_GT(totals[i], 0u) << "stat " << i;
  std::printf("label projection stats over the scenes: %u landed, %u met nothing, %u bad, %u missed the ROI\n",
              totals[0], totals[1], totals[2], totals[3]);
}

TEST_P(LabelProjection, RaysFromOutsideUpwardsAndBeyondTheRoi) {
  const Scene s = random_scene(3);
  const std::size_t k = 4;
  const std::vector<float> lp = random_logp(k, 5);
  const float w = float(s.geo.dims[0]) * s.geo.resolution;
  // From outside the ROI looking in; looking up at the sky; looking away from the ROI.
  const Pose poses[] = {pose(s.geo.roi_min[0] - 3.f, s.geo.roi_min[1] + 3.f, 1.5f, 0.0, 0.25, 0.0, 40, 40, 32, 24),
                        pose(s.geo.roi_min[0] + 3.f, s.geo.roi_min[1] + 3.f, 0.5f, 0.7, -0.9, 0.0, 40, 40, 32, 24),
                        pose(s.geo.roi_min[0] + w - 1.f, s.geo.roi_min[1] + 3.f, 1.5f, 0.0, 0.1, 0.0, 30, 30, 32, 24)};
  for (std::size_t i = 0; i < 3; ++i) {
    Device d = device(s, k);
    ops::label_project(ctx(), s.geo, d.max_z, upload_f32(lp, {k, kH, kW}), poses[i].cam, d.frame, d.stats, {12.f, 1});
    naive::LabelFrame want(k, s.ref.storage());
    naive::label_project_logp(s.ref, s.max_z, poses[i].ref, 12.f, lp, kW, kH, 1, want);
    EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums)) << "pose " << i;
    EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), stats_of(want))) << "pose " << i;
    if (i == 0) {
      EXPECT_GT(want.stats[0], 0u);  // entering from outside, it lands
    } else if (i == 1) {
      EXPECT_EQ(want.stats[0], 0u);  // the sky: nothing lands
      EXPECT_EQ(want.stats[1] + want.stats[2], kW * kH);
    } else {
      EXPECT_GT(want.stats[1], 0u);  // rays leave the ROI
    }
  }
}

TEST_P(LabelProjection, WalksOverWholeBlocksAsTheOracleWalksCells) {
  // The walk passes over bricks (8 x 8 cells) and super-blocks (64 x 64) whose
  // max lies below the ray (umwelt_label.h): maps of several super-blocks with
  // dims cut mid-brick and mid-super-block, rings that put the storage's wrap
  // inside the ROI, whole unknown and NaN regions, low ground with walls and
  // one tall spike; per map a random pose, a high camera looking across the
  // wrap, and a low camera looking up at a wall (rays that enter a block below
  // its max and leave it above): every frame equals the cell-by-cell oracle's.
  std::uint32_t totals[3] = {0, 0, 0};
  for (std::uint32_t seed = 21; seed <= 24; ++seed) {
    std::mt19937 rng(seed);
    const std::uint32_t nx = 8 * (18 + rng() % 8) + 3, ny = 8 * (16 + rng() % 8) + 5;  // not multiples of 8
    Scene s = grid({-20.f, -15.f, -2.f}, 0.25f, nx, ny, nx / 2 + rng() % 9, ny / 3 + rng() % 9);
    std::uniform_real_distribution<float> noise(-0.03f, 0.03f);
    const std::uint32_t hole_x = rng() % nx, hole_y = rng() % ny, wall = 100 + rng() % 20;
    for (std::uint32_t y = 0; y < ny; ++y)
      for (std::uint32_t x = 0; x < nx; ++x) {
        const std::uint32_t dx = x > hole_x ? x - hole_x : hole_x - x, dy = y > hole_y ? y - hole_y : hole_y - y;
        if (dx < 30 && dy < 25) continue;  // a large unknown region: whole bricks and more
        float z = -1.f + 0.01f * float(x % 97) + noise(rng);
        if (x == wall && y % 50 < 40) z += 2.5f;  // walls across x
        if (x == 77 && y == 55) z += 6.f;         // one tall spike raises one super-block
        if (y % 41 == 7 && x % 13 < 3) z = kNaN;  // NaN cells never meet the surface
        s.max_z[s.ref.index(x, y)] = z;
      }
    const float w = float(nx) * s.geo.resolution, h = float(ny) * s.geo.resolution;
    const float x0 = s.geo.roi_min[0], y0 = s.geo.roi_min[1], wall_x = x0 + float(wall) * s.geo.resolution;
    std::uniform_real_distribution<float> ux(x0 - 5.f, x0 + w + 5.f), uy(y0 - 5.f, y0 + h + 5.f);
    std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi), pitch(-0.2, 0.6);
    const Pose poses[] = {
        pose(ux(rng), uy(rng), 0.5f + float(rng() % 40) * 0.1f, yaw(rng), pitch(rng), 0.05, 30, 30, 32, 24),
        pose(x0 + 1.f, y0 + 2.f + float(rng() % 8), 8.f + float(rng() % 8), 0.5 + 0.1 * double(rng() % 4), 0.25,
             0.0, 30, 30, 32, 24),
        pose(wall_x - 6.f - float(rng() % 6), y0 + 3.f + float(rng() % 5), 0.2f, 0.05 * double(rng() % 3), -0.15,
             0.0, 40, 40, 32, 24)};
    const std::size_t k = 3;
    const std::vector<float> lp = random_logp(k, seed);
    const float depth = 60.f;
    for (std::size_t i = 0; i < 3; ++i) {
      Device d = device(s, k);
      ops::label_project(ctx(), s.geo, d.max_z, upload_f32(lp, {k, kH, kW}), poses[i].cam, d.frame, d.stats,
                         {depth, 1});
      naive::LabelFrame want(k, s.ref.storage());
      naive::label_project_logp(s.ref, s.max_z, poses[i].ref, depth, lp, kW, kH, 1, want);
      EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums)) << "seed " << seed << " pose " << i;
      EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), stats_of(want))) << "seed " << seed << " pose " << i;
      for (int j = 0; j < 3; ++j) totals[j] += want.stats[j];
    }
  }
  for (int i = 0; i < 3; ++i) EXPECT_GT(totals[i], 0u) << "stat " << i;  // landed, met nothing, bad
}

TEST_P(LabelProjection, RaysThroughBlockCornersTieAsTheWalker) {
  // A camera on a cell corner looking along +x, 1.5 m up, with pixel column 0
  // at 45 degrees (direction (1, 1, -v / 8) exactly): those rays cross x and y
  // cell boundaries at the same parameter at every corner, where the walker
  // steps y first, and the ring puts block corners on them (physical x - y
  // = 0 mod 64 along the ray). The ground is low except in the cells a ray
  // enters by a tied y step at a block corner (physical x = 7 mod 8, y = 8
  // mod 16): a ray passes over a low brick and meets the next brick's high
  // cell at the corner itself (a cell it crosses with zero length), which the
  // walker visits only because y steps first; the storage's x wrap (dims 203,
  // cut mid-brick) lies ahead too.
  Scene s = grid({0.f, 0.f, -1.f}, 0.25f, 203, 181, 101, 41);
  for (std::uint32_t y = 0; y < 181; ++y)
    for (std::uint32_t x = 0; x < 203; ++x) {
      const std::uint32_t px = (x + 101) % 203, py = (y + 41) % 181;
      s.max_z[s.ref.index(x, y)] = px % 8 == 7 && py % 16 == 8 ? -0.5f : -1.f;
    }
  ops::PinholeCamera cam;
  cam.fx = cam.fy = 8.f;
  cam.cx = 8.5f;  // u = 0: (0.5 - 8.5) / 8 = -1
  cam.cy = 0.5f;  // v: (v + 0.5 - 0.5) / 8 = v / 8
  // right = -y, down = -z, forward = +x; the camera at ROI cell corner (80, 12)
  cam.world_from_camera = {0, 0, 1, 20.f, -1, 0, 0, 3.f, 0, -1, 0, 1.5f};
  naive::LabelCamera ref;
  ref.fx = ref.fy = 8.f;
  ref.cx = 8.5f;
  ref.cy = 0.5f;
  ref.m = cam.world_from_camera;
  const std::size_t k = 2, w = 16, hgt = 48;
  std::vector<float> lp(k * w * hgt, -0.7f);
  Device d = device(s, k);
  ops::label_project(ctx(), s.geo, d.max_z, upload_f32(lp, {k, hgt, w}), cam, d.frame, d.stats, {40.f, 1});
  naive::LabelFrame want(k, s.ref.storage());
  naive::label_project_logp(s.ref, s.max_z, ref, 40.f, lp, w, hgt, 1, want);
  EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums));
  EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), stats_of(want)));
  EXPECT_GT(want.stats[0], hgt * w / 2);
}

TEST_P(LabelProjection, LabelImagesMatchTheOracle) {
  for (std::uint32_t seed = 11; seed <= 13; ++seed) {
    const Scene s = random_scene(seed);
    std::mt19937 rng(seed);
    const std::uint32_t k = seed == 12 ? 2 : 8, stride = seed == 13 ? 3 : 1;
    const float confidence = seed == 12 ? 0.97f : 0.6f;
    const Pose p = random_pose(s, rng);
    std::vector<std::uint32_t> ids(kW * kH);
    for (auto& id : ids) id = rng() % (k + 2);  // some >= classes: bad
    Device d = device(s, k);
    ops::label_project_ids(ctx(), s.geo, d.max_z, upload_u32(ids, {kH, kW}), k, confidence, p.cam, d.frame, d.stats,
                           {10.f, stride});
    naive::LabelFrame want(k, s.ref.storage());
    naive::label_project_ids(s.ref, s.max_z, p.ref, 10.f, ids, confidence, kW, kH, stride, want);
    EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums)) << "seed " << seed;
    EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), stats_of(want))) << "seed " << seed;
    EXPECT_GT(want.stats[2], 0u);
  }
}

TEST_P(LabelProjection, HalvesOfTheImageGiveTheSameFrame) {
  // Two calls, each with the other half of the pixels bad (a checkerboard),
  // add up to the frame of one call with every pixel: order does not matter.
  const Scene s = random_scene(4);
  std::mt19937 rng(4);
  const std::size_t k = 8;
  const Pose p = pose(s.geo.roi_min[0] + 2.f, s.geo.roi_min[1] + 3.f, 1.5f, 0.6, 0.35, 0.0, 40, 40, 32, 24);
  std::vector<float> lp(k * kW * kH);
  std::uniform_real_distribution<float> u(-12.f, 0.f);
  for (float& x : lp) x = u(rng);
  std::vector<float> even = lp, odd = lp;
  for (std::uint32_t v = 0; v < kH; ++v)
    for (std::uint32_t x = 0; x < kW; ++x) ((x + v) % 2 ? even : odd)[std::size_t(v) * kW + x] = kNaN;
  Device whole = device(s, k), halves = device(s, k);
  ops::label_project(ctx(), s.geo, whole.max_z, upload_f32(lp, {k, kH, kW}), p.cam, whole.frame, whole.stats);
  ops::label_project(ctx(), s.geo, halves.max_z, upload_f32(odd, {k, kH, kW}), p.cam, halves.frame, halves.stats);
  ops::label_project(ctx(), s.geo, halves.max_z, upload_f32(even, {k, kH, kW}), p.cam, halves.frame, halves.stats);
  const auto a = whole.frame.download<std::int32_t>();
  EXPECT_TRUE(all_equal(halves.frame.download<std::int32_t>(), a));
  const auto sw = whole.stats.download<std::uint32_t>(), sh = halves.stats.download<std::uint32_t>();
  EXPECT_EQ(sh[0], sw[0]);
  EXPECT_EQ(sh[2], std::uint32_t(kW * kH));  // each call skipped the other half
  EXPECT_GT(sw[0], 100u);
  naive::LabelFrame want(k, s.ref.storage());
  naive::label_project_logp(s.ref, s.max_z, p.ref, 40.f, lp, kW, kH, 1, want);
  EXPECT_TRUE(all_equal(a, want.sums));
}

TEST_P(LabelProjection, TwoFramesMergedInSequence) {
  const Scene s = random_scene(5);
  const std::size_t k = 8, n = s.geo.storage_size();
  Device d = device(s, k);
  Tensor sums = ctx().tensor(DType::f32, {k, n}), counts = ctx().tensor(DType::u32, {n}),
         labels = ctx().tensor(DType::u32, {n});
  ops::fill(ctx(), sums, 0.0);
  ops::fill(ctx(), counts, 0u);
  naive::LabelFrame want(k, n);
  std::vector<float> wsums(k * n, 0.f);
  std::vector<std::uint32_t> wcounts(n, 0), wlabels(n, 0);
  std::mt19937 rng(99);
  for (int frame = 0; frame < 2; ++frame) {
    const Pose p = pose(s.geo.roi_min[0] + 1.f + 3.f * float(frame), s.geo.roi_min[1] + 2.f, 1.5f, 0.5 + 0.3 * frame,
                        0.4, 0.05, 35, 36, 31.5f, 24.25f);
    const std::vector<float> lp = random_logp(k, 40u + std::uint32_t(frame));
    ops::label_project(ctx(), s.geo, d.max_z, upload_f32(lp, {k, kH, kW}), p.cam, d.frame, d.stats, {15.f, 1});
    ops::label_merge(ctx(), s.geo, d.frame, sums, counts, labels);
    naive::label_project_logp(s.ref, s.max_z, p.ref, 15.f, lp, kW, kH, 1, want);
    naive::label_merge(want, wsums, wcounts, wlabels);
    EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), want.sums)) << "frame cleared after merge " << frame;
    EXPECT_TRUE(all_same(sums.download<float>(), wsums)) << "frame " << frame;
    EXPECT_TRUE(all_equal(counts.download<std::uint32_t>(), wcounts)) << "frame " << frame;
    EXPECT_TRUE(all_equal(labels.download<std::uint32_t>(), wlabels)) << "frame " << frame;
  }
  EXPECT_GT(std::count(wlabels.begin(), wlabels.end(), ops::kLabelUnknown), 0);
  EXPECT_GT(std::count_if(wcounts.begin(), wcounts.end(), [](std::uint32_t c) { return c > 1; }), 0);
}

TEST_P(LabelProjection, MergeTiesTakeTheLowestClass) {
  // Frames written by hand: cell 0 ties classes 1 and 3 (sum -1 each, 0 -2,
  // 2 -3), cell 1 all equal, cell 2 no pixels (unknown), cell 3 class 2 wins
  // after adding to existing sums.
  const Scene s = grid({0.f, 0.f, 0.f}, 0.5f, 2, 2, 0, 0);
  const std::size_t k = 4, n = s.geo.storage_size();
  std::vector<std::int32_t> frame((k + 1) * n, 0);
  const std::size_t c0 = s.ref.index(0, 0), c1 = s.ref.index(1, 0), c3 = s.ref.index(1, 1);
  const std::int32_t f0[4] = {-512, -256, -768, -256}, f3[4] = {-100, -300, -50, -700};
  for (std::size_t c = 0; c < k; ++c) {
    frame[c * n + c0] = f0[c];
    frame[c * n + c1] = -1000;
    frame[c * n + c3] = f3[c];
  }
  frame[k * n + c0] = 2;
  frame[k * n + c1] = 5;
  frame[k * n + c3] = 1;
  std::vector<float> sums(k * n, 0.f);
  sums[0 * n + c3] = -1.f;
  sums[2 * n + c3] = -0.5f;  // -0.5 - 50/256 beats -1 - 100/256 and -300/256
  Tensor tf = ctx().tensor(DType::i32, {k + 1, n});
  tf.upload(frame);
  Tensor ts = upload_f32(sums, {k, n}), tc = ctx().tensor(DType::u32, {n}), tl = ctx().tensor(DType::u32, {n});
  ops::fill(ctx(), tc, 0u);
  ops::label_merge(ctx(), s.geo, tf, ts, tc, tl);
  const auto labels = tl.download<std::uint32_t>(), counts = tc.download<std::uint32_t>();
  EXPECT_EQ(labels[c0], 1u);
  EXPECT_EQ(labels[c1], 0u);
  EXPECT_EQ(labels[s.ref.index(0, 1)], ops::kLabelUnknown);
  EXPECT_EQ(labels[c3], 2u);
  EXPECT_EQ(counts[c0], 2u);
  EXPECT_EQ(counts[c1], 5u);
  EXPECT_EQ(ts.download<float>()[1 * n + c0], -1.f);
  naive::LabelFrame want(k, n);
  want.sums.assign(frame.begin(), frame.end());
  std::vector<std::uint32_t> wc(n, 0), wl(n, 0);
  naive::label_merge(want, sums, wc, wl);
  EXPECT_TRUE(all_same(ts.download<float>(), sums));
  EXPECT_TRUE(all_equal(labels, wl));
  EXPECT_TRUE(all_equal(tf.download<std::int32_t>(), std::vector<std::int32_t>((k + 1) * n, 0)));
}

TEST_P(LabelProjection, CameraLookingDownLandsEachPixelUnderIt) {
  // An 8 x 8 image, fx = fy = 8, centre (4, 4), 2 m above a flat known floor
  // at z = 0 (cells 0.25 m): pixel (u, v) looks along ((u - 3.5) / 8,
  // (v - 3.5) / 8, 1), which meets the floor at x = 5 + (u - 3.5) / 4,
  // y = 5 - (v - 3.5) / 4 (image y is world -y), the centre of cell
  // (16 + u, 23 - v): every pixel lands alone in the cell under it.
  Scene s = grid({0.f, 0.f, -1.f}, 0.25f, 40, 40, 3, 7);
  std::fill(s.max_z.begin(), s.max_z.end(), 0.f);
  ops::PinholeCamera cam;
  cam.fx = cam.fy = 8.f;
  cam.cx = cam.cy = 4.f;
  cam.world_from_camera = {1, 0, 0, 5.f, 0, -1, 0, 5.f, 0, 0, -1, 2.f};  // x right, y down = world -y, forward = down
  const std::size_t k = 3, w = 8, h = 8;
  std::vector<float> lp(k * w * h);
  for (std::size_t i = 0; i < lp.size(); ++i) lp[i] = -float(i) / 16.f;  // exact: fixed value -16 i
  Device d = device(s, k);
  ops::label_project(ctx(), s.geo, d.max_z, upload_f32(lp, {k, h, w}), cam, d.frame, d.stats, {4.f, 1});
  const auto frame = d.frame.download<std::int32_t>();
  const std::size_t n = s.geo.storage_size();
  for (std::uint32_t v = 0; v < h; ++v)
    for (std::uint32_t u = 0; u < w; ++u) {
      const std::size_t cell = s.ref.index(16 + u, 23 - v);
      EXPECT_EQ(frame[k * n + cell], 1) << u << ", " << v;
      for (std::size_t c = 0; c < k; ++c) EXPECT_EQ(frame[c * n + cell], -16 * std::int32_t(c * w * h + v * w + u));
    }
  EXPECT_EQ(std::count(frame.begin() + std::ptrdiff_t(k * n), frame.end(), 1), std::ptrdiff_t(w * h));
  EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), {std::uint32_t(w * h), 0u, 0u, 0u}));
}

// Every check throws invalid_argument naming the input.
TEST_P(LabelProjection, BadArgumentsThrowAndNameTheInput) {
  const Scene s = grid({0.f, 0.f, 0.f}, 0.25f, 16, 16, 0, 0);
  const std::size_t k = 4, n = s.geo.storage_size();
  Device d = device(s, k);
  Tensor logp = ctx().tensor(DType::f32, {k, 8, 8}), ids = ctx().tensor(DType::u32, {8, 8});
  ops::fill(ctx(), logp, -1.0);
  ops::fill(ctx(), ids, 0u);
  const Pose good = pose(1.f, 1.f, 1.f, 0.0, 0.3, 0.0, 8, 8, 4, 4);
  auto expect = [&](auto&& call, const std::string& word) {
    try {
      call();
      ADD_FAILURE() << "no error; expected one naming " << word;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << e.what();
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what() << " does not name " << word;
    }
  };
  auto project = [&](const GridGeometry& g, const Tensor& mz, const Tensor& lp, const ops::PinholeCamera& c,
                     const Tensor& f, const Tensor& st, ops::LabelProjectionOptions o) {
    return [&ctx = ctx(), g, mz, lp, c, f, st, o] { ops::label_project(ctx, g, mz, lp, c, f, st, o); };
  };
  const ops::LabelProjectionOptions o{};
  GridGeometry g3 = s.geo;
  g3.dims[2] = 2;
  expect(project(g3, d.max_z, logp, good.cam, d.frame, d.stats, o), "2-D");
  expect(project(s.geo, ctx().tensor(DType::f32, {n - 1}), logp, good.cam, d.frame, d.stats, o), "max_z");
  expect(project(s.geo, ctx().tensor(DType::i32, {n}), logp, good.cam, d.frame, d.stats, o), "max_z");
  expect(project(s.geo, d.max_z, ctx().tensor(DType::f32, {8, 8}), good.cam, d.frame, d.stats, o), "logp");
  expect(project(s.geo, d.max_z, ctx().tensor(DType::f32, {2, k, 8, 8}), good.cam, d.frame, d.stats, o), "logp");
  expect(project(s.geo, d.max_z, ctx().tensor(DType::i32, {k, 8, 8}), good.cam, d.frame, d.stats, o), "logp");
  expect(project(s.geo, d.max_z, ctx().tensor(DType::f32, {33, 2, 2}), good.cam, ctx().tensor(DType::i32, {34, n}),
                 d.stats, o),
         "classes");
  expect(project(s.geo, d.max_z, ctx().tensor(DType::f32, {k + 1, 8, 8}), good.cam, d.frame, d.stats, o), "frame");
  expect(project(s.geo, d.max_z, logp, good.cam, ctx().tensor(DType::u32, {k + 1, n}), d.stats, o), "frame");
  expect(project(s.geo, d.max_z, logp, good.cam, d.frame, ctx().tensor(DType::u32, {3}), o), "stats");
  expect(project(s.geo, d.max_z, logp, good.cam, d.frame, ctx().tensor(DType::i32, {4}), o), "stats");
  for (float bad : {0.f, -1.f, kNaN}) {
    ops::PinholeCamera c = good.cam;
    c.fx = bad;
    expect(project(s.geo, d.max_z, logp, c, d.frame, d.stats, o), "fx");
    c = good.cam;
    c.fy = bad;
    expect(project(s.geo, d.max_z, logp, c, d.frame, d.stats, o), "fy");
  }
  {
    ops::PinholeCamera c = good.cam;
    c.cx = kInf;
    expect(project(s.geo, d.max_z, logp, c, d.frame, d.stats, o), "cx");
    c = good.cam;
    c.world_from_camera[7] = kNaN;
    expect(project(s.geo, d.max_z, logp, c, d.frame, d.stats, o), "world_from_camera");
  }
  for (float bad : {0.f, -2.f, kNaN, kInf})
    expect(project(s.geo, d.max_z, logp, good.cam, d.frame, d.stats, {bad, 1}), "max_depth");
  expect(project(s.geo, d.max_z, logp, good.cam, d.frame, d.stats, {10.f, 0}), "stride");
  // More pixels than one frame sum holds: 1024 x 513 > 2^19; at stride 2 it fits.
  Tensor big = ctx().tensor(DType::f32, {1, 513, 1024});
  Tensor f1 = ctx().tensor(DType::i32, {2, n});
  expect(project(s.geo, d.max_z, big, good.cam, f1, d.stats, o), "pixels");
  auto ids_call = [&](const Tensor& t, std::uint32_t classes, float conf) {
    return [&, t, classes, conf] {
      ops::label_project_ids(ctx(), s.geo, d.max_z, t, classes, conf, good.cam, d.frame, d.stats);
    };
  };
  expect(ids_call(ctx().tensor(DType::i32, {8, 8}), 4, 0.8f), "ids");
  expect(ids_call(ctx().tensor(DType::u32, {1, 8, 8}), 4, 0.8f), "ids");
  expect(ids_call(ids, 5, 0.8f), "frame");  // K mismatch with the frame
  expect(ids_call(ids, 0, 0.8f), "classes");
  expect(ids_call(ids, 40, 0.8f), "classes");
  for (float conf : {0.25f, 0.1f, 1.f, kNaN}) expect(ids_call(ids, 4, conf), "confidence");
  // label_frame_clear and label_merge.
  expect([&] { ops::label_frame_clear(ctx(), ctx().tensor(DType::f32, {k + 1, n})); }, "frame");
  expect([&] { ops::label_frame_clear(ctx(), ctx().tensor(DType::i32, {n})); }, "frame");
  Tensor sums = ctx().tensor(DType::f32, {k, n}), counts = ctx().tensor(DType::u32, {n}),
         labels = ctx().tensor(DType::u32, {n});
  expect([&] { ops::label_merge(ctx(), g3, d.frame, sums, counts, labels); }, "2-D");
  expect([&] { ops::label_merge(ctx(), s.geo, ctx().tensor(DType::i32, {k, n}), sums, counts, labels); }, "frame");
  expect([&] { ops::label_merge(ctx(), s.geo, d.frame, ctx().tensor(DType::f32, {k, n + 1}), counts, labels); },
         "class_sums");
  expect([&] { ops::label_merge(ctx(), s.geo, d.frame, ctx().tensor(DType::i32, {k, n}), counts, labels); },
         "class_sums");
  expect([&] { ops::label_merge(ctx(), s.geo, ctx().tensor(DType::i32, {1, n}), ctx().tensor(DType::f32, {0, n}), counts, labels); },
         "class_sums");
  expect([&] { ops::label_merge(ctx(), s.geo, d.frame, sums, ctx().tensor(DType::u32, {n - 1}), labels); }, "counts");
  expect([&] { ops::label_merge(ctx(), s.geo, d.frame, sums, counts, ctx().tensor(DType::f32, {n})); }, "labels");
  // Nothing above touched the frame or the stats.
  EXPECT_TRUE(all_equal(d.frame.download<std::int32_t>(), std::vector<std::int32_t>((k + 1) * n, 0)));
  EXPECT_TRUE(all_equal(d.stats.download<std::uint32_t>(), std::vector<std::uint32_t>(4, 0u)));
}

UMWELT_INSTANTIATE_BACKENDS(LabelProjection);

}  // namespace
}  // namespace umwelt::test
