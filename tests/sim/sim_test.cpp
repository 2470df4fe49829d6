// The simulator's measured properties: determinism, the aerial scene's label
// statistics (thesis Table 3.2 bands), multiple returns, points per scan, the
// landing-zone patches' density and labels, exact geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

#include "scratch.hpp"
#include "umwelt/error.hpp"
#include "umwelt/sim/aerial.hpp"
#include "umwelt/sim/lz.hpp"
#include "umwelt/sim/picture.hpp"
#include "umwelt/sim/scene.hpp"
#include "umwelt/sim/scout.hpp"
#include "umwelt/sim/trail.hpp"
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace umwelt;
using namespace umwelt::sim;

namespace {

using test::bytes_of;
using test::temp_dir;

std::string ply_bytes(const io::PointCloud& c, const std::string& name) {
  const fs::path p = temp_dir("ply") / name;
  io::write_ply(p.string(), c);
  return bytes_of(p);
}

// The default scene's 10 scans, made once for the tests that measure them.
const std::vector<io::PointCloud>& default_scans() {
  static const std::vector<io::PointCloud> scans = [] {
    AerialSim s(AerialConfig{}, 1, 10);
    std::vector<io::PointCloud> v;
    for (int k = 0; k < 10; ++k) v.push_back(s.scan(k));
    return v;
  }();
  return scans;
}

}  // namespace

TEST(SimDeterminism, SameSeedSameBytesOtherSeedOther) {
  AerialConfig c;
  c.pulse_rate = 4000;  // a small scan is enough for this property
  AerialSim a(c, 42, 2), b(c, 42, 2), other(c, 43, 2);
  const std::string pa = ply_bytes(a.scan(1), "a.ply");
  EXPECT_EQ(pa, ply_bytes(b.scan(1), "b.ply"));
  EXPECT_NE(pa, ply_bytes(other.scan(1), "c.ply"));
  // A scan does not depend on the scans made before it.
  AerialSim fresh(c, 42, 2);
  EXPECT_EQ(pa, ply_bytes(fresh.scan(1), "d.ply"));

  const LzPatchParams p = lz_sweep(3, 9);
  const std::string la = ply_bytes(simulate_lz_patch(LzConfig{}, p, 5).cloud, "la.ply");
  EXPECT_EQ(la, ply_bytes(simulate_lz_patch(LzConfig{}, p, 5).cloud, "lb.ply"));
  EXPECT_NE(la, ply_bytes(simulate_lz_patch(LzConfig{}, p, 6).cloud, "lc.ply"));
}

// Table 3.2 of the thesis, per 0.25 m voxel (majority label), in bands around it.
TEST(SimAerial, DefaultSceneVoxelLabelsFallInTable32Bands) {
  const std::vector<double> f = voxel_label_fractions(default_scans(), 0.25);
  ASSERT_EQ(f.size(), std::size_t(label_count));
  auto pct = [&](Label l) { return 100 * f[l]; };
  EXPECT_GE(pct(canopy), 35);
  EXPECT_LE(pct(canopy), 65);
  EXPECT_GE(pct(ground), 15);
  EXPECT_LE(pct(ground), 40);
  EXPECT_GE(pct(low_vegetation), 5);
  EXPECT_LE(pct(low_vegetation), 20);
  EXPECT_GE(pct(paved), 2);
  EXPECT_LE(pct(paved), 10);
  EXPECT_GE(pct(roof) + pct(wall), 1);
  EXPECT_LE(pct(roof) + pct(wall), 6);
  for (Label l : {obstacle, pole, wire}) {
    EXPECT_GT(f[l], 0) << kLabelNames[l] << " absent";
    EXPECT_LT(pct(l), 1) << kLabelNames[l];
  }
}

