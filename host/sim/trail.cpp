// The off-road trail scenario (thesis ch. 5): scene, spinning lidar, camera.
#include "umwelt/sim/trail.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "camera.hpp"
#include "umwelt/error.hpp"

namespace umwelt::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
float f32(double v) { return static_cast<float>(v); }
// Appearance (BGR) per class: the camera's base colours before texture and light.
constexpr std::array<std::array<double, 3>, trail_label_count> kAlbedo = {{
    {{120, 150, 175}}, {{50, 150, 70}}, {{70, 105, 135}}, {{95, 85, 70}},
    {{115, 120, 125}}, {{40, 120, 60}}, {{30, 80, 35}},   {{235, 195, 150}},
}};
}  // namespace

double TrailSim::centre_y(double x) const {
  return 5 * std::sin(2 * kPi * x / 70) + 2 * std::sin(2 * kPi * x / 23 + 1.0);
}

TrailSim::TrailSim(const TrailConfig& cfg, std::uint64_t seed, int frames) : cfg_(cfg), seed_(seed) {
  if (cfg.beams < 1 || cfg.beams > 256 || cfg.azimuth_steps < 16 || cfg.azimuth_steps > 8192 || cfg.image_width < 16 ||
      cfg.image_height < 16 || cfg.image_width > 8192 || cfg.image_height > 8192)
    throw Error(ErrorCode::invalid_argument, "trail: beams, azimuth steps or image size out of range");
  scene_ = std::make_unique<Scene>();
  Scene& sc = *scene_;
  const double length = cfg.speed * cfg.frame_seconds * std::max(frames, 1);
  const double x0 = -40, x1 = length + 130, y0 = -60, y1 = 60;
  if ((x1 - x0) * (y1 - y0) / (0.25 * 0.25) > 5e7)
    throw Error(ErrorCode::invalid_argument, "trail: a drive of " + std::to_string(int(length)) +
                                                 " m needs more than 5e7 terrain samples: fewer frames or slower");
  HeightField& hf = sc.terrain;
  hf.cell = 0.25;
  hf.x0 = x0, hf.y0 = y0;
  hf.nx = int((x1 - x0) / hf.cell) + 1, hf.ny = int((y1 - y0) / hf.cell) + 1;
  hf.h.resize(std::size_t(hf.nx) * std::size_t(hf.ny));
  sc.surface.assign(hf.h.size(), grass);
  const std::uint64_t ns = mix_seed(seed, 0x7a11);
  const double hw = cfg.trail_half_width;
  auto section_rough = [&](double x) {
    return Rng(mix_seed(seed, 0x5ec0000ull + std::uint64_t(std::int64_t(std::floor(x / 15)) + (1 << 20))))
        .chance(cfg.rough_fraction);
  };
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) {
      const double x = x0 + i * hf.cell, y = y0 + j * hf.cell;
      double h = 1.5 * value_noise(ns, x / 40, y / 40) + 0.08 * value_noise(ns + 1, x / 3, y / 3);
      const double d = std::abs(y - centre_y(x));
      const std::size_t k = std::size_t(j) * std::size_t(hf.nx) + std::size_t(i);
      if (d < hw) {  // a shallow rut: smooth, or rough with stones and ruts
        h -= 0.08 * (1 - (d / hw) * (d / hw));
        const bool rough = section_rough(x);
        if (rough) h += 0.07 * value_noise(ns + 2, x / 0.7, y / 0.7);
        sc.surface[k] = rough ? rough_trail : smooth_trail;
      }
      hf.h[k] = float(h);
    }
  // Puddles: flat water discs on the trail.
  Rng r(mix_seed(seed, 0x9e0));
  for (int p = 0, n = int(r.poisson(cfg.puddles_per_100m * (x1 - x0) / 100)); p < n; ++p) {
    const double px = r.uniform(x0, x1), py = centre_y(px) + r.uniform(-hw * 0.5, hw * 0.5);
    const double rad = r.uniform(0.4, 1.1);
    const float level = float(hf.height(px, py) - 0.02);
    for (int j = std::max(0, int((py - rad - y0) / hf.cell)); j <= std::min(hf.ny - 1, int((py + rad - y0) / hf.cell) + 1); ++j)
      for (int i = std::max(0, int((px - rad - x0) / hf.cell)); i <= std::min(hf.nx - 1, int((px + rad - x0) / hf.cell) + 1); ++i) {
        const double x = x0 + i * hf.cell, y = y0 + j * hf.cell;
        if (std::hypot(x - px, y - py) > rad || std::abs(y - centre_y(x)) > hw) continue;
        const std::size_t k = std::size_t(j) * std::size_t(hf.nx) + std::size_t(i);
        hf.h[k] = level;
        sc.surface[k] = puddle;
      }
  }
  hf.finish();
  const double area_ha = (x1 - x0) * (y1 - y0) / 1e4;
  for (int k = 0, n = int(r.poisson(cfg.trees_per_hectare * area_ha)); k < n; ++k) {
    const double x = r.uniform(x0, x1), y = r.uniform(y0, y1), rh = r.uniform(1.8, 4), rz = rh * r.uniform(0.9, 1.5);
    if (std::abs(y - centre_y(x)) < hw + rh * 0.6 + 1) continue;
    const double g = hf.height(x, y), trunk = r.uniform(1.5, 4);
    sc.add_cylinder({{x, y, g - 0.2}, {0, 0, 1}, trunk + rz, r.uniform(0.12, 0.3)}, high_veg);
    sc.add_ellipsoid({{x, y, g + trunk + rz}, {rh, rh, rz}}, high_veg, 1.2, 0.3);
  }
  for (int k = 0, n = int(r.poisson(cfg.shrubs_per_hectare * area_ha)); k < n; ++k) {
    const double x = r.uniform(x0, x1), y = r.uniform(y0, y1), rh = r.uniform(0.4, 1.1);
    if (std::abs(y - centre_y(x)) < hw + rh * 0.5) continue;
    const double g = hf.height(x, y);
    sc.add_ellipsoid({{x, y, g + rh * 0.4}, {rh, rh, rh * r.uniform(0.6, 1.0)}}, low_veg, 2.5, 0.4);
  }
  for (int k = 0, n = int(r.poisson(cfg.obstacles_per_100m * (x1 - x0) / 100)); k < n; ++k) {
    const double x = r.uniform(x0, x1), side = r.chance(0.5) ? 1 : -1;
    const double y = centre_y(x) + side * r.uniform(hw - 0.4, hw + 2.5), g = hf.height(x, y);
    if (r.chance(0.6)) {  // a rock
      const double s = r.uniform(0.2, 0.5);
      sc.add_ellipsoid({{x, y, g + s * 0.3}, {s * r.uniform(1, 1.6), s * r.uniform(1, 1.6), s}}, trail_obstacle);
    } else {  // a log lying roughly along the trail edge
      const double len = r.uniform(1.5, 4), a = r.uniform(-0.5, 0.5), rad = r.uniform(0.1, 0.22);
      const Vec3 axis{std::cos(a), std::sin(a), 0};
      sc.add_cylinder({{x - axis.x * len / 2, y - axis.y * len / 2, g + rad * 0.7}, axis, len, rad}, trail_obstacle);
    }
  }
  sc.finish(4.0);
}

