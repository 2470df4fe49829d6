// Landing-zone patches (thesis ch. 4.4.1, Table 4.1).
#include "umwelt/sim/lz.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "umwelt/error.hpp"
#include "umwelt/sim/scene.hpp"

namespace umwelt::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
float f32(double v) { return static_cast<float>(v); }
}  // namespace

std::string LzPatch::tag() const {
  char b[200];
  const char* obs = params.obstacle == LzPatchParams::box ? "box" : params.obstacle == LzPatchParams::rock ? "rock" : "none";
  std::snprintf(b, sizeof b, "%s;%s;blades=%g;res_deg=%g;width_m=%g;height_m=%g;sensor_x=%g;sensor_z=%g",
                safe ? "safe" : "unsafe", obs, params.blades_per_m2, params.resolution_deg, params.blade_width,
                params.blade_height, params.sensor_x, params.sensor_height);
  return b;
}

LzPatchParams lz_sweep(std::size_t i, std::uint64_t seed) {
  static const double res[] = {0.05, 0.1, 0.2, 0.41}, width[] = {0.003, 0.005, 0.008}, height[] = {0.1, 0.2, 0.3};
  static const double sx[] = {-5.0, -10.0}, sz[] = {4.0, 8.0};
  // 1031 is prime and coprime with 2592 = 2^5 3^4, so this visits every combination.
  std::size_t c = (i / 2) * 1031 % 2592;
  LzPatchParams p;
  p.blades_per_m2 = 100.0 * double(c % 18 + 1), c /= 18;
  p.resolution_deg = res[c % 4], c /= 4;
  p.blade_width = width[c % 3], c /= 3;
  p.blade_height = height[c % 3], c /= 3;
  p.sensor_x = sx[c % 2], c /= 2;
  p.sensor_height = sz[c % 2];
  if (i % 2 == 1) p.obstacle = Rng(mix_seed(seed, 0x0b57ull + i)).chance(0.5) ? LzPatchParams::box : LzPatchParams::rock;
  return p;
}

