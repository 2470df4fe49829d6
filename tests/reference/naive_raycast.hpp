#pragma once
// Naive reference of the raycast family, written from docs/RAYCAST.md and
// sharing no code with the runtime: the walk is not the incremental DDA of
// umwelt_ray.h but a global sort of every boundary crossing after the ROI
// entry (exact __int128 cross-multiplication, ties z before y before x), from
// the voxel of the exact entry point, then a filter to the ROI. Grids are accumulated in storage order of the brick/ring
// layout, computed here with divisions and remainders.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace umwelt::naive::ray {

using i64 = std::int64_t;
__extension__ typedef __int128 i128;  // GCC/Clang extension: exact 128-bit products
constexpr i64 kOne = 32768;  // one voxel in fixed point

struct Geo {
  std::array<float, 3> lo{};
  float res = 0.25f;
  std::array<std::uint32_t, 3> dims{};
  std::array<std::uint32_t, 3> ring{};
  std::size_t storage_size() const {
    const std::size_t bz = dims[2] == 1 ? 1 : 8;
    return std::size_t((dims[0] + 7) / 8) * ((dims[1] + 7) / 8) * ((dims[2] + bz - 1) / bz) * 64 * bz;
  }
  std::size_t index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    const std::uint32_t v[3] = {x, y, z};
    std::size_t p[3];
    for (int a = 0; a < 3; ++a) p[a] = (std::size_t{v[a]} + ring[std::size_t(a)]) % dims[std::size_t(a)];
    const std::size_t bz = dims[2] == 1 ? 1 : 8;
    const std::size_t nbx = (dims[0] + 7) / 8, nby = (dims[1] + 7) / 8;
    const std::size_t brick = ((p[2] / bz) * nby + p[1] / 8) * nbx + p[0] / 8;
    return brick * 64 * bz + ((p[2] % bz) * 8 + p[1] % 8) * 8 + p[0] % 8;
  }
};

struct Options {
  float min_range = 0, max_range = 0;
  bool ignore_endpoint = false;
};

enum : std::uint32_t { nonfinite = 1, far = 2, zero = 4, shorter = 8, cut = 16, missed = 32, hit = 64 };

struct Result {
  std::uint32_t flags = 0;
  std::vector<std::array<int, 3>> visits;  // passes, then the hit if flags & hit
};

inline i64 floordiv(i64 a, i64 b) {
  i64 q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

// Fixed-point range: floor(range * (1/res as f32) * 2^15), in double, clamped to 2^31 - 1.
inline i64 fixed_range(const Geo& g, float range) {
  const double r = std::floor(double(range) * double(1.0f / g.res) * 32768.0);
  if (!(r > 0)) return 0;
  return r >= 2147483647.0 ? 2147483647 : i64(r);
}

// 0 ok, else nonfinite / far. Grid coordinate (w - lo) * inv_res in f32.
inline std::uint32_t quantize(const Geo& g, const float* w, i64* q) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(w[a])) return nonfinite;
  const float inv = 1.0f / g.res;
  for (int a = 0; a < 3; ++a) {
    volatile float d = w[a] - g.lo[std::size_t(a)];  // no contraction into an FMA
    volatile float gc = d * inv;
    const float c = gc;
    if (!(std::fabs(c) < 16384.0f)) return far;
    q[a] = i64(std::floor(double(c) * 32768.0));
  }
  return 0;
}

inline i64 isqrt(i128 n) {
  i64 r = i64(std::sqrt(static_cast<long double>(n)));
  while (i128(r) * r > n) --r;
  while (i128(r + 1) * (r + 1) <= n) ++r;
  return r;
}

inline bool inside(const Geo& g, const std::array<int, 3>& v) {
  for (int a = 0; a < 3; ++a)
    if (v[std::size_t(a)] < 0 || v[std::size_t(a)] >= int(g.dims[std::size_t(a)])) return false;
  return true;
}