io::Pose TrailSim::pose_at(double t) const {
  io::Pose p;
  p.t = t;
  p.x = cfg_.speed * t;
  p.y = centre_y(p.x);
  p.z = scene_->terrain.height(p.x, p.y) + cfg_.lidar_height;
  const double yaw = std::atan2(centre_y(p.x + 0.5) - centre_y(p.x - 0.5), 1.0);
  p.qz = std::sin(yaw / 2), p.qw = std::cos(yaw / 2);
  return p;
}

io::Pose TrailSim::pose_from(double x, double y, double yaw) const {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw))
    throw Error(ErrorCode::invalid_argument, "trail: pose_from: x, y and yaw must be finite");
  check_on_terrain(x, y, "pose_from");
  io::Pose p;
  p.x = x, p.y = y;
  p.z = scene_->terrain.height(x, y) + cfg_.lidar_height;
  p.qz = std::sin(yaw / 2), p.qw = std::cos(yaw / 2);
  return p;
}

void TrailSim::check_on_terrain(double x, double y, const char* what) const {
  const HeightField& hf = scene_->terrain;
  const double x1 = hf.x0 + (hf.nx - 1) * hf.cell, y1 = hf.y0 + (hf.ny - 1) * hf.cell;
  if (!(x >= hf.x0 && x <= x1 && y >= hf.y0 && y <= y1))
    throw Error(ErrorCode::invalid_argument, std::string("trail: ") + what + ": (" + std::to_string(x) + ", " +
                                                 std::to_string(y) + ") is off the scene's terrain [" +
                                                 std::to_string(hf.x0) + ", " + std::to_string(x1) + "] x [" +
                                                 std::to_string(hf.y0) + ", " + std::to_string(y1) + "]");
}