TEST(SimAerial, CanopyGivesMultipleReturnsOpenGroundOne) {
  std::size_t canopy_pulses = 0, canopy_multi = 0, ground_pulses = 0, ground_not_single = 0;
  for (const auto& c : default_scans())
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c.return_number[i] != 1) continue;  // one row per pulse: its first return
      const std::size_t n = c.num_returns[i];
      ASSERT_LE(i + n, c.size());
      bool any_canopy = false;
      for (std::size_t j = i; j < i + n; ++j) {
        ASSERT_EQ(c.timestamp[j], c.timestamp[i]);  // the returns of a pulse are consecutive
        ASSERT_EQ(c.return_number[j], j - i + 1);
        any_canopy |= c.label[j] == canopy;
      }
      if (any_canopy) ++canopy_pulses, canopy_multi += n > 1;
      // Open ground: the first echo is ground or paved, so nothing stood above it.
      if (c.label[i] == ground || c.label[i] == paved) ++ground_pulses, ground_not_single += n != 1;
    }
  ASSERT_GT(canopy_pulses, 1000u);
  ASSERT_GT(ground_pulses, 1000u);
  EXPECT_GE(double(canopy_multi) / double(canopy_pulses), 0.20);
  EXPECT_EQ(ground_not_single, 0u);
}

TEST(SimAerial, ScanFieldsAndPointsPerScan) {
  std::size_t total = 0;
  for (const auto& c : default_scans()) {
    c.check_columns("scan");
    total += c.size();
    // Each scan within 30 % (it varies with how much canopy, which gives several
    // returns per pulse, the scan sees), the mean within 10 %.
    EXPECT_GT(c.size(), 14000u);
    EXPECT_LT(c.size(), 26000u);
    for (std::size_t i = 0; i < c.size(); i += 97) {
      EXPECT_GE(c.range[i], 10.f);
      EXPECT_LE(c.range[i], 200.f);
      const double d = std::sqrt(std::pow(c.x[i] - c.origin_x[i], 2) + std::pow(c.y[i] - c.origin_y[i], 2) +
                                 std::pow(c.z[i] - c.origin_z[i], 2));
      EXPECT_NEAR(d, c.range[i], 1e-3);
      EXPECT_LT(c.label[i], std::uint32_t(label_count));
    }
  }
  EXPECT_NEAR(double(total) / 10, 20000, 2000);  // ~20 000 points per 1-s scan
}

TEST(SimAerial, FlightAltitudeAndOffNadirAngles) {
  AerialConfig c;
  c.pulse_rate = 3000;
  AerialSim s(c, 3, 1);
  std::vector<io::Pose> poses;
  const io::PointCloud pc = s.scan(0, &poses);
  ASSERT_EQ(poses.size(), 80u);
  double max_off = 0;
  for (std::size_t i = 0; i < pc.size(); ++i) {
    const double dz = pc.origin_z[i] - pc.z[i], dh = std::hypot(pc.x[i] - pc.origin_x[i], pc.y[i] - pc.origin_y[i]);
    max_off = std::max(max_off, std::atan2(dh, dz) * 180 / 3.14159265358979);
  }
  // 30 deg nod and +/-30 deg across: at most acos(cos 30 cos 30) = 41.4 deg off nadir.
  EXPECT_LE(max_off, 41.5);
  EXPECT_GE(max_off, 35);
}

TEST(SimLz, PatchesReachTargetDensityWithRightLabels) {
  const LzConfig cfg;
  for (std::size_t i : {0u, 1u, 6u, 7u, 2000u, 2001u}) {
    const LzPatch p = simulate_lz_patch(cfg, lz_sweep(i, 1), 100 + i);
    std::size_t inside = 0, obstacles = 0, grass = 0;
    for (std::size_t k = 0; k < p.cloud.size(); ++k) {
      inside += std::abs(p.cloud.x[k]) <= 1.0 && std::abs(p.cloud.y[k]) <= 1.0;
      obstacles += p.cloud.label[k] == obstacle;
      grass += p.cloud.label[k] == low_vegetation;
      ASSERT_TRUE(p.cloud.label[k] == ground || p.cloud.label[k] == low_vegetation || p.cloud.label[k] == obstacle);
    }
    const double density = double(inside) / (cfg.patch_size * cfg.patch_size);
    EXPECT_NEAR(density, 3000, 300) << p.tag();
    EXPECT_EQ(p.safe, i % 2 == 0);
    EXPECT_EQ(p.safe, obstacles == 0) << p.tag();
    EXPECT_GT(grass, 0u) << p.tag();
    EXPECT_EQ(p.tag().rfind(p.safe ? "safe;" : "unsafe;", 0), 0u);
  }
}

