// The MAV scouting scenario (thesis ch. 6).
#include "umwelt/sim/scout.hpp"

#include <algorithm>
#include <cmath>

#include "camera.hpp"
#include "umwelt/error.hpp"

namespace umwelt::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kEast = 580000, kNorth = 4477000;  // UTM 17N (western Pennsylvania) of the scene origin
constexpr std::array<std::array<double, 3>, scout_label_count> kAlbedo = {{
    {{60, 120, 95}}, {{105, 105, 110}}, {{60, 50, 170}}, {{35, 95, 40}}, {{150, 160, 175}}, {{235, 195, 150}},
}};
}  // namespace

ScoutSim::ScoutSim(const ScoutConfig& cfg, std::uint64_t seed) : cfg_(cfg), seed_(seed) {
  if (cfg.image_width < 16 || cfg.image_height < 16 || cfg.image_width > 8192 || cfg.image_height > 8192)
    throw Error(ErrorCode::invalid_argument, "scout: image size out of range");
  if (cfg.size / cfg.dem_resolution > 8000)
    throw Error(ErrorCode::invalid_argument, "scout: more than 8000 DEM samples per side");
  scene_ = std::make_unique<Scene>();
  Scene& sc = *scene_;
  HeightField& hf = sc.terrain;
  hf.cell = cfg.dem_resolution;
  hf.x0 = hf.y0 = -cfg.size / 2;
  hf.nx = hf.ny = int(cfg.size / hf.cell) + 1;
  hf.h.resize(std::size_t(hf.nx) * std::size_t(hf.ny));
  sc.surface.assign(hf.h.size(), scout_ground);
  const std::uint64_t ns = mix_seed(seed, 0x5c0);
  auto on_road = [&](double x, double y, double margin) {
    const double rx = std::abs(std::remainder(x, cfg.road_spacing)), ry = std::abs(std::remainder(y, cfg.road_spacing));
    return rx < 4 + margin || ry < 4 + margin;
  };
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) {
      const double x = hf.x0 + i * hf.cell, y = hf.y0 + j * hf.cell;
      const std::size_t k = std::size_t(j) * std::size_t(hf.nx) + std::size_t(i);
      hf.h[k] = float(cfg.hills * value_noise(ns, x / 150, y / 150) + 0.8 * value_noise(ns + 1, x / 20, y / 20));
      if (on_road(x, y, 0)) sc.surface[k] = scout_road;
    }
  hf.finish();
  Rng r(mix_seed(seed, 0x5c1));
  const double lo = -cfg.size / 2 + 10, hi = cfg.size / 2 - 10;
  // Cars along the roads (lanes at +/-2 m), heading along them.
  const double road_km = 2 * cfg.size * (cfg.size / cfg.road_spacing) / 100;
  for (int k = 0, n = int(r.poisson(cfg.cars_per_100m_road * road_km)); k < n; ++k) {
    const bool along_x = r.chance(0.5);
    const double line = cfg.road_spacing * std::floor(r.uniform(lo, hi) / cfg.road_spacing + 0.5) + (r.chance(0.5) ? 2 : -2);
    const double s = r.uniform(lo, hi), x = along_x ? s : line, y = along_x ? line : s;
    if (std::abs(x) > hi || std::abs(y) > hi) continue;
    const double g = hf.height(x, y), hz = r.uniform(1.4, 1.7) / 2;
    sc.add_convex(make_box({x, y, g + hz + 0.1}, {2.3, 0.9, hz}, (along_x ? 0 : kPi / 2) + r.uniform(-0.05, 0.05)), car);
  }
  // Buildings, off the roads, some with gabled roofs.
  for (double tx = lo; tx < hi; tx += 40)
    for (double ty = lo; ty < hi; ty += 40) {
      if (!r.chance(cfg.building_probability)) continue;
      const double x = tx + 20, y = ty + 20, ax = r.uniform(5, 12), ay = r.uniform(4, 9);
      if (on_road(x, y, std::max(ax, ay) + 3)) continue;
      const double g = hf.height(x, y) - 1, top = hf.height(x, y) + r.uniform(4, 12), yaw = r.uniform(0, kPi);
      sc.add_convex(make_box({x, y, (g + top) / 2}, {ax, ay, (top - g) / 2}, yaw), building);
      if (r.chance(0.5)) sc.add_convex(make_gable({x, y, top}, ax, ay, r.uniform(2, 4), yaw), building);
    }
  const double area_ha = cfg.size * cfg.size / 1e4;
  for (int k = 0, n = int(r.poisson(cfg.trees_per_hectare * area_ha)); k < n; ++k) {
    const double x = r.uniform(lo, hi), y = r.uniform(lo, hi), rh = r.uniform(2, 5);
    if (on_road(x, y, rh)) continue;
    const double g = hf.height(x, y), trunk = r.uniform(2, 6), rz = rh * r.uniform(0.9, 1.4);
    sc.add_cylinder({{x, y, g - 0.2}, {0, 0, 1}, trunk + rz, 0.25}, tree);
    sc.add_ellipsoid({{x, y, g + trunk + rz}, {rh, rh, rz}}, tree, 1.5, 0.35);
  }
  sc.finish(8.0);
}

