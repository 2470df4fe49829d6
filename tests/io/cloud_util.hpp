#pragma once
// Helpers of the point-cloud tests: random clouds with chosen columns, and a
// scratch directory in the build tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "umwelt/io/point_cloud.hpp"

namespace umwelt::test {

struct Columns {
  bool intensity = true, label = true, origin = true, range = true, returns = true, time = true, rgb = true;
};

// n points; x, y, z are exact f32 values when coord_type is f32 (so that a
// binary round trip must be bit-exact), spread over a few hundred metres.
inline io::PointCloud random_cloud(std::size_t n, unsigned seed, io::CoordType t = io::CoordType::f32,
                                   Columns c = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-300.0, 300.0), pos(0.0, 1000.0);
  io::PointCloud p;
  p.coord_type = t;
  auto coord = [&] {
    const double v = u(rng);
    return t == io::CoordType::f32 ? double(float(v)) : v;
  };
  for (std::size_t i = 0; i < n; ++i) {
    p.x.push_back(coord());
    p.y.push_back(coord());
    p.z.push_back(coord());
    if (c.intensity) p.intensity.push_back(float(std::floor(pos(rng) * 60)));  // integral: LAS stores u16
    if (c.label) p.label.push_back(static_cast<std::uint32_t>(rng() % 10));
    if (c.origin) {
      p.origin_x.push_back(coord());
      p.origin_y.push_back(coord());
      p.origin_z.push_back(coord());
    }
    if (c.range) p.range.push_back(float(pos(rng)));
    if (c.returns) {
      const auto nr = static_cast<std::uint8_t>(1 + rng() % 5);
      p.num_returns.push_back(nr);
      p.return_number.push_back(static_cast<std::uint8_t>(1 + rng() % nr));
    }
    if (c.time) p.timestamp.push_back(1.7e9 + pos(rng) * 1e-3 * double(i));
    if (c.rgb) p.rgb.push_back(rng() & 0xffffffu);
  }
  return p;
}

inline std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::path(UMWELT_IO_SCRATCH);
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace umwelt::test
