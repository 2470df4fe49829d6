#pragma once
// Naive reference of the elevation family (docs/ELEVATION.md), the oracle of
// tests/conformance/elevation_test.cpp and nothing else. No shared headers and
// no incremental walk: it lists every cell-boundary crossing of a ray as an
// exact rational t (__int128 cross-multiplication), sorts them (ties: y before
// x), and reads the cells and their entry / exit heights off that list.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace umwelt::naive {

struct ElevGrid {
  float roi[3] = {0.f, 0.f, 0.f};
  float res = 0.25f;
  std::uint32_t dims[2] = {1, 1};
  std::uint32_t ring[2] = {0, 0};

  std::size_t bricks(int a) const { return (dims[a] + 7) / 8; }
  std::size_t storage() const { return bricks(0) * bricks(1) * 64; }
  // Storage index of ROI cell (x, y): ring shift, then 8x8 bricks, x fastest.
  std::size_t index(std::int64_t x, std::int64_t y) const {
    const std::size_t px = (std::size_t(x) + ring[0]) % dims[0], py = (std::size_t(y) + ring[1]) % dims[1];
    return ((py / 8) * bricks(0) + px / 8) * 64 + (py % 8) * 8 + px % 8;
  }
};

constexpr std::int32_t kElevNoneLo = std::numeric_limits<std::int32_t>::max();
constexpr std::int32_t kElevNoneHi = std::numeric_limits<std::int32_t>::min();

// Scan aggregates in the device layout: 3 channels (lowest pass, highest
// endpoint, lowest endpoint) of storage() cells; stats as in elevation.hpp.
struct ElevScan {
  std::vector<std::int32_t> agg;
  std::uint32_t stats[4] = {0, 0, 0, 0};
  explicit ElevScan(const ElevGrid& g) : agg(3 * g.storage(), kElevNoneLo) {
    std::fill(agg.begin() + std::ptrdiff_t(g.storage()), agg.begin() + std::ptrdiff_t(2 * g.storage()), kElevNoneHi);
  }
};

namespace elev_detail {
__extension__ typedef __int128 i128;  // GCC and Clang; exact products of 62-bit values
constexpr std::int64_t kOne = 32768;

inline i128 floor_div(i128 a, i128 b) {  // b > 0
  i128 q = a / b;
  if (a % b != 0 && a < 0) --q;
  return q;
}

struct Rat {  // n / d, d > 0
  i128 n, d;
};
inline bool lt(const Rat& a, const Rat& b) { return a.n * b.d < b.n * a.d; }
inline bool eq(const Rat& a, const Rat& b) { return a.n * b.d == b.n * a.d; }

inline std::int64_t isqrt(std::int64_t n) {
  std::int64_t lo = 0, hi = 3037000500;  // > sqrt(2^63)
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo + 1) / 2;
    if (i128(mid) * mid <= n)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

// Fixed-point grid coordinate (2^-15 cell) of world coordinate w; false when refused.
inline bool fixed(float w, float roi, float inv, std::int64_t& q) {
  const float g = (w - roi) * inv;
  if (!(std::fabs(g) < 16384.f)) return false;
  q = static_cast<std::int64_t>(std::floor(double(g) * 32768.0));
  return true;
}
}  // namespace elev_detail

// A range in metres as fixed-point cells, as the host computes it (0: none).
inline std::uint32_t elev_fixed_range(const ElevGrid& g, float metres) {
  if (!(metres > 0.f) || std::isinf(metres)) return 0;
  const double v = std::floor(double(metres) * double(1.f / g.res) * 32768.0);
  if (v < 1.0) return 1;
  if (v > 2147483647.0) return 0;
  return static_cast<std::uint32_t>(v);
}

