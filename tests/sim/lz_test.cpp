// The landing-zone scenes: the obstacle catalogue (thesis 4.4.2) measured by casting
// rays at each model, the train/validation split, patches with each kind of obstacle,
// and the 10 x 10 m landing area with its ground-truth files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>

#include "scratch.hpp"
#include "umwelt/error.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/scene.hpp"

namespace fs = std::filesystem;
using namespace umwelt;
using namespace umwelt::sim;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A flat ground at z = 0 over [-1, 1]^2 with one model on it.
Scene scene_with(int model, double yaw) {
  Scene sc;
  sc.terrain.x0 = sc.terrain.y0 = -1;
  sc.terrain.cell = 0.1;
  sc.terrain.nx = sc.terrain.ny = 21;
  sc.terrain.h.assign(21 * 21, 0.0f);
  add_lz_obstacle(sc, model, {0, 0, 0}, yaw);
  sc.finish(0.1);
  return sc;
}

// What a straight-down ray at (x, y) hits first.
Return down_at(Scene& sc, double x, double y) {
  Rng rng(1);
  PulseOptions po;
  po.max_returns = 1;
  Return r[2]{};
  EXPECT_EQ(sc.cast({{x, y, 2}, {0, 0, -1}}, 10, rng, po, r), 1);
  return r[0];
}

// The obstacle's top above the ground and its reach from the centre (the largest
// horizontal distance of an obstacle hit), from a 5 mm grid of vertical rays.
void measure_by_rays(int model, double yaw, double& height, double& reach) {
  Scene sc = scene_with(model, yaw);
  height = 0, reach = 0;
  for (int i = -64; i <= 64; ++i)
    for (int j = -64; j <= 64; ++j) {
      const double x = i * 0.005, y = j * 0.005;
      const Return r = down_at(sc, x, y);
      if (r.label != obstacle) continue;
      height = std::max(height, 2 - r.t);
      reach = std::max(reach, std::hypot(x, y));
    }
}

LzAreaConfig small_area() {
  LzAreaConfig c;
  c.scans = 6;
  c.points_per_scan = 1500;
  c.blades_per_m2 = 100;
  return c;
}

}  // namespace

TEST(SimLzCatalogue, ModelsMeasuredByRaysFitTheThesisBounds) {
  const auto& models = lz_obstacle_models();
  ASSERT_EQ(models.size(), 16u);
  std::set<std::string> names;
  int rocks = 0;
  for (std::size_t m = 0; m < models.size(); ++m) {
    double height, reach;
    measure_by_rays(int(m), 0.7, height, reach);
    const LzObstacleModel& o = models[m];
    std::printf("%-8s %-12s %s height %.3f (rays %.3f) across %.3f (rays %.3f)\n", o.name.c_str(),
                lz_obstacle_kind_name(o.kind), o.validation ? "validation" : "train     ", o.height, height, o.across,
                2 * reach);
    names.insert(o.name);
    rocks += o.kind == LzPatchParams::rock;
    EXPECT_GE(height, 0.15 - 1e-9) << o.name;
    EXPECT_LE(height, 0.40) << o.name;
    EXPECT_NEAR(height, o.height, 0.01) << o.name;
    EXPECT_LE(2 * reach, 0.5) << o.name;  // the footprint fits a 0.5 m circle
    EXPECT_LE(2 * reach, o.across + 0.01) << o.name;
    EXPECT_GE(2 * reach, o.across * 0.7) << o.name;  // `across` is not a loose bound
  }
  EXPECT_EQ(names.size(), models.size());
  EXPECT_EQ(rocks, 11);
}

TEST(SimLzCatalogue, ShapesHaveTheirHolesAndTurnWithYaw) {
  const auto& models = lz_obstacle_models();
  auto index = [&](const std::string& name) {
    for (std::size_t m = 0; m < models.size(); ++m)
      if (models[m].name == name) return int(m);
    ADD_FAILURE() << name;
    return 0;
  };
  Scene tire = scene_with(index("tire_a"), 0);
  EXPECT_EQ(down_at(tire, 0, 0).label, ground);     // through the tire's hole
  EXPECT_EQ(down_at(tire, 0.155, 0).label, obstacle);  // onto its tread
  Scene block = scene_with(index("block_a"), 0);
  EXPECT_EQ(down_at(block, 0.09, 0).label, ground);  // through a hole
  EXPECT_EQ(down_at(block, 0, 0).label, obstacle);   // the middle web
  EXPECT_EQ(down_at(block, 0.18, 0.08).label, obstacle);
  // Turned by 90 degrees, the block's long axis runs along y.
  Scene turned = scene_with(index("block_a"), 3.14159265358979 / 2);
  EXPECT_EQ(down_at(turned, 0, 0.18).label, obstacle);
  EXPECT_EQ(down_at(turned, 0.18, 0).label, ground);
  EXPECT_NE(error_of([&] { scene_with(99, 0); }).find("model 99 is not in the catalogue"), std::string::npos);
}