io::Pose ScoutSim::true_pose(double t) const {
  io::Pose p;
  p.t = t;
  p.x = -cfg_.size / 2 + 60 + cfg_.speed * t;
  p.y = 6 + 3 * std::sin(t / 5);
  p.z = scene_->terrain.height(p.x, p.y) + cfg_.altitude;
  const double yaw = std::atan2(0.6 * std::cos(t / 5) / cfg_.speed, 1.0);
  p.qz = std::sin(yaw / 2), p.qw = std::cos(yaw / 2);
  return p;
}

std::vector<io::Pose> ScoutSim::measured_poses(int n) const {
  Rng r(mix_seed(seed_, 0x9b5));
  std::vector<io::Pose> out;
  double bx = 0, by = 0, bz = 0;
  const double step = cfg_.gps_bias_sigma * std::sqrt(cfg_.frame_seconds);
  for (int i = 0; i < n; ++i) {
    io::Pose p = true_pose(i * cfg_.frame_seconds);
    bx += r.normal(0, step), by += r.normal(0, step), bz += r.normal(0, step);
    p.x += bx + r.normal(0, cfg_.gps_sigma), p.y += by + r.normal(0, cfg_.gps_sigma), p.z += bz + r.normal(0, cfg_.gps_sigma);
    const double yaw = 2 * std::atan2(p.qz, p.qw) + r.normal(0, cfg_.yaw_sigma_deg * kPi / 180);
    p.qz = std::sin(yaw / 2), p.qw = std::cos(yaw / 2);
    out.push_back(p);
  }
  return out;
}

ScoutFrame ScoutSim::frame(int index, bool with_image) {
  ScoutFrame f;
  f.truth = true_pose(index * cfg_.frame_seconds);
  f.measured = measured_poses(index + 1).back();
  if (!with_image) return f;
  Rng rng(mix_seed(seed_, 0x5c0f0000ull + std::uint64_t(index)));
  Camera cam;
  cam.width = cfg_.image_width, cam.height = cfg_.image_height, cam.hfov_deg = cfg_.camera_hfov_deg;
  cam.position = {f.truth.x, f.truth.y, f.truth.z};
  cam.yaw = 2 * std::atan2(f.truth.qz, f.truth.qw);
  cam.pitch = cfg_.camera_tilt_deg * kPi / 180;
  Appearance look;
  look.albedo.assign(kAlbedo.begin(), kAlbedo.end());
  look.sky_label = scout_sky;
  look.light = rng.uniform(0.8, 1.15);
  look.haze_distance = 600;
  look.max_range = 800;
  look.texture_seed = mix_seed(seed_, 0x7e9);
  PulseOptions po;
  po.grass_label = 255;  // no grass layer
  render_camera(*scene_, cam, look, po, rng, f.bgr, f.labels);
  return f;
}

io::Dem ScoutSim::dem() const {
  const HeightField& hf = scene_->terrain;
  io::Dem d;
  d.width = hf.nx, d.height = hf.ny, d.resolution = hf.cell;
  d.west = kEast + hf.x0 - hf.cell / 2;  // sample centres on the height-field grid
  d.north = kNorth + hf.y0 + (hf.ny - 1) * hf.cell + hf.cell / 2;
  d.srs = "EPSG:32617";
  Rng r(mix_seed(seed_, 0xde3));
  d.z.resize(hf.h.size());
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col)
      d.z[std::size_t(row) * std::size_t(d.width) + std::size_t(col)] =
          float(hf.h[std::size_t(hf.ny - 1 - row) * std::size_t(hf.nx) + std::size_t(col)] +
                r.normal(0, cfg_.dem_error_sigma));
  return d;
}

io::Calibration scout_calibration(const ScoutConfig& c) {
  io::Calibration cal;
  cal.sensor = "forward camera tilted down + GPS-INS (simulated MAV)";
  const double fx = c.image_width / (2 * std::tan(c.camera_hfov_deg * kPi / 360)), t = c.camera_tilt_deg * kPi / 180;
  cal.parameters = {{"camera_width", c.image_width}, {"camera_height_px", c.image_height}, {"camera_fx", fx},
                    {"camera_fy", fx}, {"camera_cx", c.image_width / 2.0}, {"camera_cy", c.image_height / 2.0},
                    {"camera_tilt_deg", c.camera_tilt_deg}, {"gps_sigma_m", c.gps_sigma},
                    {"gps_bias_sigma_m_per_sqrt_s", c.gps_bias_sigma}, {"yaw_sigma_deg", c.yaw_sigma_deg},
                    {"dem_error_sigma_m", c.dem_error_sigma}, {"dem_origin_utm17n_east", kEast},
                    {"dem_origin_utm17n_north", kNorth}};
  // camera_from_body: a body-frame point (x forward, y left, z up) into the camera frame.
  cal.transforms["camera_from_body"] = {0, -1, 0, 0, -std::sin(t), 0, -std::cos(t), 0,
                                        std::cos(t), 0, -std::sin(t), 0, 0, 0, 0, 1};
  cal.label_names.assign(kScoutLabelNames.begin(), kScoutLabelNames.end());
  return cal;
}

}  // namespace umwelt::sim