// One ray into the scan aggregates.
inline void elev_ray(const ElevGrid& g, const float o[3], const float p[3], std::uint32_t rmin, std::uint32_t rmax,
                     ElevScan& s) {
  using namespace elev_detail;
  const float inv = 1.f / g.res;
  std::int64_t q0[3], q1[3];
  for (int a = 0; a < 3; ++a)
    if (!fixed(o[a], g.roi[a], inv, q0[a]) || !fixed(p[a], g.roi[a], inv, q1[a])) {
      ++s.stats[0];
      return;
    }
  i128 len2 = 0;
  for (int a = 0; a < 3; ++a) len2 += i128(q1[a] - q0[a]) * (q1[a] - q0[a]);
  if (len2 == 0) {
    ++s.stats[0];
    return;
  }
  if (rmin && len2 < i128(rmin) * rmin) {
    ++s.stats[1];
    return;
  }
  bool hit = true;
  if (rmax && len2 > i128(rmax) * rmax) {
    // Cut at range rmax along the ray, rounded toward the origin per axis.
    const std::int64_t len = isqrt(static_cast<std::int64_t>(len2));
    for (int a = 0; a < 3; ++a) {
      const i128 d = q1[a] - q0[a];
      const i128 m = (d < 0 ? -d : d) * rmax / len;  // non-negative: truncation is floor
      q1[a] = static_cast<std::int64_t>(q0[a] + (d < 0 ? -m : m));
    }
    hit = false;
    ++s.stats[2];
  }
  const i128 dz = q1[2] - q0[2];
  auto z_at = [&](const Rat& t) { return static_cast<std::int32_t>(q0[2] + floor_div(t.n * dz, t.d)); };

  // Entry into the ROI: the latest slab entry over x and y.
  Rat tin{0, 1};
  bool miss = false;
  for (int a = 0; a < 2; ++a) {
    const i128 lim = i128(g.dims[a]) * kOne, d = q1[a] - q0[a];
    Rat t{-1, 1};
    if (q0[a] < 0) {
      if (d <= 0) miss = true;
      t = {-i128(q0[a]), d};
    } else if (q0[a] >= lim) {
      if (d >= 0) miss = true;
      t = {q0[a] - lim, -d};
    }
    if (!miss && t.n >= 0 && lt(tin, t)) tin = t;
  }
  if (!miss && lt(Rat{1, 1}, tin)) miss = true;

  bool touched = false;
  if (!miss) {
    std::int64_t c[2];
    std::int64_t end[2];
    for (int a = 0; a < 2; ++a) {
      const i128 d = q1[a] - q0[a];
      c[a] = static_cast<std::int64_t>(floor_div(i128(q0[a]) * tin.d + tin.n * d, tin.d * kOne));
      end[a] = static_cast<std::int64_t>(floor_div(q1[a], kOne));
    }
    struct Crossing {
      Rat t;
      int axis;
    };
    std::vector<Crossing> xs;
    for (int a = 0; a < 2; ++a) {
      const i128 d = q1[a] - q0[a];
      if (d > 0)
        for (std::int64_t b = c[a] + 1; b <= end[a]; ++b) xs.push_back({{i128(b) * kOne - q0[a], d}, a});
      else if (d < 0)
        for (std::int64_t b = c[a]; b > end[a]; --b) xs.push_back({{q0[a] - i128(b) * kOne, -d}, a});
    }
    std::stable_sort(xs.begin(), xs.end(), [](const Crossing& x, const Crossing& y) {
      if (!eq(x.t, y.t)) return lt(x.t, y.t);
      return x.axis > y.axis;  // y steps before x on a tie
    });
    Rat entry = tin;
    auto visit = [&](bool last, const Rat& exit) {
      if (c[0] < 0 || c[1] < 0 || c[0] >= std::int64_t(g.dims[0]) || c[1] >= std::int64_t(g.dims[1])) return;
      touched = true;
      const std::size_t i = g.index(c[0], c[1]), n = g.storage();
      if (last && hit) {
        const auto z = static_cast<std::int32_t>(q1[2]);
        s.agg[n + i] = std::max(s.agg[n + i], z);
        s.agg[2 * n + i] = std::min(s.agg[2 * n + i], z);
      } else {
        s.agg[i] = std::min(s.agg[i], std::max(z_at(entry), z_at(exit)));
      }
    };
    for (const Crossing& x : xs) {
      visit(false, x.t);
      const i128 d = q1[x.axis] - q0[x.axis];
      c[x.axis] += d > 0 ? 1 : -1;
      entry = x.t;
    }
    visit(true, Rat{1, 1});
  }
  if (!touched) ++s.stats[3];
}

// World height of fixed-point height q: float(q) * (res / 2^15), then + roi z.
inline float elev_height(const ElevGrid& g, std::int32_t q) {
  const float scaled = static_cast<float>(q) * (g.res / 32768.f);
  return g.roi[2] + scaled;
}

// The merge rule: passes lower max_z (and min_z with it), then endpoints widen
// [min_z, max_z]. Unknown cells are min +inf, max -inf.
inline void elev_merge(const ElevGrid& g, const ElevScan& s, std::vector<float>& min_z, std::vector<float>& max_z) {
  const std::size_t n = g.storage();
  for (std::size_t i = 0; i < n; ++i) {
    float lo = min_z[i], hi = max_z[i];
    if (s.agg[i] != kElevNoneLo) {
      const float pass = elev_height(g, s.agg[i]);
      if (pass < hi) {
        hi = pass;
        lo = std::min(lo, pass);
      }
    }
    if (s.agg[n + i] != kElevNoneHi) {
      const float top = elev_height(g, s.agg[n + i]), bottom = elev_height(g, s.agg[2 * n + i]);
      if (!(hi >= top)) hi = top;
      if (!(lo <= bottom)) lo = bottom;
    }
    min_z[i] = lo;
    max_z[i] = hi;
  }
}

}  // namespace umwelt::naive