TEST(SimLzCatalogue, TrainAndValidationShareNoModel) {
  const std::vector<int> train = lz_split_models(LzSplit::train), val = lz_split_models(LzSplit::validation);
  ASSERT_FALSE(train.empty());
  ASSERT_FALSE(val.empty());
  std::set<int> t(train.begin(), train.end()), v(val.begin(), val.end());
  for (int m : v) EXPECT_EQ(t.count(m), 0u) << m;
  EXPECT_EQ(t.size() + v.size(), lz_obstacle_models().size());
  // Both sets hold rocks, a tire and a cinder block.
  for (const auto* set : {&t, &v}) {
    std::set<int> kinds;
    for (int m : *set) kinds.insert(lz_obstacle_models()[std::size_t(m)].kind);
    EXPECT_TRUE(kinds.count(LzPatchParams::rock) && kinds.count(LzPatchParams::tire) &&
                kinds.count(LzPatchParams::cinder_block));
  }
  // Each split's sweep uses only its models, and all of them.
  for (LzSplit split : {LzSplit::train, LzSplit::validation, LzSplit::all}) {
    const std::vector<int> mine = lz_split_models(split);
    std::set<int> used;
    for (std::size_t i = 0; i < 600; ++i) {
      const LzPatchParams p = lz_sweep(i, 7, split);
      if (i % 2 == 0) {
        EXPECT_EQ(p.obstacle, LzPatchParams::none);
        continue;
      }
      ASSERT_TRUE(std::count(mine.begin(), mine.end(), p.obstacle_model)) << lz_split_name(split) << " " << i;
      EXPECT_EQ(p.obstacle, lz_obstacle_models()[std::size_t(p.obstacle_model)].kind);
      used.insert(p.obstacle_model);
    }
    EXPECT_EQ(used.size(), mine.size()) << lz_split_name(split);
  }
  EXPECT_EQ(lz_sweep(5, 3, LzSplit::train).obstacle_model, lz_sweep(5, 3, LzSplit::train).obstacle_model);
}

TEST(SimLzPatch, EveryKindOfObstacleIsHitAndNamed) {
  LzConfig cfg;
  cfg.target_density = 600;  // small patches: a few thousand points
  for (LzPatchParams::Obstacle kind : {LzPatchParams::rock, LzPatchParams::tire, LzPatchParams::cinder_block,
                                       LzPatchParams::box}) {
    int model = -1;
    for (std::size_t m = 0; m < lz_obstacle_models().size() && model < 0; ++m)
      if (lz_obstacle_models()[m].kind == kind) model = int(m);
    LzPatchParams p;
    p.blades_per_m2 = 200;
    p.resolution_deg = 0.2;
    p.obstacle = kind;
    p.obstacle_model = model;
    const LzPatch patch = simulate_lz_patch(cfg, p, 11);
    std::size_t hits = 0;
    for (std::uint32_t l : patch.cloud.label) hits += l == obstacle;
    EXPECT_GT(hits, 20u) << patch.tag();
    EXPECT_FALSE(patch.safe);
    EXPECT_EQ(patch.tag().rfind(std::string("unsafe;") + lz_obstacle_kind_name(kind) + ";model=" +
                                    lz_obstacle_models()[std::size_t(model)].name + ";", 0), 0u)
        << patch.tag();
  }
  LzPatchParams bad;
  bad.obstacle = LzPatchParams::tire;
  EXPECT_NE(error_of([&] { simulate_lz_patch(cfg, bad, 1); }).find("a tire needs an obstacle_model"), std::string::npos);
  bad.obstacle_model = 0;  // rock_00
  EXPECT_NE(error_of([&] { simulate_lz_patch(cfg, bad, 1); }).find("rock_00 is a rock, not a tire"), std::string::npos);
  bad.obstacle_model = 40;
  EXPECT_NE(error_of([&] { simulate_lz_patch(cfg, bad, 1); }).find("obstacle_model 40 is not in the catalogue"),
            std::string::npos);
}