inline Result walk(const Geo& g, const float* point, const float* origin, const Options& o) {
  Result r;
  i64 q0[3], q1[3];
  const std::uint32_t fa = quantize(g, origin, q0), fb = quantize(g, point, q1);
  if (fa == nonfinite || fb == nonfinite) return {nonfinite, {}};
  if (fa || fb) return {far, {}};
  i128 len2 = 0;
  for (int a = 0; a < 3; ++a) len2 += i128(q1[a] - q0[a]) * (q1[a] - q0[a]);
  if (len2 == 0) return {zero, {}};
  const i64 rmin = fixed_range(g, o.min_range);
  if (len2 < i128(rmin) * rmin) return {shorter, {}};
  i64 rmax = o.max_range > 0 ? std::max<i64>(1, fixed_range(g, o.max_range)) : 0;
  if (rmax > 0 && len2 > i128(rmax) * rmax) {
    const i64 len = isqrt(len2);
    for (int a = 0; a < 3; ++a) {
      const i128 m = i128(q1[a] - q0[a]) * rmax;  // toward zero
      q1[a] = q0[a] + i64(m / len);
    }
    r.flags |= cut;
  }
  // ROI entry: t_in = tn / td, the latest slab entry over the axes (0 when the
  // start is inside); a start outside a slab and not moving into it, or an
  // entry after the end, misses the ROI.
  i64 tn = 0, td = 1;
  for (int a = 0; a < 3; ++a) {
    const i64 d = q1[a] - q0[a], lim = i64(g.dims[std::size_t(a)]) * kOne;
    i64 n = -1, den = d < 0 ? -d : d;
    if (q0[a] < 0) {
      if (d <= 0) return {r.flags | missed, {}};
      n = -q0[a];
    } else if (q0[a] >= lim) {
      if (d >= 0) return {r.flags | missed, {}};
      n = q0[a] - lim;
    }
    if (n >= 0 && i128(n) * td > i128(tn) * den) {
      tn = n;
      td = den;
    }
  }
  if (tn > td) return {r.flags | missed, {}};
  // The walk starts in the voxel that contains the entry point (a point on a
  // boundary belongs to the voxel above), then takes every later boundary
  // crossing in order: t = num / den per crossing, sorted exactly, ties z, y, x.
  struct Ev {
    i64 num, den;
    int axis;
  };
  std::vector<Ev> ev;
  std::array<int, 3> v{}, end{};
  for (int a = 0; a < 3; ++a) {
    const i64 d = q1[a] - q0[a];
    const i128 at = i128(q0[a]) * td + i128(tn) * d;  // entry coordinate * td
    i128 f = at / (i128(td) * kOne);
    if (f * td * kOne > at) --f;  // floor
    v[std::size_t(a)] = int(f);
    end[std::size_t(a)] = int(floordiv(q1[a], kOne));
    if (d > 0)
      for (i64 b = v[std::size_t(a)] + 1; b <= end[std::size_t(a)]; ++b) ev.push_back({b * kOne - q0[a], d, a});
    else if (d < 0)
      for (i64 b = v[std::size_t(a)]; b > end[std::size_t(a)]; --b) ev.push_back({q0[a] - b * kOne, -d, a});
  }
  std::sort(ev.begin(), ev.end(), [](const Ev& x, const Ev& y) {
    const i128 l = i128(x.num) * y.den, rr = i128(y.num) * x.den;
    if (l != rr) return l < rr;
    return x.axis > y.axis;  // z, then y, then x
  });
  std::vector<std::array<int, 3>> path{v};
  for (const Ev& e : ev) {
    v[std::size_t(e.axis)] += q1[e.axis] > q0[e.axis] ? 1 : -1;
    path.push_back(v);
  }
  const bool end_counts = !(r.flags & cut) && !o.ignore_endpoint;
  bool any = false;
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (!inside(g, path[k])) continue;
    any = true;
    if (k + 1 < path.size()) {
      r.visits.push_back(path[k]);
    } else if (end_counts) {
      r.visits.push_back(path[k]);
      r.flags |= hit;
    }
  }
  if (!any) r.flags |= missed;
  return r;
}

constexpr std::size_t kStats = 11;

struct Counts {
  std::vector<std::uint32_t> hits, passes;
  std::array<std::uint32_t, kStats> stats{};
};

inline void count_flags(std::array<std::uint32_t, kStats>& s, std::uint32_t f) {
  ++s[0];
  for (int k = 0; k < 6; ++k)
    if (f & (1u << k)) ++s[std::size_t(k) + 1];
}

// ray_count: origins has 3 (one origin) or 3n floats.
inline Counts count(const Geo& g, const std::vector<float>& pts, const std::vector<float>& org, const Options& o) {
  Counts c;
  c.hits.assign(g.storage_size(), 0);
  c.passes.assign(g.storage_size(), 0);
  const std::size_t n = pts.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const Result r = walk(g, &pts[3 * i], &org[org.size() == 3 ? 0 : 3 * i], o);
    count_flags(c.stats, r.flags);
    for (std::size_t k = 0; k < r.visits.size(); ++k) {
      const auto& v = r.visits[k];
      const bool h = (r.flags & hit) && k + 1 == r.visits.size();
      (h ? c.hits : c.passes)[g.index(std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[2]))] += 1;
      ++c.stats[h ? 8 : 7];
    }
  }
  return c;
}

// One scan under OctoMap's rule: voxels any ray ended in are occupied, other
// voxels any ray passed are free; each gets one add-then-clamp update.
inline void scan_logodds(const Geo& g, const std::vector<float>& pts, const std::vector<float>& org, const Options& o,
                         std::vector<float>& L, float l_occ, float l_free, float l_min, float l_max) {
  std::vector<int> state(g.storage_size(), 0);  // 0 untouched, 1 free, 2 occupied
  const std::size_t n = pts.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const Result r = walk(g, &pts[3 * i], &org[org.size() == 3 ? 0 : 3 * i], o);
    for (std::size_t k = 0; k < r.visits.size(); ++k) {
      const auto& v = r.visits[k];
      const bool h = (r.flags & hit) && k + 1 == r.visits.size();
      int& s = state[g.index(std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[2]))];
      s = std::max(s, h ? 2 : 1);
    }
  }
  for (std::size_t c = 0; c < L.size(); ++c) {
    if (!state[c]) continue;
    float v = L[c] + (state[c] == 2 ? l_occ : l_free);
    if (v < l_min) v = l_min;
    if (v > l_max) v = l_max;
    L[c] = v;
  }
}

}  // namespace umwelt::naive::ray