std::uint32_t TrailSim::surface_at(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) throw Error(ErrorCode::invalid_argument, "trail: surface_at: x and y must be finite");
  return scene_->surface_at(x, y);
}

bool TrailSim::on_trail(double x, double y) const { return std::abs(y - centre_y(x)) <= cfg_.trail_half_width; }

std::array<double, 2> TrailSim::trail_edges(double x) const {
  const double c = centre_y(x);
  return {c - cfg_.trail_half_width, c + cfg_.trail_half_width};
}

double TrailSim::trail_length() const {
  const HeightField& hf = scene_->terrain;
  return hf.x0 + (hf.nx - 1) * hf.cell;
}

TrailFrame TrailSim::frame(int index, bool with_image) { return sense(pose_at(index * cfg_.frame_seconds), index, with_image); }

TrailFrame TrailSim::sense(const io::Pose& lidar_pose, int index, bool with_image) {
  const io::Pose& p = lidar_pose;
  for (const double v : {p.x, p.y, p.z, p.qx, p.qy, p.qz, p.qw})
    if (!std::isfinite(v)) throw Error(ErrorCode::invalid_argument, "trail: sense: the lidar pose has a NaN or infinite component");
  // The vehicle stays level on the ground: a tilted or non-unit quaternion is a caller's mistake.
  if (std::abs(p.qx) > 1e-9 || std::abs(p.qy) > 1e-9 || std::abs(p.qz * p.qz + p.qw * p.qw - 1) > 1e-6)
    throw Error(ErrorCode::invalid_argument, "trail: sense: the lidar pose must be a unit rotation about z (qx = qy = 0)");
  if (index < 0) throw Error(ErrorCode::invalid_argument, "trail: sense: frame index " + std::to_string(index) + " < 0");
  check_on_terrain(lidar_pose.x, lidar_pose.y, "sense");
  Rng rng(mix_seed(seed_, 0x7f000000ull + std::uint64_t(index)));
  const TrailConfig& c = cfg_;
  TrailFrame f;
  const double t0 = index * c.frame_seconds;
  f.pose = lidar_pose;
  f.pose.t = t0;
  f.pose.z = scene_->terrain.height(lidar_pose.x, lidar_pose.y) + c.lidar_height;  // as pose_at: ground-following
  const double yaw = 2 * std::atan2(f.pose.qz, f.pose.qw), cy = std::cos(yaw), sy = std::sin(yaw);
  PulseOptions po;
  po.max_returns = 1;
  po.grass_label = grass, po.soil_label = grass, po.grass_height = 0.25;
  po.terrain_step_per_metre = 0.003;  // about the beams' 0.4 deg spacing
  Return ret[2];
  io::PointCloud& pc = f.cloud;
  const double el0 = c.elevation_min_deg * kPi / 180, el1 = c.elevation_max_deg * kPi / 180;
  for (int a = 0; a < c.azimuth_steps; ++a) {
    const double t = t0 + c.frame_seconds * a / c.azimuth_steps;
    const double az = 2 * kPi * a / c.azimuth_steps;
    const Vec3 o{f.pose.x + c.speed * (t - t0) * cy, f.pose.y + c.speed * (t - t0) * sy, f.pose.z};
    for (int b = 0; b < c.beams; ++b) {
      const double el = c.beams == 1 ? el0 : el0 + (el1 - el0) * b / (c.beams - 1);
      const double bx = std::cos(el) * std::cos(az), by = std::cos(el) * std::sin(az), bz = std::sin(el);
      const Ray ray{o, {cy * bx - sy * by, sy * bx + cy * by, bz}};
      if (scene_->cast(ray, c.lidar_range_max, rng, po, ret) == 0) continue;
      const double range = ret[0].t + rng.normal(0, c.lidar_range_noise);
      if (range < 1 || range > c.lidar_range_max) continue;
      const Vec3 q = ray.at(range);
      pc.x.push_back(f32(q.x)), pc.y.push_back(f32(q.y)), pc.z.push_back(f32(q.z));
      pc.origin_x.push_back(f32(o.x)), pc.origin_y.push_back(f32(o.y)), pc.origin_z.push_back(f32(o.z));
      pc.range.push_back(f32(range));
      pc.intensity.push_back(float(std::clamp(kAlbedo[ret[0].label][1] / 255 * (1 + 0.08 * rng.normal()), 0.0, 1.0)));
      pc.return_number.push_back(1), pc.num_returns.push_back(1);
      pc.timestamp.push_back(t);
      pc.label.push_back(ret[0].label);
    }
  }
  if (with_image) render_at(f.pose, t0, f);
  return f;
}