TEST(SimLzArea, DeterministicObstaclesInsideDensityGrows) {
  const LzAreaConfig cfg = small_area();
  const LzArea a = simulate_lz_area(cfg, 5), b = simulate_lz_area(cfg, 5), c = simulate_lz_area(cfg, 6);
  ASSERT_EQ(a.scans.size(), 6u);
  ASSERT_EQ(a.obstacles.size(), 5u);
  EXPECT_EQ(a.scans.back().x, b.scans.back().x);
  EXPECT_EQ(a.scans.back().label, b.scans.back().label);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_NE(a.scans.back().x, c.scans.back().x);
  EXPECT_NE(a.obstacles[0].x, c.obstacles[0].x);
  const std::vector<int> val = lz_split_models(LzSplit::validation);
  for (const LzAreaObstacle& o : a.obstacles) {
    EXPECT_GE(o.x - o.across / 2, a.x0);
    EXPECT_LE(o.x + o.across / 2, a.x0 + a.size);
    EXPECT_GE(o.y - o.across / 2, a.y0);
    EXPECT_LE(o.y + o.across / 2, a.y0 + a.size);
    EXPECT_TRUE(std::count(val.begin(), val.end(), o.model)) << o.model;
  }
  std::size_t total = 0, obstacle_points = 0;
  double last_altitude = 1e9, last_t = -1;
  std::vector<std::size_t> half_counts(16, 0), counts(16, 0);
  for (const io::PointCloud& s : a.scans) {
    // About points_per_scan per scan, all on the area, the helicopter lower each scan.
    EXPECT_GT(double(s.size()), 0.6 * cfg.points_per_scan);
    EXPECT_LT(double(s.size()), 1.4 * cfg.points_per_scan);
    total += s.size();
    // Points per 2.5 m cell of the area, after the first half of the scans and after all.
    const bool first_half = &s - a.scans.data() < 3;
    for (std::size_t k = 0; k < s.size(); ++k) {
      const int cell = int((s.x[k] - a.x0) / 2.5) * 4 + int((s.y[k] - a.y0) / 2.5);
      ++(first_half ? half_counts : counts)[std::size_t(cell)];
    }
    for (std::size_t k = 0; k < s.size(); ++k) {
      ASSERT_TRUE(s.x[k] >= a.x0 && s.x[k] < a.x0 + a.size && s.y[k] >= a.y0 && s.y[k] < a.y0 + a.size);
      ASSERT_GT(s.timestamp[k], last_t);
      last_t = s.timestamp[k];
      if (s.label[k] != obstacle) continue;
      ++obstacle_points;
      // Every obstacle point lies on some obstacle's footprint, so in an unsafe patch.
      bool near = false;
      for (const LzAreaObstacle& o : a.obstacles) near = near || std::hypot(s.x[k] - o.x, s.y[k] - o.y) <= o.across / 2 + 0.05;
      EXPECT_TRUE(near) << s.x[k] << " " << s.y[k];
      EXPECT_FALSE(a.patch_safe(int(std::floor(s.x[k] - a.x0)), int(std::floor(s.y[k] - a.y0))));
    }
    EXPECT_LT(s.origin_z[0], last_altitude);
    last_altitude = s.origin_z[0];
  }
  // Density grows with scans everywhere: every cell gets points in both halves.
  for (std::size_t cell = 0; cell < 16; ++cell) {
    EXPECT_GT(half_counts[cell], 0u) << cell;
    EXPECT_GT(counts[cell], 0u) << cell;
  }
  EXPECT_GT(obstacle_points, 20u);
  EXPECT_GT(double(total) / (a.size * a.size), 0.6 * 6 * cfg.points_per_scan / 100);
  EXPECT_NE(error_of([&] { a.patch_safe(10, 0); }).find("outside the area's 10 x 10 patches"), std::string::npos);
  LzAreaConfig bad = cfg;
  bad.end_distance = 4;
  EXPECT_NE(error_of([&] { simulate_lz_area(bad, 1); }).find("end_distance"), std::string::npos);
}

TEST(SimLzArea, PatchSafetyIsTheFootprintMeetingThePatch) {
  LzAreaTruth t;
  t.x0 = 0, t.y0 = 0, t.size = 3, t.patch = 1;
  t.obstacles = {{0.5, 0.5, 0, 0.2, 0.4, 0, 0}, {1.95, 2.5, 0, 0.2, 0.2, 0, 0}};
  EXPECT_EQ(t.patches(), 3);
  EXPECT_FALSE(t.patch_safe(0, 0));
  EXPECT_TRUE(t.patch_safe(1, 0));
  EXPECT_TRUE(t.patch_safe(0, 1));
  EXPECT_FALSE(t.patch_safe(1, 2));  // the second one reaches over x = 2
  EXPECT_FALSE(t.patch_safe(2, 2));
  EXPECT_TRUE(t.patch_safe(2, 1));
}

