#pragma once
// Naive reference of the image family, written from docs/KERNELS.md ("image"):
// positions and the blend in double, from the f32 scale the contract names.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace umwelt::test::naive {

struct ImageCase {
  std::uint32_t width, height, channels, stride;  // stride in bytes
  std::uint32_t out_w, out_h;
  bool linear;
  std::array<std::uint32_t, 3> map;
  std::array<float, 3> mean, scale;
};

// [3, out_h, out_w] from `bytes` (the image at byte 0).
inline std::vector<double> image_input(const std::vector<std::uint8_t>& bytes, const ImageCase& c) {
  std::vector<double> out(std::size_t(3) * c.out_h * c.out_w);
  auto px = [&](std::uint32_t y, std::uint32_t x, std::uint32_t ch) {
    return double(bytes[std::size_t(y) * c.stride + std::size_t(x) * c.channels + ch]);
  };
  // Position along an axis (linear): half-pixel centres, clamped at 0 and the last pixel.
  struct Tap {
    std::uint32_t lo, hi;
    double w;
  };
  auto tap = [](std::uint32_t o, std::uint32_t n, std::uint32_t m) {
    const double s = double(float(double(n) / double(m)));
    const double f = std::max((o + 0.5) * s - 0.5, 0.0);
    const std::uint32_t lo = std::min<std::uint32_t>(std::uint32_t(std::floor(f)), n - 1);
    return lo + 1 < n ? Tap{lo, lo + 1, f - lo} : Tap{lo, lo, 0.0};
  };
  for (std::uint32_t ch = 0; ch < 3; ++ch)
    for (std::uint32_t y = 0; y < c.out_h; ++y)
      for (std::uint32_t x = 0; x < c.out_w; ++x) {
        double v;
        if (!c.linear) {
          v = px(std::uint32_t(std::uint64_t(y) * c.height / c.out_h), std::uint32_t(std::uint64_t(x) * c.width / c.out_w),
                 c.map[ch]);
        } else {
          const Tap ty = tap(y, c.height, c.out_h), tx = tap(x, c.width, c.out_w);
          const std::uint32_t s = c.map[ch];
          v = (1 - ty.w) * ((1 - tx.w) * px(ty.lo, tx.lo, s) + tx.w * px(ty.lo, tx.hi, s)) +
              ty.w * ((1 - tx.w) * px(ty.hi, tx.lo, s) + tx.w * px(ty.hi, tx.hi, s));
        }
        out[(std::size_t(ch) * c.out_h + y) * c.out_w + x] = (v - c.mean[ch]) * c.scale[ch];
      }
  return out;
}

}  // namespace umwelt::test::naive
