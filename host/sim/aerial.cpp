// The aerial suburban scene and the helicopter's nodding line scanner (thesis ch. 3).
#include "umwelt/sim/aerial.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "umwelt/error.hpp"

namespace umwelt::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTile = 40;  // m of flight line per layout tile (each tile has its own seed)

// A rectangle on the ground (centre, half sizes, yaw) that sets the surface class.
struct Zone {
  double cx, cy, hx, hy, yaw;
  std::uint8_t label;
};
struct Mound {
  double cx, cy, radius, height;
};

// Catenary parameter a for a span of horizontal length L with sag s: s = a (cosh(L / 2a) - 1).
double catenary_a(double L, double s) {
  double lo = 1e-3, hi = 1e6;
  for (int k = 0; k < 200; ++k) {
    const double m = std::sqrt(lo * hi);
    (m * (std::cosh(L / (2 * m)) - 1) > s ? lo : hi) = m;
  }
  return std::sqrt(lo * hi);
}

float f32(double v) { return static_cast<float>(v); }
}  // namespace

AerialSim::AerialSim(const AerialConfig& cfg, std::uint64_t seed, int scans) : cfg_(cfg), seed_(seed) {
  scene_ = std::make_unique<Scene>();
  Scene& sc = *scene_;
  // The covered ground: the flight line plus what the scanner sees ahead and aside.
  const double reach = cfg.altitude * std::tan((std::max(cfg.nod_max_deg, cfg.fov_deg / 2) + 15) * kPi / 180) + 20;
  const double length = cfg.speed * cfg.scan_seconds * std::max(scans, 1);
  const int tile0 = int(std::floor(-reach / kTile)), tile1 = int(std::ceil((length + reach) / kTile));
  const double x0 = tile0 * kTile, x1 = tile1 * kTile, y0 = -cfg.width / 2, y1 = cfg.width / 2;
  // The terrain is a 0.5 m grid over all of it: refuse sizes that would not fit in memory.
  const double samples = ((x1 - x0) / 0.5 + 1) * (cfg.width / 0.5 + 1);
  if (samples > 5e7)
    throw Error(ErrorCode::invalid_argument,
                "aerial: a scene of " + std::to_string(int(x1 - x0)) + " m x " + std::to_string(int(cfg.width)) +
                    " m needs " + std::to_string(std::uint64_t(samples)) +
                    " terrain samples (at most 5e7): fly fewer scans, slower, or over a narrower width");

  std::vector<Zone> zones;
  std::vector<Mound> mounds;
  const double road_half = 2.75;  // a 5.5 m residential road
  // Pole k stands near x = k * spacing on the north side of the road; its position
  // depends only on (seed, k), so neighbouring tiles agree on the wires between them.
  auto pole_at = [&](std::int64_t k) {
    Rng r(mix_seed(seed, 0x70000000ull + std::uint64_t(k)));
    return Vec3{k * cfg.pole_spacing + r.uniform(-3, 3), road_half + 3.0 + r.uniform(0, 1), 0};
  };

  struct Deferred {  // objects placed before the terrain exists; stood on it afterwards
    enum Kind { house, tree, shrub, car, person } kind;
    double x, y, a, b, c, d, yaw;
    bool flag;
  };
  std::vector<Deferred> objects;
  zones.push_back({(x0 + x1) / 2, 0, (x1 - x0) / 2, road_half, 0, paved});
  for (int tile = tile0; tile < tile1; ++tile) {
    Rng r(mix_seed(seed, std::uint64_t(std::int64_t(tile)) + 0x1000));
    const double tx = tile * kTile;
    if (r.chance(0.15)) zones.push_back({tx + r.uniform(10, 30), 0, 3, cfg.width / 2, 0, paved});  // cross street
    for (double side : {1.0, -1.0}) {
      bool has_house = r.chance(cfg.house_probability);
      const double hx = r.uniform(4, 7), hy = r.uniform(3.5, 5.5);
      const double cx = tx + r.uniform(12, 28), cy = side * (road_half + 9 + hy + r.uniform(0, 6));
      const double yaw = r.uniform(-0.15, 0.15);
      if (has_house) {
        const double wall = r.uniform(3, 6.5);
        const bool pitched = r.chance(cfg.pitched_fraction);
        const double rise = pitched ? r.uniform(1.5, 3.5) : 0;
        objects.push_back({Deferred::house, cx, cy, hx, hy, wall, rise, yaw, pitched});
        if (r.chance(0.3)) mounds.push_back({cx, cy, std::max(hx, hy) * 2.2, r.uniform(0.8, 2.0)});
        zones.push_back({cx, cy, hx + 6, hy + 5, yaw, low_vegetation});  // lawn
        // Driveway from the road to the house, sometimes a parking lot with cars.
        const double dx = cx + hx + 2.5;
        zones.push_back({dx, (cy + side * road_half) / 2, 1.3, std::abs(cy - side * road_half) / 2, 0, paved});
        if (r.chance(0.35)) {
          const double lx = cx - hx - 8, ly = cy;
          zones.push_back({lx, ly, 6, 5, 0, paved});
          const int cars = 1 + int(r.below(3));
          for (int k = 0; k < cars; ++k)
            objects.push_back({Deferred::car, lx - 4 + 3.0 * k, ly + r.uniform(-1.5, 1.5), 2.25, 0.9, 1.5, 0,
                               r.uniform(-0.1, 0.1) + kPi / 2, false});
        }
        for (int k = 0, n = int(r.poisson(2.5)); k < n; ++k) {
          const double a = r.uniform(0, 2 * kPi);
          objects.push_back({Deferred::shrub, cx + (hx + 2) * std::cos(a), cy + (hy + 2) * std::sin(a),
                             r.uniform(0.6, 1.4), r.uniform(0.5, 1.2), 0, 0, 0, false});
        }
      }
      if (r.chance(cfg.meadow_fraction))
        zones.push_back({tx + r.uniform(5, 35), side * r.uniform(30, cfg.width / 2), r.uniform(6, 14),
                         r.uniform(5, 12), r.uniform(0, kPi), low_vegetation});
    }
    for (int k = 0, n = int(r.poisson(cfg.cars_per_tile)); k < n; ++k)
      objects.push_back({Deferred::car, tx + r.uniform(0, kTile), (r.chance(0.5) ? 1 : -1) * 1.4, 2.25, 0.9,
                         r.uniform(1.4, 1.7), 0, r.uniform(-0.05, 0.05), false});
    for (int k = 0, n = int(r.poisson(cfg.people_per_tile)); k < n; ++k)
      objects.push_back({Deferred::person, tx + r.uniform(0, kTile), (r.chance(0.5) ? 1 : -1) * r.uniform(4, 8),
                         0.25, r.uniform(1.6, 1.9), 0, 0, 0, false});
    const double area_ha = kTile * cfg.width / 1e4;
    for (int k = 0, n = int(r.poisson(cfg.trees_per_hectare * area_ha)); k < n; ++k)
      objects.push_back({Deferred::tree, tx + r.uniform(0, kTile), r.uniform(y0, y1), r.uniform(2.5, 5.5),
                         r.uniform(0.8, 1.3), r.uniform(2, 6), 0, 0, false});
    for (int k = 0, n = int(r.poisson(cfg.shrubs_per_hectare * area_ha)); k < n; ++k)
      objects.push_back({Deferred::shrub, tx + r.uniform(0, kTile), r.uniform(y0, y1), r.uniform(0.6, 1.6),
                         r.uniform(0.5, 1.4), 0, 0, 0, false});
  }

  // Terrain: a slope, hills and roughness as value noise, and mounds under some houses.
  HeightField& hf = sc.terrain;
  hf.cell = 0.5;
  hf.x0 = x0, hf.y0 = y0;
  hf.nx = int((x1 - x0) / hf.cell) + 1, hf.ny = int((y1 - y0) / hf.cell) + 1;
  hf.h.resize(std::size_t(hf.nx) * std::size_t(hf.ny));
  const std::uint64_t ns = mix_seed(seed, 0x7e77a1);
  for (int j = 0; j < hf.ny; ++j)
    for (int i = 0; i < hf.nx; ++i) {
      const double x = x0 + i * hf.cell, y = y0 + j * hf.cell;
      double h = cfg.slope * x + cfg.hills * value_noise(ns, x / 70, y / 70) +
                 cfg.roughness * (0.7 * value_noise(ns + 1, x / 9, y / 9) + 0.3 * value_noise(ns + 2, x / 2.5, y / 2.5));
      // Roads and lots are graded flat across: damp the roughness near the road.
      if (std::abs(y) < road_half + 1) h -= cfg.roughness * 0.9 * (0.7 * value_noise(ns + 1, x / 9, y / 9) +
                                                                   0.3 * value_noise(ns + 2, x / 2.5, y / 2.5));
      for (const Mound& m : mounds) {
        const double d2 = ((x - m.cx) * (x - m.cx) + (y - m.cy) * (y - m.cy)) / (m.radius * m.radius);
        if (d2 < 9) h += m.height * std::exp(-d2);
      }
      hf.h[std::size_t(j) * std::size_t(hf.nx) + std::size_t(i)] = float(h);
    }
  // Surface classes: ground, then lawns/meadows, then paved on top.
  sc.surface.assign(hf.h.size(), ground);
  for (int pass = 0; pass < 2; ++pass)
    for (const Zone& z : zones) {
      if ((z.label == paved) != (pass == 1)) continue;
      const double cs = std::cos(z.yaw), sn = std::sin(z.yaw), ext = std::abs(z.hx * cs) + std::abs(z.hy * sn) +
                                                                    std::abs(z.hx * sn) + std::abs(z.hy * cs);
      const int i0 = std::max(0, int((z.cx - ext - x0) / hf.cell)), i1 = std::min(hf.nx - 1, int((z.cx + ext - x0) / hf.cell) + 1);
      const int j0 = std::max(0, int((z.cy - ext - y0) / hf.cell)), j1 = std::min(hf.ny - 1, int((z.cy + ext - y0) / hf.cell) + 1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double dx = x0 + i * hf.cell - z.cx, dy = y0 + j * hf.cell - z.cy;
          if (std::abs(dx * cs + dy * sn) <= z.hx && std::abs(-dx * sn + dy * cs) <= z.hy)
            sc.surface[std::size_t(j) * std::size_t(hf.nx) + std::size_t(i)] = z.label;
        }
    }
  hf.finish();

  // Objects stood on the terrain. Trees and shrubs keep off roads and houses.
  std::vector<std::array<double, 4>> footprints;  // x, y, radius of houses (for tree rejection)
  for (const Deferred& o : objects)
    if (o.kind == Deferred::house) footprints.push_back({o.x, o.y, std::hypot(o.a, o.b) + 1, 0});
  auto clear_of_buildings = [&](double x, double y, double r) {
    for (const auto& f : footprints)
      if (std::hypot(x - f[0], y - f[1]) < f[2] + r) return false;
    return true;
  };
  for (const Deferred& o : objects) {
    switch (o.kind) {
      case Deferred::house: {
        const double cs = std::cos(o.yaw), sn = std::sin(o.yaw);
        double base = kNoHit;
        for (double u : {-1.0, 0.0, 1.0})
          for (double v : {-1.0, 0.0, 1.0})
            base = std::min(base, hf.height(o.x + u * o.a * cs - v * o.b * sn, o.y + u * o.a * sn + v * o.b * cs));
        base -= 0.3;
        const double top = hf.height(o.x, o.y) + o.c;
        const double hz = (top - base) / 2;
        // Faces: +u, -u, +v, -v walls; top roof (flat) or hidden under the gable; bottom.
        sc.add_convex(make_box({o.x, o.y, base + hz}, {o.a, o.b, hz}, o.yaw), wall,
                      {wall, wall, wall, wall, std::uint8_t(o.flag ? wall : roof), wall});
        if (o.flag)  // ridge along the longer side
          sc.add_convex(make_gable({o.x, o.y, top}, o.a, o.b, o.d, o.yaw), roof, {roof, roof, wall, wall, roof});
        break;
      }
      case Deferred::tree: {
        const double rh = o.a, rz = o.a * o.b;
        if (std::abs(o.y) < road_half + 0.5 || !clear_of_buildings(o.x, o.y, rh * 0.5)) break;
        const double g = hf.height(o.x, o.y);
        sc.add_cylinder({{o.x, o.y, g - 0.2}, {0, 0, 1}, o.c + 0.2 + rz * 0.5, 0.2}, canopy);
        sc.add_ellipsoid({{o.x, o.y, g + o.c + rz}, {rh, rh, rz}}, canopy, 0.8, 0.25);
        break;
      }
      case Deferred::shrub: {
        if (std::abs(o.y) < road_half + 0.5 || !clear_of_buildings(o.x, o.y, o.a)) break;
        const double g = hf.height(o.x, o.y);
        sc.add_ellipsoid({{o.x, o.y, g + o.b * 0.6}, {o.a, o.a, o.b}}, low_vegetation, 2.0, 0.35);
        break;
      }
      case Deferred::car: {
        const double g = hf.height(o.x, o.y);
        sc.add_convex(make_box({o.x, o.y, g + o.c / 2 + 0.05}, {o.a, o.b, o.c / 2}, o.yaw), obstacle);
        break;
      }
      case Deferred::person: {
        const double g = hf.height(o.x, o.y);
        sc.add_cylinder({{o.x, o.y, g - 0.05}, {0, 0, 1}, o.b, o.a}, obstacle);
        break;
      }
    }
  }
  // Utility poles with three wires to the next pole, each a catenary of thin cylinders.
  const std::int64_t k0 = std::int64_t(std::floor(x0 / cfg.pole_spacing)), k1 = std::int64_t(std::ceil(x1 / cfg.pole_spacing));
  const double pole_h = 9, wire_r = 0.04;  // wire radius: the beam footprint that still returns an echo
  for (std::int64_t k = k0; k <= k1; ++k) {
    Vec3 a = pole_at(k), b = pole_at(k + 1);
    if (a.x < x0 || a.x > x1) continue;
    a.z = hf.height(a.x, a.y);
    b.z = hf.height(b.x, b.y);
    sc.add_cylinder({{a.x, a.y, a.z - 0.5}, {0, 0, 1}, pole_h + 0.5, 0.15}, pole);
    if (b.x > x1) continue;
    Rng r(mix_seed(seed, 0x80000000ull + std::uint64_t(k)));
    for (int w = 0; w < 3; ++w) {
      const double off = (w - 1) * 0.6, drop = w == 1 ? 0.4 : 0.0;
      const Vec3 pa{a.x, a.y + off, a.z + pole_h - drop}, pb{b.x, b.y + off, b.z + pole_h - drop};
      const double L = std::hypot(pb.x - pa.x, pb.y - pa.y), sag = r.uniform(0.4, 1.0);
      const double ca = catenary_a(L, sag);
      const int segments = 10;
      Vec3 prev = pa;
      for (int s = 1; s <= segments; ++s) {
        const double f = double(s) / segments;
        const double u = f * L - L / 2;
        const Vec3 cur{pa.x + f * (pb.x - pa.x), pa.y + f * (pb.y - pa.y),
                       pa.z + f * (pb.z - pa.z) - sag + ca * (std::cosh(u / ca) - 1)};
        const Vec3 d = cur - prev;
        sc.add_cylinder({prev, normalized(d), norm(d), wire_r}, wire);
        prev = cur;
      }
    }
  }
  sc.finish(4.0);
}