TEST(SimLz, SweepVisitsEveryTable41CombinationTwice) {
  std::set<std::tuple<double, double, double, double, double, double>> safe, unsafe;
  for (std::size_t i = 0; i < 2 * 2592; ++i) {
    const LzPatchParams p = lz_sweep(i, 1);
    auto key = std::make_tuple(p.blades_per_m2, p.resolution_deg, p.blade_width, p.blade_height, p.sensor_x,
                               p.sensor_height);
    (p.obstacle == LzPatchParams::none ? safe : unsafe).insert(key);
  }
  EXPECT_EQ(safe.size(), 2592u);
  EXPECT_EQ(unsafe.size(), 2592u);
  EXPECT_EQ(lz_sweep(0, 1).blades_per_m2, 100);
}

TEST(SimGeometry, ExactIntersections) {
  // Box: a ray down onto the top face, one sideways into a wall.
  const Convex box = make_box({0, 0, 1}, {2, 1, 1}, 0.3);
  Span s = intersect(box, {{0, 0, 10}, {0, 0, -1}});
  EXPECT_NEAR(s.t0, 8, 1e-12);
  EXPECT_EQ(s.face, 4);
  s = intersect(box, {{0, -10, 1}, {0, 1, 0}});
  ASSERT_TRUE(s.hit());
  EXPECT_NEAR(s.t0, 10 - 1 / std::cos(0.3), 1e-9);
  EXPECT_FALSE(intersect(box, {{5, 5, 10}, {0, 0, -1}}).hit());
  // Gable of rise 2 over half width 1: the slope at y = 0.5 is at z = 1.
  s = intersect(make_gable({0, 0, 0}, 2, 1, 2, 0), {{0, 0.5, 10}, {0, 0, -1}});
  EXPECT_NEAR(s.t0, 9, 1e-12);
  EXPECT_EQ(s.face, 0);
  // A tilted cylinder seen across its axis, and its cap.
  s = intersect(Cylinder{{0, 0, 0}, normalized({1, 0, 1}), 4, 0.5}, {{1, -10, 1}, {0, 1, 0}});
  EXPECT_NEAR(s.t0, 9.5, 1e-9);  // the ray crosses the axis at y = 0, perpendicular to it
  s = intersect(Cylinder{{0, 0, 0}, {0, 0, 1}, 3, 0.2}, {{0.1, 0, 9}, {0, 0, -1}});
  EXPECT_NEAR(s.t0, 6, 1e-12);
  // Ellipsoid.
  s = intersect(Ellipsoid{{0, 0, 5}, {3, 3, 2}}, {{0, 0, 20}, {0, 0, -1}});
  EXPECT_NEAR(s.t0, 13, 1e-12);
  EXPECT_NEAR(s.t1, 17, 1e-12);
  // Height field of the plane z = 0.2 x + 1: marching + bisection to 1e-5 m.
  HeightField hf;
  hf.x0 = hf.y0 = -50, hf.cell = 0.5, hf.nx = hf.ny = 201;
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) hf.h.push_back(float(0.2 * (hf.x0 + i * hf.cell) + 1));
  hf.finish();
  const Ray r{{0, 0, 30}, normalized({0.4, 0.1, -1})};
  const double t = hf.intersect(r, 0, 200, 0.05);
  // Analytic: 30 + t dz = 0.2 t dx + 1.
  EXPECT_NEAR(t, 29 / (0.2 * r.d.x - r.d.z), 2e-5);
}

