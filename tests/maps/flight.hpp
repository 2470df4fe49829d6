#pragma once
// A generated lidar flight for the map tests: a sensor 20 m above sloped,
// wavy ground with a flat-roofed house, moving 4 m along x per frame, each
// ray from the sensor (drifting a little along the frame) to a point on the
// ground or the roof. Coordinates are multiples of 2^-10 m, so adding a UTM
// offset in double is exact: the shifted flight is the same flight.
#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace umwelt::test {

struct FlightFrame {
  std::vector<double> points, origins;  // x, y, z triples, one origin per point
  std::array<double, 3> sensor{};       // the frame's first ray origin
};

inline double quantize(double v) { return std::ldexp(std::round(std::ldexp(v, 10)), -10); }

inline double ground_height(double x, double y) {
  const bool roof = x > 10 && x < 16 && y > -4 && y < 4;
  return 0.05 * x + 0.5 * std::sin(0.3 * y) + (roof ? 6.0 : 0.0);
}

// `frames` frames of `rays` rays; frame `empty_frame` (if in range) has none.
inline std::vector<FlightFrame> generated_flight(int frames, int rays, std::array<double, 3> offset = {0, 0, 0},
                                                 int empty_frame = -1) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> across(-10.0, 10.0), drift(0.0, 0.5);
  std::vector<FlightFrame> out(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    FlightFrame& f = out[static_cast<std::size_t>(k)];
    const double sx = 0.3 + 4.0 * k, sy = -0.7 + 0.25 * k, sz = 20.0;
    const int n = k == empty_frame ? 0 : rays;
    for (int r = 0; r < n; ++r) {
      const double ox = sx + drift(rng), px = ox + across(rng), py = sy + across(rng);
      const double o[3] = {ox, sy, sz}, p[3] = {px, py, ground_height(px, py)};
      for (int a = 0; a < 3; ++a) {
        f.origins.push_back(quantize(o[a]) + offset[static_cast<std::size_t>(a)]);
        f.points.push_back(quantize(p[a]) + offset[static_cast<std::size_t>(a)]);
      }
    }
    if (n > 0) f.sensor = {f.origins[0], f.origins[1], f.origins[2]};
  }
  return out;
}

}  // namespace umwelt::test