io::Pose AerialSim::pose_at(double t) const {
  // A straight line along +x with a gentle weave; level flight at `altitude` over the
  // terrain's mean plane; heading along the velocity.
  const double w = 2 * kPi / 60;
  io::Pose p;
  p.t = t;
  p.x = cfg_.speed * t;
  p.y = 4 * std::sin(w * t);
  p.z = cfg_.altitude + cfg_.slope * p.x;
  const double yaw = std::atan2(4 * w * std::cos(w * t), cfg_.speed);
  p.qx = 0, p.qy = 0, p.qz = std::sin(yaw / 2), p.qw = std::cos(yaw / 2);
  return p;
}

io::PointCloud AerialSim::scan(int index, std::vector<io::Pose>* poses) {
  Rng rng(mix_seed(seed_, 0x5ca40000ull + std::uint64_t(index)));
  const AerialConfig& c = cfg_;
  io::PointCloud pc;
  const std::size_t lines = std::size_t(std::llround(c.lines_per_second * c.scan_seconds));
  const std::size_t per_line = std::size_t(std::llround(c.pulse_rate / c.lines_per_second));
  const std::size_t reserve = lines * per_line * 3 / 2;
  for (auto* v : {&pc.x, &pc.y, &pc.z, &pc.origin_x, &pc.origin_y, &pc.origin_z, &pc.timestamp}) v->reserve(reserve);
  pc.intensity.reserve(reserve), pc.range.reserve(reserve), pc.label.reserve(reserve);
  pc.return_number.reserve(reserve), pc.num_returns.reserve(reserve);
  const double fov = c.fov_deg * kPi / 180, nod0 = c.nod_min_deg * kPi / 180, nod1 = c.nod_max_deg * kPi / 180;
  Return ret[8];
  PulseOptions po = c.pulse;
  po.max_returns = std::clamp(po.max_returns, 1, 8);
  last_pulses_ = 0;
  for (std::size_t l = 0; l < lines; ++l) {
    const double tl = index * c.scan_seconds + double(l) / c.lines_per_second;
    const io::Pose pose = pose_at(tl);
    if (poses) poses->push_back(pose);
    const double yaw = 2 * std::atan2(pose.qz, pose.qw), cy = std::cos(yaw), sy = std::sin(yaw);
    // Nodding: a triangle wave between nod_min and nod_max.
    const double phase = std::fmod(tl / c.nod_period, 1.0);
    const double nod = nod0 + (nod1 - nod0) * (phase < 0.5 ? 2 * phase : 2 - 2 * phase);
    const double cn = std::cos(nod), sn = std::sin(nod);
    for (std::size_t k = 0; k < per_line; ++k) {
      const double t = tl + double(k) / c.pulse_rate;
      const double a = -fov / 2 + fov * (double(k) + 0.5) / double(per_line);
      // Sensor frame: x forward, y left, z up; the line sweeps about x, the nod tilts it forwards.
      const double bx = std::cos(a) * sn, by = std::sin(a), bz = -std::cos(a) * cn;
      const Ray ray{{pose.x + c.speed * (t - tl), pose.y, pose.z}, {cy * bx - sy * by, sy * bx + cy * by, bz}};
      ++last_pulses_;
      const int n = scene_->cast(ray, c.range_max + c.range_noise, rng, po, ret);
      int kept = 0;
      double ranges[8];
      for (int i = 0; i < n; ++i) {
        ranges[i] = ret[i].t + rng.uniform(-c.range_noise, c.range_noise);
        if (ranges[i] >= c.range_min && ranges[i] <= c.range_max) ++kept;
      }
      for (int i = 0, number = 0; i < n; ++i) {
        if (ranges[i] < c.range_min || ranges[i] > c.range_max) continue;
        const Vec3 p = ray.at(ranges[i]);
        pc.x.push_back(f32(p.x)), pc.y.push_back(f32(p.y)), pc.z.push_back(f32(p.z));
        pc.origin_x.push_back(f32(ray.o.x)), pc.origin_y.push_back(f32(ray.o.y)), pc.origin_z.push_back(f32(ray.o.z));
        pc.range.push_back(f32(ranges[i]));
        const float refl = kReflectance[ret[i].label] * float(1 + 0.08 * rng.normal());
        pc.intensity.push_back(std::clamp(refl, 0.0f, 1.0f));
        pc.return_number.push_back(std::uint8_t(++number));
        pc.num_returns.push_back(std::uint8_t(kept));
        pc.timestamp.push_back(t);
        pc.label.push_back(ret[i].label);
      }
    }
  }
  return pc;
}