TEST(SimScene, PorousCanopyPassesSomePulses) {
  Scene sc;
  HeightField& hf = sc.terrain;
  hf.x0 = hf.y0 = -20, hf.cell = 1, hf.nx = hf.ny = 41;
  hf.h.assign(41 * 41, 0.f);
  sc.add_ellipsoid({{0, 0, 8}, {4, 4, 3}}, canopy, 0.9, 0.12);
  sc.finish();
  Rng rng(1);
  Return out[8];
  int reached_ground = 0, multi = 0;
  for (int k = 0; k < 2000; ++k) {
    const int n = sc.cast({{rng.uniform(-1, 1), rng.uniform(-1, 1), 40}, {0, 0, -1}}, 200, rng, PulseOptions{}, out);
    ASSERT_GE(n, 1);
    reached_ground += out[n - 1].label == ground;
    multi += n > 1;
    for (int i = 1; i < n; ++i) EXPECT_GE(out[i].t - out[i - 1].t, PulseOptions{}.min_separation);
  }
  EXPECT_GT(reached_ground, 100);  // porous: some pulses reach the ground
  EXPECT_LT(reached_ground, 1900);  // but not all
  EXPECT_GT(multi, 400);
  // Open ground next to it: one echo, from the ground, at the right range.
  const int n = sc.cast({{15, 15, 40}, {0, 0, -1}}, 200, rng, PulseOptions{}, out);
  ASSERT_EQ(n, 1);
  EXPECT_EQ(out[0].label, std::uint32_t(ground));
  EXPECT_NEAR(out[0].t, 40, 1e-4);
}

TEST(SimPicture, TopDownColoursThePixelsByTheirHighestPointsLabel) {
  io::PointCloud c;
  auto add = [&](double x, double y, double z, Label l) {
    c.x.push_back(x), c.y.push_back(y), c.z.push_back(z), c.label.push_back(l);
  };
  add(0, 0, 0, ground);
  add(0, 0, 5, roof);  // above the ground point in the same pixel: wins
  add(10, 5, 0, paved);
  const fs::path p = temp_dir("picture") / "top.png";
  write_top_down_png(p.string(), {c}, 0.25);
  const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(img.cols, 41);
  ASSERT_EQ(img.rows, 21);
  const cv::Vec3b roof_px = img.at<cv::Vec3b>(20, 0), paved_px = img.at<cv::Vec3b>(0, 40), empty = img.at<cv::Vec3b>(10, 20);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(roof_px[k], kLabelColours[roof][std::size_t(k)]);  // the highest point: full brightness
    EXPECT_NEAR(paved_px[k], 0.55 * kLabelColours[paved][std::size_t(k)], 1);  // the lowest: shaded
    EXPECT_EQ(empty[k], 0);
  }
  const fs::path m = temp_dir("picture") / "lz.png";
  write_lz_mosaic_png(m.string(), {c, c, c}, {true, false, true}, 2.0, 100);
  const cv::Mat mosaic = cv::imread(m.string(), cv::IMREAD_COLOR);
  EXPECT_EQ(mosaic.cols, 3 * 112);
  EXPECT_EQ(mosaic.rows, 112);
  EXPECT_EQ(mosaic.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 200, 0));      // safe: green frame
  EXPECT_EQ(mosaic.at<cv::Vec3b>(0, 112), cv::Vec3b(0, 0, 230));    // unsafe: red frame
}