void TrailSim::render(double t, TrailFrame& f) { render_at(pose_at(t), t, f); }

// The camera rides with the lidar: 0.3 m ahead of it, camera_height above the ground.
// The lighting and texture noise depend on the time t only, not on the pose.
void TrailSim::render_at(const io::Pose& p, double t, TrailFrame& f) {
  const TrailConfig& c = cfg_;
  Rng rng(mix_seed(seed_, 0x1ea0000ull + std::uint64_t(std::llround(t * 1000))));
  Camera cam;
  cam.width = c.image_width, cam.height = c.image_height, cam.hfov_deg = c.camera_hfov_deg;
  cam.yaw = 2 * std::atan2(p.qz, p.qw);
  cam.pitch = c.camera_pitch_deg * kPi / 180;
  cam.position = {p.x + 0.3 * std::cos(cam.yaw), p.y + 0.3 * std::sin(cam.yaw), p.z + c.camera_height - c.lidar_height};
  Appearance look;
  look.albedo.assign(kAlbedo.begin(), kAlbedo.end());
  look.sky_label = sky;
  look.light = rng.uniform(c.light_min, c.light_max);  // lighting varies per frame
  look.texture_seed = mix_seed(seed_, 0x7e8);
  PulseOptions po;
  po.grass_label = grass, po.soil_label = grass, po.grass_height = 0.25;
  render_camera(*scene_, cam, look, po, rng, f.rgb, f.labels);
}

io::Calibration trail_calibration(const TrailConfig& c) {
  io::Calibration cal;
  cal.sensor = "64-beam spinning lidar + forward pinhole camera (simulated)";
  const double fx = c.image_width / (2 * std::tan(c.camera_hfov_deg * kPi / 360));
  cal.parameters = {{"beams", c.beams},
                    {"elevation_min_deg", c.elevation_min_deg},
                    {"elevation_max_deg", c.elevation_max_deg},
                    {"azimuth_steps", c.azimuth_steps},
                    {"frame_seconds", c.frame_seconds},
                    {"lidar_range_max_m", c.lidar_range_max},
                    {"lidar_range_noise_sigma_m", c.lidar_range_noise},
                    {"camera_width", c.image_width},
                    {"camera_height_px", c.image_height},
                    {"camera_fx", fx},
                    {"camera_fy", fx},
                    {"camera_cx", c.image_width / 2.0},
                    {"camera_cy", c.image_height / 2.0}};
  // camera_from_lidar: a lidar-frame point into the camera frame (x right, y down, z forward).
  const double p = c.camera_pitch_deg * kPi / 180, dz = c.camera_height - c.lidar_height;
  const Vec3 right{0, -1, 0}, down{-std::sin(p), 0, -std::cos(p)}, fwd{std::cos(p), 0, -std::sin(p)}, t{0.3, 0, dz};
  cal.transforms["camera_from_lidar"] = {right.x, right.y, right.z, -dot(right, t), down.x, down.y, down.z, -dot(down, t),
                                         fwd.x,   fwd.y,   fwd.z,   -dot(fwd, t),   0,      0,      0,      1};
  cal.label_names.assign(kTrailLabelNames.begin(), kTrailLabelNames.end());
  return cal;
}

}  // namespace umwelt::sim