LzPatch simulate_lz_patch(const LzConfig& cfg, const LzPatchParams& prm, std::uint64_t seed, double t0) {
  Rng rng(mix_seed(seed, 0x12));
  const double half = cfg.patch_size / 2, margin = 0.6;
  Scene sc;
  HeightField& hf = sc.terrain;
  hf.cell = 0.05;
  hf.x0 = hf.y0 = -half - margin;
  hf.nx = hf.ny = int(std::ceil((cfg.patch_size + 2 * margin) / hf.cell)) + 1;
  hf.h.resize(std::size_t(hf.nx) * std::size_t(hf.ny));
  const std::uint64_t ns = mix_seed(seed, 0x6e);
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) {
      const double x = hf.x0 + i * hf.cell, y = hf.y0 + j * hf.cell;
      const double n = 0.65 * value_noise(ns, x / 0.6, y / 0.6) + 0.35 * value_noise(ns + 1, x / 0.2, y / 0.2);
      hf.h[std::size_t(j) * std::size_t(hf.nx) + std::size_t(i)] = float(cfg.ground_amplitude * n);
    }
  hf.finish();
  // Grass: a homogeneous Poisson process over the patch and its margin.
  const double side = cfg.patch_size + 2 * margin;
  const std::uint64_t blades = rng.poisson(prm.blades_per_m2 * side * side);
  const double incl_sigma = cfg.inclination_sigma_deg * kPi / 180;
  for (std::uint64_t b = 0; b < blades; ++b) {
    const double x = rng.uniform(-half - margin, half + margin), y = rng.uniform(-half - margin, half + margin);
    const double h = std::max(0.02, rng.normal(prm.blade_height, cfg.height_spread * prm.blade_height));
    const double incl = std::min(std::abs(rng.normal(0, incl_sigma)), 1.2), az = rng.uniform(0, 2 * kPi);
    const Vec3 axis{std::sin(incl) * std::cos(az), std::sin(incl) * std::sin(az), std::cos(incl)};
    sc.add_cylinder({{x, y, hf.height(x, y) - 0.01}, axis, h / axis.z + 0.01, prm.blade_width / 2}, low_vegetation);
  }
  // The obstacle, somewhere inside the patch.
  if (prm.obstacle != LzPatchParams::none) {
    const double x = rng.uniform(-half + 0.3, half - 0.3), y = rng.uniform(-half + 0.3, half - 0.3);
    const double g = hf.height(x, y);
    if (prm.obstacle == LzPatchParams::box) {
      const double s = cfg.box_size / 2;
      sc.add_convex(make_box({x, y, g + s - 0.01}, {s, s, s}, rng.uniform(0, kPi)), obstacle);
    } else {
      const double height = rng.uniform(cfg.rock_min, cfg.rock_max), rz = height * 1.3;
      sc.add_ellipsoid({{x, y, g + height - rz}, {height * rng.uniform(0.9, 1.5), height * rng.uniform(0.9, 1.5), rz}},
                       obstacle);
    }
  }
  sc.finish(0.1);

  // The nodding line scanner: lines across y at angular resolution `res`, the nod
  // sweeping the depression angle over the patch, back and forth, until the
  // density is reached over the patch.
  LzPatch out;
  out.params = prm;
  out.safe = prm.obstacle == LzPatchParams::none;
  io::PointCloud& pc = out.cloud;
  const double res = prm.resolution_deg * kPi / 180;
  const double near = std::abs(-half - prm.sensor_x), far = std::abs(half - prm.sensor_x);
  const double el0 = std::atan2(prm.sensor_height, far) - 0.02, el1 = std::atan2(prm.sensor_height, near) + 0.02;
  const double az = std::atan2(half, near) + 0.02;
  const int per_line = int(std::ceil(2 * az / res));
  const std::size_t target = std::size_t(std::ceil(cfg.target_density * cfg.patch_size * cfg.patch_size));
  // Lines at the angular resolution, but at least ~4 sweeps to the target, so the
  // whole patch is covered even at the finest resolution (the nod is faster then).
  const double range = std::hypot(prm.sensor_height, prm.sensor_x);
  const double points_per_line = cfg.patch_size / (range * res);
  const int lines_per_sweep =
      std::max(8, std::min(int(std::ceil((el1 - el0) / res)), int(double(target) / (4 * points_per_line))));
  Vec3 o{prm.sensor_x, 0, prm.sensor_height};
  const double line_dt = per_line / cfg.pulse_rate;
  PulseOptions po;
  po.max_returns = 1;
  Return ret[2];
  std::uint64_t pulse = 0;  // time = t0 + pulse / rate (no drift from repeated sums)
  double t = t0;
  std::size_t inside = 0;
  for (int line = 0; inside < target; ++line) {
    if (line > 200000) throw Error(ErrorCode::invalid_argument, "lz patch: the scanner does not reach the patch");
    // Successive sweeps are offset by a fraction of a line so they interleave.
    const int sweep = line / lines_per_sweep, k = line % lines_per_sweep;
    const double f = (k + std::fmod(sweep * 0.618034, 1.0)) / lines_per_sweep;
    const double el = sweep % 2 == 0 ? el0 + f * (el1 - el0) : el1 - f * (el1 - el0);
    out.poses.push_back({t, o.x, o.y, o.z, 0, 0, 0, 1});  // the sensor frame is the world's (no rotation)
    for (int p = 0; p < per_line; ++p, t = t0 + double(++pulse) / cfg.pulse_rate) {
      const double a = -az + (p + 0.5) * res;
      const Ray ray{o, {std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), -std::sin(el)}};
      if (sc.cast(ray, 100, rng, po, ret) == 0) continue;
      const double r = ret[0].t + rng.normal(0, cfg.range_noise_sigma);
      const Vec3 q = ray.at(r);
      if (std::abs(q.x) > half || std::abs(q.y) > half) continue;
      ++inside;
      pc.x.push_back(f32(q.x)), pc.y.push_back(f32(q.y)), pc.z.push_back(f32(q.z));
      pc.origin_x.push_back(f32(o.x)), pc.origin_y.push_back(f32(o.y)), pc.origin_z.push_back(f32(o.z));
      pc.range.push_back(f32(r));
      pc.intensity.push_back(std::clamp(kReflectance[ret[0].label] * float(1 + 0.08 * rng.normal()), 0.0f, 1.0f));
      pc.return_number.push_back(1), pc.num_returns.push_back(1);
      pc.timestamp.push_back(t);
      pc.label.push_back(ret[0].label);
    }
    // The mount's pose drifts: a Gaussian random walk of sigma walk_sigma per sqrt(s).
    const double s = cfg.walk_sigma * std::sqrt(line_dt);
    o = o + Vec3{rng.normal(0, s), rng.normal(0, s), rng.normal(0, s)};
  }
  return out;
}

io::Calibration lz_calibration(const LzConfig& c) {
  io::Calibration cal;
  cal.sensor = "nodding line lidar (simulated, landing-zone patches)";
  cal.parameters = {{"patch_size_m", c.patch_size},       {"target_density_per_m2", c.target_density},
                    {"range_noise_sigma_m", c.range_noise_sigma}, {"walk_sigma_m_per_sqrt_s", c.walk_sigma},
                    {"pulse_rate_hz", c.pulse_rate},      {"ground_amplitude_m", c.ground_amplitude}};
  cal.label_names.assign(kLabelNames.begin(), kLabelNames.end());
  return cal;
}

}  // namespace umwelt::sim