TEST(SimLzArea, TruthRoundTripsThroughItsFilesAndBadFilesAreNamed) {
  const LzArea a = simulate_lz_area(small_area(), 9, LzSplit::train);
  const fs::path dir = test::temp_dir("lz_area_truth");
  write_lz_area_truth(dir.string(), a.truth());
  const LzAreaTruth t = read_lz_area_truth(dir.string());
  EXPECT_EQ(t.x0, a.x0);
  EXPECT_EQ(t.size, a.size);
  EXPECT_EQ(t.patch, 1.0);
  ASSERT_EQ(t.obstacles.size(), a.obstacles.size());
  for (std::size_t k = 0; k < t.obstacles.size(); ++k) {
    EXPECT_EQ(t.obstacles[k].model, a.obstacles[k].model);
    EXPECT_NEAR(t.obstacles[k].x, a.obstacles[k].x, 1e-7);
    EXPECT_NEAR(t.obstacles[k].yaw, a.obstacles[k].yaw, 1e-7);
    EXPECT_NEAR(t.obstacles[k].across, a.obstacles[k].across, 1e-7);
  }
  int unsafe = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      EXPECT_EQ(t.patch_safe(i, j), a.patch_safe(i, j));
      unsafe += !t.patch_safe(i, j);
    }
  EXPECT_GE(unsafe, 5);
  EXPECT_LE(unsafe, 20);

  const std::string csv = (dir / "obstacles.csv").string(), json = (dir / "area.json").string();
  auto rewrite = [](const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; };
  const std::string good_csv = test::bytes_of(csv), good_json = test::bytes_of(json);
  const std::string header = "model,name,x,y,ground_z,height,across,yaw\n";
  const std::pair<std::string, std::string> bad_csv[] = {
      {"", csv + ":1: empty"},
      {"model,name,x\n", csv + ":1: the header must be"},
      {header + "11,tire_a,1,2,0,0.2,0.3,0\n0,rock_00,1,2,0,0.2\n", csv + ":3: 6 fields, not 8"},
      {header + "0,rock_00,1,two,0,0.2,0.3,0\n", csv + ":2: `y` is not a finite number: `two`"},
      {header + "99,rock_00,1,2,0,0.2,0.3,0\n", csv + ":2: `model` 99 is not a catalogue index"},
      {header + "1,rock_00,1,2,0,0.2,0.3,0\n", csv + ":2: model 1 is `rock_01`, not `rock_00`"},
      {header + "0,rock_00,1,2,0,-0.2,0.3,0\n", csv + ":2: `height` and `across` must be positive"},
  };
  for (const auto& [text, want] : bad_csv) {
    rewrite(csv, text);
    const std::string w = want;  // clang 14 cannot capture a structured binding
    EXPECT_NE(error_of([&] { read_lz_area_truth(dir.string()); }).find(w), std::string::npos)
        << w << " / " << error_of([&] { read_lz_area_truth(dir.string()); });
  }
  rewrite(csv, good_csv);
  const std::pair<std::string, std::string> bad_json[] = {
      {"{", json + ": not valid JSON"},
      {R"({"x0": 0, "y0": 0, "size": 10})", json + ": `patch` is missing"},
      {R"({"x0": "a", "y0": 0, "size": 10, "patch": 1})", json + ": `x0` must be a finite number"},
      {R"({"x0": 0, "y0": 0, "size": 10, "patch": 1, "extra": 2})", json + ": unknown key `extra`"},
      {R"({"x0": 0, "y0": 0, "size": 10, "patch": 20})", json + ": `size` and `patch` must be positive"},
  };
  for (const auto& [text, want] : bad_json) {
    rewrite(json, text);
    const std::string w = want;
    EXPECT_NE(error_of([&] { read_lz_area_truth(dir.string()); }).find(w), std::string::npos)
        << w << " / " << error_of([&] { read_lz_area_truth(dir.string()); });
  }
  fs::remove(json);
  EXPECT_NE(error_of([&] { read_lz_area_truth(dir.string()); }).find(json + ": cannot open: no such file"),
            std::string::npos);
  rewrite(json, good_json);
  EXPECT_EQ(read_lz_area_truth(dir.string()).obstacles.size(), a.obstacles.size());
}