TEST(SimTrail, ImagesAreTheRequestedSizeWithALabelOnEveryPixel) {
  TrailConfig c;
  c.image_width = 160, c.image_height = 120, c.azimuth_steps = 256;  // small: the properties do not need more
  TrailSim s(c, 4, 2);
  const TrailFrame f = s.frame(1);
  ASSERT_EQ(f.rgb.size(), 160u * 120u * 3u);
  ASSERT_EQ(f.labels.size(), 160u * 120u);
  std::vector<std::size_t> hist(256, 0);
  for (auto l : f.labels) ++hist[l];
  std::size_t labelled = 0;
  for (std::size_t l = 0; l < trail_label_count; ++l) labelled += hist[l];
  EXPECT_EQ(labelled, f.labels.size());  // no pixel left at the renderer's "unset" 255
  EXPECT_GT(hist[sky], 0u);
  EXPECT_GT(hist[smooth_trail] + hist[rough_trail] + hist[puddle], 0u);
  // The top row looks up at sky or trees; the bottom centre pixel down at the trail.
  EXPECT_TRUE(f.labels[80] == sky || f.labels[80] == high_veg) << int(f.labels[80]);
  const std::uint8_t below = f.labels[119 * 160 + 80];
  EXPECT_TRUE(below == smooth_trail || below == rough_trail || below == puddle) << int(below);
  // The lidar: 64 beams x 256 steps, most returning, never from the sky.
  EXPECT_GT(f.cloud.size(), 64u * 256u / 2);
  EXPECT_LE(f.cloud.size(), 64u * 256u);
  for (auto l : f.cloud.label) ASSERT_LT(l, std::uint32_t(sky));
  // Same seed, same image; another seed, another.
  TrailSim again(c, 4, 2), other(c, 5, 2);
  EXPECT_EQ(again.frame(1).rgb, f.rgb);
  EXPECT_NE(other.frame(1).rgb, f.rgb);
}

TEST(SimScout, ImagesLabelledCarsSeenDemAndGpsNoise) {
  ScoutConfig c;
  c.image_width = 160, c.image_height = 120;
  ScoutSim s(c, 2);
  std::size_t car_pixels = 0;
  for (int k = 0; k < 3; ++k) {
    const ScoutFrame f = s.frame(k);
    ASSERT_EQ(f.bgr.size(), 160u * 120u * 3u);
    ASSERT_EQ(f.labels.size(), 160u * 120u);
    for (auto l : f.labels) ASSERT_LT(l, std::uint8_t(scout_label_count));  // every pixel labelled
    for (auto l : f.labels) car_pixels += l == car;
    EXPECT_EQ(f.labels[0], std::uint8_t(scout_sky));  // tilted 15 deg down, 60 deg wide: sky at the top
    // Flown 10-40 m over the terrain.
    const double above = f.truth.z - s.scene().terrain.height(f.truth.x, f.truth.y);
    EXPECT_NEAR(above, c.altitude, 1e-9);
  }
  EXPECT_GT(car_pixels, 0u);
  // GPS-INS: white noise of gps_sigma plus a slow random-walk bias.
  ScoutConfig q = c;
  q.gps_bias_sigma = 0;
  ScoutSim noisy(q, 3);
  const auto m = noisy.measured_poses(2000);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 2000; ++i) {
    const double e = m[std::size_t(i)].x - noisy.true_pose(i * q.frame_seconds).x;
    sum += e, sum2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum2 / 2000 - (sum / 2000) * (sum / 2000)), q.gps_sigma, 0.05 * q.gps_sigma);
  // The DEM: the terrain plus the configured height error, north up, read back exactly.
  const io::Dem d = s.dem();
  const fs::path p = temp_dir("dem") / "dem.tif";
  io::write_geotiff(p.string(), d);
  const io::Dem back = io::read_dem(p.string());
  EXPECT_EQ(back.width, d.width);
  EXPECT_EQ(back.height, d.height);
  EXPECT_EQ(back.resolution, d.resolution);
  EXPECT_EQ(back.west, d.west);
  EXPECT_EQ(back.north, d.north);
  EXPECT_TRUE(back.z == d.z);
  EXPECT_NE(back.srs.find("UTM zone 17N"), std::string::npos);
  const HeightField& hf = s.scene().terrain;
  double e2 = 0;
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col) {
      const double e = d.at(col, row) - hf.h[std::size_t(d.height - 1 - row) * std::size_t(hf.nx) + std::size_t(col)];
      e2 += e * e;
    }
  EXPECT_NEAR(std::sqrt(e2 / double(d.z.size())), c.dem_error_sigma, 0.02);
  // A file that is not a raster: a clear error naming it.
  std::ofstream(temp_dir("dem") / "bad.tif") << "not a tiff";
  try {
    io::read_dem((temp_dir("dem") / "bad.tif").string());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.tif: not a raster GDAL reads"), std::string::npos) << e.what();
  }
}
