// The semantic elevation map of the trail pipeline on every backend: a camera
// over a flat lidar-mapped floor labels the cells its pixels' rays meet (the
// image's left half lands left of the vehicle), Eq. 5.6's sums are the pixels'
// fixed-point log-probabilities added up, cells no lidar saw stay unknown, the
// labels scroll with the heights, every backend gives the same map bit for bit,
// and bad input (a camera under the ground, NaN poses, wrong image sizes)
// changes nothing.
#include <cmath>
#include <vector>

#include "support/backends.hpp"
#include "umwelt/sim/trail.hpp"
#include "umwelt/trail/semantic_map.hpp"

namespace umwelt::test {
namespace {

using trail::CameraRig;
using trail::SemanticMap;
using trail::SemanticMapOptions;

constexpr double kPi = 3.14159265358979323846;

// The trail simulator's camera at a small image size (its calibration's keys).
CameraRig small_rig() {
  sim::TrailConfig cfg;
  cfg.image_width = 96, cfg.image_height = 72;
  const io::Calibration cal = sim::trail_calibration(cfg);
  CameraRig rig;
  rig.width = 96, rig.height = 72;
  rig.fx = cal.parameters.at("camera_fx"), rig.fy = cal.parameters.at("camera_fy");
  rig.cx = cal.parameters.at("camera_cx"), rig.cy = cal.parameters.at("camera_cy");
  rig.camera_from_lidar = cal.transforms.at("camera_from_lidar");
  return rig;
}

trail::Pose pose_at(double x, double y, double z, double yaw) {
  return {x, y, z, 0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
}

// Lidar from (0, 0, 1.9) onto a flat floor at z = 0 over x in [-6, 20], |y| <= 8.
void floor_scan(SemanticMap& map) {
  std::vector<double> pts, org{0, 0, 1.9};
  for (double x = -6; x <= 20; x += 0.1)
    for (double y = -8; y <= 8; y += 0.1) pts.insert(pts.end(), {x, y, 0.0});
  map.insert_scan(pts, org);
}

SemanticMapOptions small_options() {
  SemanticMapOptions o;
  o.cells = 120;  // 30 m
  return o;
}

// Left half of the image smooth trail (0), right half grass (1).
std::vector<std::uint32_t> halves(const CameraRig& rig) {
  std::vector<std::uint32_t> ids(std::size_t{rig.width} * rig.height);
  for (std::uint32_t v = 0; v < rig.height; ++v)
    for (std::uint32_t u = 0; u < rig.width; ++u) ids[v * rig.width + u] = u < rig.width / 2 ? 0u : 1u;
  return ids;
}

struct Labelled {
  std::vector<std::uint32_t> labels, counts;
  std::vector<float> sum0, sum1;
};

Labelled label_floor(Context& ctx, SemanticMap& map, const CameraRig& rig) {
  floor_scan(map);
  Tensor ids = ctx.tensor(DType::u32, {rig.height, rig.width});
  ids.upload(halves(rig));
  const auto wc = trail::world_from_camera(rig, pose_at(0, 0, 1.9, 0));
  const auto st = map.insert_ids(ids, 0.9f, rig, wc, {0, 0, double(rig.width), double(rig.height)});
  EXPECT_GT(st[0], rig.width * rig.height / 3) << "most pixels look at the floor";
  EXPECT_EQ(st[2], 0u) << "no bad pixels";
  return {map.labels(), map.counts(), map.class_sum(0), map.class_sum(1)};
}

class SemanticMaps : public BackendTest {};

TEST_P(SemanticMaps, TheWorldFromCameraIsTheSimulatorsCamera) {
  const CameraRig rig = small_rig();
  const double yaw = 0.7, pitch = 8 * kPi / 180;
  const auto wc = trail::world_from_camera(rig, pose_at(3, -2, 1.9, yaw));
  // The simulator's camera: 0.3 m ahead of the lidar, 0.4 m lower, pitched down 8 degrees.
  EXPECT_NEAR(wc[3], 3 + 0.3 * std::cos(yaw), 1e-9);
  EXPECT_NEAR(wc[7], -2 + 0.3 * std::sin(yaw), 1e-9);
  EXPECT_NEAR(wc[11], 1.9 - 0.4, 1e-9);
  // Its optical axis (third column of R) and its x axis (first column: right).
  EXPECT_NEAR(wc[2], std::cos(pitch) * std::cos(yaw), 1e-9);
  EXPECT_NEAR(wc[6], std::cos(pitch) * std::sin(yaw), 1e-9);
  EXPECT_NEAR(wc[10], -std::sin(pitch), 1e-9);
  EXPECT_NEAR(wc[0], std::sin(yaw), 1e-9);
  EXPECT_NEAR(wc[4], -std::cos(yaw), 1e-9);
  EXPECT_NEAR(wc[8], 0, 1e-9);
}

TEST_P(SemanticMaps, PixelsLandWhereTheirRaysMeetTheFloor) {
  const CameraRig rig = small_rig();
  SemanticMap map(ctx(), {0, 0, 0}, small_options());
  const Labelled got = label_floor(ctx(), map, rig);
  const maps::VoxelBox roi = map.roi();
  const double r = map.options().resolution;
  const float q_hit = std::floor(std::log(0.9f) * 256.f + 0.5f), q_miss = std::floor(std::log(0.1f / 7) * 256.f + 0.5f);
  std::size_t labelled = 0, left = 0, right = 0;
  for (std::uint32_t j = 0; j < roi.size[1]; ++j)
    for (std::uint32_t i = 0; i < roi.size[0]; ++i) {
      const std::size_t k = std::size_t(j) * roi.size[0] + i;
      const double xc = (double(roi.lo[0]) + i + 0.5) * r, yc = (double(roi.lo[1]) + j + 0.5) * r;
      if (got.labels[k] == ops::kLabelUnknown) {
        EXPECT_EQ(got.counts[k], 0u);
        continue;
      }
      ++labelled;
      ASSERT_GT(xc, 0.3) << "nothing behind the camera";
      ASSERT_LE(std::abs(yc), 8.2) << "nothing where the lidar saw no floor";
      const std::uint32_t n = got.counts[k];
      ASSERT_GT(n, 0u);
      // Eq. 5.6 with the fixed point of the projection: every pixel adds
      // round(256 log p) / 256 for each class.
      if (yc > 0.3) {  // left of the vehicle: the image's left half only
        ++left;
        EXPECT_EQ(got.labels[k], 0u) << xc << "," << yc;
        EXPECT_FLOAT_EQ(got.sum0[k], float(n) * q_hit / 256.f);
        EXPECT_FLOAT_EQ(got.sum1[k], float(n) * q_miss / 256.f);
      } else if (yc < -0.3) {
        ++right;
        EXPECT_EQ(got.labels[k], 1u) << xc << "," << yc;
        EXPECT_FLOAT_EQ(got.sum1[k], float(n) * q_hit / 256.f);
      }
    }
  EXPECT_GT(left, 50u);
  EXPECT_GT(right, 50u);
  EXPECT_GT(labelled, left + right);  // the cells along y = 0 get pixels of both halves
}

TEST_P(SemanticMaps, EveryBackendGivesTheSameMap) {
  const CameraRig rig = small_rig();
  Context& cpu = context_for(all_devices()[0]);
  SemanticMap here(ctx(), {0, 0, 0}, small_options()), there(cpu, {0, 0, 0}, small_options());
  const Labelled a = label_floor(ctx(), here, rig), b = label_floor(cpu, there, rig);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.counts, b.counts);
  EXPECT_EQ(a.sum0, b.sum0);
  EXPECT_EQ(a.sum1, b.sum1);
}

TEST_P(SemanticMaps, LabelsScrollWithTheHeights) {
  const CameraRig rig = small_rig();
  SemanticMap map(ctx(), {0, 0, 0}, small_options());
  const Labelled before = label_floor(ctx(), map, rig);
  const maps::VoxelBox r0 = map.roi();
  ASSERT_TRUE(map.scroll_to({6, -3, 0}));
  const maps::VoxelBox r1 = map.roi();
  const auto after = map.labels();
  const auto heights = map.max_z();
  std::size_t kept = 0;
  for (std::uint32_t j = 0; j < r1.size[1]; ++j)
    for (std::uint32_t i = 0; i < r1.size[0]; ++i) {
      const std::int64_t gx = std::int64_t{r1.lo[0]} + i, gy = std::int64_t{r1.lo[1]} + j;
      const std::size_t k = std::size_t(j) * r1.size[0] + i;
      if (r0.contains(gx, gy, r0.lo[2])) {
        ASSERT_EQ(after[k], before.labels[r0.offset(gx, gy, r0.lo[2])]);
        kept += after[k] != ops::kLabelUnknown;
      } else {
        ASSERT_EQ(after[k], ops::kLabelUnknown) << "a cell that entered is unknown";
        ASSERT_FALSE(std::isfinite(heights[k]));
      }
    }
  EXPECT_GT(kept, 100u);
}

TEST_P(SemanticMaps, BadInputChangesNothing) {
  const CameraRig rig = small_rig();
  SemanticMap map(ctx(), {0, 0, 0}, small_options());
  const Labelled before = label_floor(ctx(), map, rig);
  Tensor ids = ctx().tensor(DType::u32, {rig.height, rig.width});
  ids.upload(halves(rig));
  const std::array<double, 4> whole{0, 0, double(rig.width), double(rig.height)};
  // A calibration that puts the camera 3 m under the lidar: under the floor.
  CameraRig under = rig;
  under.camera_from_lidar[7] -= 3.0;  // t along the camera's y axis (down): the centre moves 3 m down it
  EXPECT_THROW(map.insert_ids(ids, 0.9f, under, trail::world_from_camera(under, pose_at(0, 0, 1.9, 0)), whole), Error);
  EXPECT_THROW(trail::world_from_camera(rig, pose_at(NAN, 0, 1.9, 0)), Error);
  EXPECT_THROW(trail::world_from_camera(rig, {0, 0, 1.9, 0, 0, 0, 2}), Error);  // not a unit quaternion
  CameraRig skew = rig;
  skew.camera_from_lidar[0] = 2;
  EXPECT_THROW(trail::world_from_camera(skew, pose_at(0, 0, 1.9, 0)), Error);
  const auto wc = trail::world_from_camera(rig, pose_at(0, 0, 1.9, 0));
  Tensor flat = ctx().tensor(DType::u32, {rig.height * rig.width});
  EXPECT_THROW(map.insert_ids(flat, 0.9f, rig, wc, whole), Error);
  EXPECT_THROW(map.insert_ids(ids, 0.9f, rig, wc, {0, 0, 0, 0}), Error);
  EXPECT_THROW(SemanticMap(ctx(), {0, 0, 0}, [] { SemanticMapOptions o; o.classes = 1; return o; }()), Error);
  EXPECT_EQ(map.labels(), before.labels);
  EXPECT_EQ(map.counts(), before.counts);
}

UMWELT_INSTANTIATE_BACKENDS(SemanticMaps);

}  // namespace
}  // namespace umwelt::test
