#pragma once
// Aerial lidar scans with the geometry of thesis section 3.4.2, for the
// ray-casting benchmark: one sensor position 40 m above flat ground, 20 000
// returns, ranges 10-200 m (mean about 60 m): 70 % ground returns up to 65
// degrees off nadir, 20 % returns from canopy and roofs 10-38 m away, 10 %
// far returns at grazing angles. Seeded and self-contained (std::mt19937_64
// and hand-written uniforms, so every standard library gives the same rays).
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace umwelt::bench {

struct RaySet {
  std::vector<float> points;   // x, y, z per return (world, metres)
  float origin[3] = {0, 0, 0};  // the sensor
  std::size_t size() const { return points.size() / 3; }
};

inline RaySet aerial_scan(std::uint64_t seed, std::size_t n = 20000) {
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (double(rng() >> 11) * 0x1.0p-53); };
  constexpr double kPi = 3.14159265358979323846, kDeg = kPi / 180.0;
  RaySet s;
  s.origin[0] = 0.1f;
  s.origin[1] = 0.2f;
  s.origin[2] = 40.0f;
  s.points.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double kind = uniform(0, 1), az = uniform(0, 2 * kPi);
    double off, range;
    if (kind < 0.7) {  // ground, with +-5 cm of terrain noise
      off = uniform(0, 65) * kDeg;
      range = (40.0 + uniform(-0.05, 0.05)) / std::cos(off);
    } else if (kind < 0.9) {  // canopy, roofs
      off = uniform(0, 50) * kDeg;
      range = uniform(10, 38);
    } else {  // far returns at grazing angles
      off = uniform(70, 78) * kDeg;
      range = std::min(200.0, 40.0 / std::cos(off));
    }
    const double dx = std::sin(off) * std::cos(az), dy = std::sin(off) * std::sin(az), dz = -std::cos(off);
    s.points.push_back(static_cast<float>(s.origin[0] + range * dx));
    s.points.push_back(static_cast<float>(s.origin[1] + range * dy));
    s.points.push_back(static_cast<float>(s.origin[2] + range * dz));
  }
  return s;
}

// The benchmarks' scans: `count` seeds from 1000 on, made once and cycled.
inline const std::vector<RaySet>& aerial_scans(int count = 4) {
  static const std::vector<RaySet> s = [count] {
    std::vector<RaySet> v;
    for (int i = 0; i < count; ++i) v.push_back(aerial_scan(1000 + static_cast<std::uint64_t>(i)));
    return v;
  }();
  return s;
}

}  // namespace umwelt::bench
