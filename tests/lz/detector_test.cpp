// pipelines/lz: the patch window, the voxeliser, datasets, and the real-time
// area detector on every backend, with a network built by hand whose answer is
// known: a patch is unsafe exactly when something stands 0.15 m above its ground.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <tuple>

#include "support/backends.hpp"
#include "umwelt/error.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/lz/dataset.hpp"
#include "umwelt/lz/detector.hpp"

namespace umwelt::test {
namespace {

namespace fs = std::filesystem;

// [N,1,S,S,S] -> [N,K]: unsafe logit 8 * (occupied voxels 0.15 m or more above
// the nominal ground) - 2 on the hit model's +-1 input, the other logits 0.
nn::Graph obstacle_network(std::size_t size = 32, std::size_t classes = 2) {
  nn::Graph g;
  const std::size_t v = size * size * size;
  const nn::ValueId x = g.input("input", {1, 1, size, size, size});
  const nn::ValueId flat = g.reshape(x, {1, v});
  nn::HostTensor w{{v, classes}, std::vector<float>(v * classes, 0.f)};
  const lz::PatchWindow win;
  const std::size_t first_high = std::size_t(std::lround((win.below_ground + 0.15) / win.resolution));
  float high = 0;
  for (std::size_t z = first_high; z < size; ++z)
    for (std::size_t q = 0; q < size * size; ++q) w.data[(z * size * size + q) * classes] = 4.f, high += 1;
  nn::HostTensor c{{classes}, std::vector<float>(classes, 0.f)};
  c.data[0] = 4 * high - 2;  // the occupancy is (x + 1) / 2: 4 * sum(x) + 4 * high = 8 * occupied
  nn::Layer gemm;
  gemm.op = "gemm";
  gemm.name = "fc";
  gemm.inputs = {flat, g.constant("w", w), g.constant("c", c)};
  nn::Layer sm;
  sm.op = "softmax";
  sm.name = "softmax";
  sm.axis = 1;
  sm.inputs = {g.add(gemm)};
  g.output(g.add(sm), "probabilities");
  return g;
}

// Rays from one sensor onto flat ground z = 0 over [x0, x0 + size)^2 (a point
// every 5 cm, at voxel centres) and onto the top of a 0.2 m box of height box_h
// centred on (bx, by).
void scene(double x0, double size, double bx, double by, double box_h, const std::array<double, 3>& sensor,
           std::vector<double>& pts, std::vector<double>& org) {
  for (double y = x0 + 0.025; y < x0 + size; y += 0.05)
    for (double x = x0 + 0.025; x < x0 + size; x += 0.05) {
      const bool on_box = std::abs(x - bx) < 0.1 && std::abs(y - by) < 0.1;
      pts.insert(pts.end(), {x, y, on_box ? box_h + 0.01 : 0.01});
      org.insert(org.end(), sensor.begin(), sensor.end());
    }
}

lz::DetectorOptions area_options() {
  lz::DetectorOptions o;
  o.x0 = o.y0 = 0;
  o.size = 3;
  o.model = ops::OccupancyModel::hit;
  return o;
}

class LzDetector : public BackendTest {};

TEST(LzWindow, IsCentredOnThePatchAndStandsOnItsGround) {
  const lz::PatchWindow w;
  const maps::VoxelBox b = w.box(2.5, -1.5, 10.0);
  EXPECT_EQ(b.lo, (maps::VoxelCoord{34, -46, 192}));  // (2.5 - 0.8) / 0.05, (-1.5 - 0.8) / 0.05, (10 - 0.4) / 0.05
  EXPECT_EQ(b.size, (std::array<std::uint32_t, 3>{32, 32, 32}));
  EXPECT_EQ(lz::parse_model("logodds"), ops::OccupancyModel::binary_logodds);
  EXPECT_EQ(lz::model_name(ops::OccupancyModel::density), "density");
  EXPECT_THROW(lz::parse_model("octree"), Error);
}

TEST_P(LzDetector, AnObstacleMakesItsPatchUnsafeAndTheOthersSafe) {
  lz::AreaDetector d(ctx(), obstacle_network(), area_options());
  ASSERT_EQ(d.patches_x(), 3u);
  EXPECT_TRUE(std::isnan(d.safety(0, 0)));  // nothing seen yet
  std::vector<double> pts, org;
  scene(-0.5, 4, 1.5, 0.5, 0.3, {-8, 1.5, 12}, pts, org);  // the box in patch (1, 0)
  const lz::AreaDetector::ScanReport r = d.insert_scan(pts, org);
  EXPECT_EQ(r.rays, pts.size() / 3);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(r.patches_evaluated, 9u);
  for (std::size_t j = 0; j < 3; ++j)
    for (std::size_t i = 0; i < 3; ++i) {
      if (i == 1 && j == 0) EXPECT_LT(d.safety(i, j), 0.01f) << "the patch with the box";
      else EXPECT_GT(d.safety(i, j), 0.85f) << "patch " << i << ", " << j;
      EXPECT_EQ(d.evaluations(i, j), 1u);
    }
  const lz::AreaDetector::Best b = d.best();
  EXPECT_GT(b.p, 0.85f);
  EXPECT_FALSE(b.i == 1 && b.j == 0);
}

TEST_P(LzDetector, OnlyPatchesWhoseWindowsTheRaysCrossAreEvaluatedAgain) {
  lz::AreaDetector d(ctx(), obstacle_network(), area_options());
  std::vector<double> pts, org;
  scene(-0.5, 4, -9, -9, 0, {-8, 1.5, 12}, pts, org);
  d.insert_scan(pts, org);
  // Straight down onto the middle of patch (2, 2): that window only (windows reach
  // 0.3 m into their neighbours, the ray is 0.5 m from the edges).
  const std::vector<double> p{2.5, 2.5, 0.31, std::nan(""), 1.0, 0.0}, o{2.5, 2.5, 20, 1.0, 1.0, 20};
  const lz::AreaDetector::ScanReport r = d.insert_scan(p, o);
  EXPECT_EQ(r.dropped, 1u) << "the NaN point costs that point";
  EXPECT_EQ(r.patches_evaluated, 1u);
  EXPECT_EQ(d.evaluations(2, 2), 2u);
  EXPECT_EQ(d.evaluations(0, 0), 1u);
  EXPECT_LT(d.safety(2, 2), 0.01f) << "a hit 0.31 m above the ground";
  EXPECT_EQ(d.evaluate_all().patches_evaluated, 9u);
}

TEST_P(LzDetector, AScanThatMissesTheAreaEvaluatesNothing) {
  lz::AreaDetector d(ctx(), obstacle_network(), area_options());
  std::vector<double> pts, org;
  scene(20, 2, -9, -9, 0, {25, 25, 10}, pts, org);  // ground 20 m away, seen from beside it
  const lz::AreaDetector::ScanReport r = d.insert_scan(pts, org);
  EXPECT_EQ(r.patches_evaluated, 0u);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_TRUE(std::isnan(d.best().p)) << "no patch has a safety yet";
  EXPECT_EQ(d.insert_scan({}, {}).patches_evaluated, 0u) << "an empty scan";
}

TEST_P(LzDetector, EveryBackendGivesTheSameSafety) {
  std::vector<double> pts, org;
  scene(-0.5, 4, 0.5, 2.5, 0.2, {12, -3, 9}, pts, org);
  lz::DetectorOptions o = area_options();
  o.model = ops::OccupancyModel::density;
  lz::AreaDetector mine(ctx(), obstacle_network(), o);
  mine.insert_scan(pts, org);
  ContextOptions co;
  co.backend = "cpu";
  Context cpu(co);
  lz::AreaDetector ref(cpu, obstacle_network(), o);
  ref.insert_scan(pts, org);
  for (std::size_t q = 0; q < 9; ++q) EXPECT_NEAR(mine.safety()[q], ref.safety()[q], 1e-5) << "patch " << q;
}

TEST_P(LzDetector, RefusesNetworksOfAnotherShapeAndBadAreas) {
  const auto message = [&](const nn::Graph& g, const lz::DetectorOptions& o) {
    try {
      lz::AreaDetector d(ctx(), g, o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(obstacle_network(16), area_options()).find("patches of 16^3 voxels, the window is 32^3"),
            std::string::npos);
  EXPECT_NE(message(obstacle_network(32, 10), area_options()).find("gives 10 classes"), std::string::npos);
  lz::DetectorOptions o = area_options();
  o.size = 2.5;
  EXPECT_NE(message(obstacle_network(), o).find("whole number of patches"), std::string::npos);
  o = area_options();
  o.x0 = std::nan("");
  EXPECT_NE(message(obstacle_network(), o).find("finite"), std::string::npos);
  lz::AreaDetector d(ctx(), obstacle_network(), area_options());
  const std::vector<double> three{1, 2, 3}, two{1, 2};
  EXPECT_THROW(d.insert_scan(three, two), Error);
}

// The dataset's hit input is occupied exactly in the voxels holding its points
// (an end voxel is the hit; points.npy is written independently of the grid).
TEST_P(LzDetector, ADatasetsHitInputIsOccupiedWhereItsPointsAre) {
  const fs::path dir = fs::path(UMWELT_LZ_SCRATCH) / ("dataset-" + GetParam().name);
  fs::remove_all(dir);
  lz::DatasetOptions o;
  o.out = dir.string();
  o.patches = 2;
  o.seed = 3;
  o.models = {ops::OccupancyModel::hit, ops::OccupancyModel::density};
  const lz::DatasetSummary s = lz::write_dataset(ctx(), o);
  EXPECT_EQ(s.patches, 2u);
  EXPECT_EQ(s.safe, 1u);
  const io::NpyF32 hit = io::read_npy_f32((dir / "input_hit.npy").string());
  const io::NpyF32 density = io::read_npy_f32((dir / "input_density.npy").string());
  const io::NpyF32 labels = io::read_npy_f32((dir / "labels.npy").string());
  const io::NpyF32 points = io::read_npy_f32((dir / "points.npy").string());
  ASSERT_EQ(hit.shape, (Shape{2, 1, 32, 32, 32}));
  ASSERT_EQ(density.shape, hit.shape);
  EXPECT_EQ(labels.values, (std::vector<float>{1.f, 0.f}));
  ASSERT_EQ(points.shape.size(), 2u);
  ASSERT_EQ(points.shape[1], 5u);
  EXPECT_EQ(points.shape[0], s.points);
  for (std::size_t n = 0; n < 2; ++n) {
    std::set<std::tuple<int, int, int>> from_points, from_grid;
    for (std::size_t r = 0; r < points.shape[0]; ++r) {
      const float* row = &points.values[5 * r];
      if (row[0] != float(n)) continue;
      from_points.insert({int(std::floor(row[3] / 0.05)), int(std::floor(row[2] / 0.05)), int(std::floor(row[1] / 0.05))});
    }
    for (std::size_t v = 0; v < 32768; ++v)
      if (hit.values[n * 32768 + v] > 0) from_grid.insert({int(v / 1024), int(v / 32 % 32), int(v % 32)});
    // A point within float rounding of a voxel face may land on the other side on the device.
    std::size_t differ = 0;
    for (const auto& p : from_points) differ += !from_grid.count(p);
    for (const auto& p : from_grid) differ += !from_points.count(p);
    EXPECT_GT(from_grid.size(), 500u);
    EXPECT_LE(differ, from_grid.size() / 500) << "patch " << n;
    // Density: occupied voxels are above 0, free ones below, unseen ones exactly 0.
    std::size_t free = 0, unseen = 0;
    for (std::size_t v = 0; v < 32768; ++v) {
      const float d = density.values[n * 32768 + v];
      free += d < 0, unseen += d == 0;
    }
    EXPECT_GT(free, 5000u);
    EXPECT_GT(unseen, 1000u) << "under the ground nothing is seen";
  }
  for (const char* f : {"patches.csv", "manifest.json"}) EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  lz::DatasetOptions bad = o;
  bad.split = "test";
  EXPECT_THROW(lz::write_dataset(ctx(), bad), Error);
  bad = o;
  bad.patches = 0;
  EXPECT_THROW(lz::write_dataset(ctx(), bad), Error);
}

UMWELT_INSTANTIATE_BACKENDS(LzDetector);

}  // namespace
}  // namespace umwelt::test