std::vector<double> voxel_label_fractions(const std::vector<io::PointCloud>& clouds, double voxel) {
  std::unordered_map<std::uint64_t, std::array<std::uint32_t, label_count>> votes;
  for (const auto& c : clouds)
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c.label.empty() || c.label[i] >= label_count) continue;
      const auto q = [&](double v) { return std::uint64_t(std::int64_t(std::floor(v / voxel)) + (1 << 20)) & 0x1fffff; };
      votes[q(c.x[i]) | q(c.y[i]) << 21 | q(c.z[i]) << 42][c.label[i]]++;
    }
  std::vector<double> f(label_count, 0.0);
  for (const auto& [key, v] : votes) f[std::size_t(std::max_element(v.begin(), v.end()) - v.begin())] += 1;
  for (double& x : f) x /= std::max<double>(1, double(votes.size()));
  return f;
}

io::Calibration aerial_calibration(const AerialConfig& c) {
  io::Calibration cal;
  cal.sensor = "nodding line lidar (simulated)";
  cal.parameters = {{"fov_deg", c.fov_deg},         {"nod_min_deg", c.nod_min_deg}, {"nod_max_deg", c.nod_max_deg},
                    {"nod_period_s", c.nod_period}, {"pulse_rate_hz", c.pulse_rate}, {"lines_per_second", c.lines_per_second},
                    {"range_min_m", c.range_min},   {"range_max_m", c.range_max},   {"range_noise_m", c.range_noise},
                    {"max_returns", c.pulse.max_returns}, {"altitude_m", c.altitude}, {"speed_mps", c.speed}};
  cal.label_names.assign(kLabelNames.begin(), kLabelNames.end());
  return cal;
}

}  // namespace umwelt::sim
