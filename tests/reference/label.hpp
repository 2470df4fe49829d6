#pragma once
// Naive reference of the label family (docs/LABELS.md), the oracle of
// tests/conformance/label_projection_test.cpp. No runtime headers and no
// incremental walk: per pixel it lists every cell-boundary crossing of the ray
// as an exact rational t (__int128, the helpers of the elevation reference),
// sorts them (ties: y before x) and tests the visited cells in order.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "reference/elevation.hpp"

namespace umwelt::naive {

struct LabelCamera {
  float fx = 1, fy = 1, cx = 0, cy = 0;
  std::array<float, 12> m{};  // row-major [R | t]
};

// Frame sums in the device layout: K + 1 channels of storage() cells; stats as in label_projection.hpp.
struct LabelFrame {
  std::size_t classes = 0, cells = 0;
  std::vector<std::int32_t> sums;
  std::uint32_t stats[4] = {0, 0, 0, 0};
  LabelFrame(std::size_t k, std::size_t n) : classes(k), cells(n), sums((k + 1) * n, 0) {}
};

// round(clamp(x, -16, 0) * 256), ties up, in double (exact for any float x).
inline std::int32_t label_fixed(double x) {
  const double c = x < -16.0 ? -16.0 : (x > 0.0 ? 0.0 : x);
  return static_cast<std::int32_t>(std::floor(c * 256.0 + 0.5));
}

// The cell pixel (u, v)'s ray meets: its storage index, or -1 (none; `touched`
// says whether the ray visited any ROI cell).
inline std::int64_t label_ray(const ElevGrid& g, const std::vector<float>& max_z, const LabelCamera& cam,
                              float max_depth, std::uint32_t u, std::uint32_t v, bool& touched) {
  using namespace elev_detail;
  touched = false;
  // The end point, every operation rounded to float on its own.
  const float ifx = 1.f / cam.fx, ify = 1.f / cam.fy;
  const float ux = static_cast<float>(u) + 0.5f, vy = static_cast<float>(v) + 0.5f;
  const float ax = ux - cam.cx, ay = vy - cam.cy;
  const float dx = ax * ifx, dy = ay * ify;
  float o[3], p[3];
  for (int a = 0; a < 3; ++a) {
    const float m0 = cam.m[std::size_t(4 * a)] * dx;
    const float m1 = cam.m[std::size_t(4 * a + 1)] * dy;
    const float s = m0 + m1;
    const float rd = s + cam.m[std::size_t(4 * a + 2)];
    const float len = max_depth * rd;
    o[a] = cam.m[std::size_t(4 * a + 3)];
    p[a] = o[a] + len;
  }
  const float inv = 1.f / g.res;
  std::int64_t q0[3], q1[3];
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(o[a]) || !std::isfinite(p[a]) || !fixed(o[a], g.roi[a], inv, q0[a]) ||
        !fixed(p[a], g.roi[a], inv, q1[a]))
      return -1;
  if (q0[0] == q1[0] && q0[1] == q1[1] && q0[2] == q1[2]) return -1;
  const i128 dz = q1[2] - q0[2];
  auto z_at = [&](const Rat& t) { return static_cast<std::int32_t>(q0[2] + floor_div(t.n * dz, t.d)); };
  // Entry into the ROI: the latest slab entry over x and y.
  Rat tin{0, 1};
  for (int a = 0; a < 2; ++a) {
    const i128 lim = i128(g.dims[a]) * kOne, d = q1[a] - q0[a];
    Rat t{-1, 1};
    if (q0[a] < 0) {
      if (d <= 0) return -1;
      t = {-i128(q0[a]), d};
    } else if (q0[a] >= lim) {
      if (d >= 0) return -1;
      t = {q0[a] - lim, -d};
    }
    if (t.n >= 0 && lt(tin, t)) tin = t;
  }
  if (lt(Rat{1, 1}, tin)) return -1;
  std::int64_t c[2], end[2];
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
  // Cell c from `entry` to `exit`: does the ray meet the surface there?
  auto meets = [&](std::int32_t zb) -> std::int64_t {
    if (c[0] < 0 || c[1] < 0 || c[0] >= std::int64_t(g.dims[0]) || c[1] >= std::int64_t(g.dims[1])) return -1;
    touched = true;
    const std::size_t i = g.index(c[0], c[1]);
    const std::int32_t lowest = std::min(z_at(entry), zb);
    const float h = max_z[i];
    if (h > -std::numeric_limits<float>::infinity() && elev_height(g, lowest) <= h) return std::int64_t(i);
    return -1;
  };
  for (const Crossing& x : xs) {
    const std::int64_t hit = meets(z_at(x.t));
    if (hit >= 0) return hit;
    c[x.axis] += q1[x.axis] > q0[x.axis] ? 1 : -1;
    entry = x.t;
  }
  return meets(static_cast<std::int32_t>(q1[2]));
}

// One projection call. value(u, v, k): the pixel's fixed-point value of class
// k; bad(u, v): the pixel is skipped. W x H pixels, every stride-th.
template <class Bad, class Value>
void label_project(const ElevGrid& g, const std::vector<float>& max_z, const LabelCamera& cam, float max_depth,
                   std::uint32_t w, std::uint32_t h, std::uint32_t stride, Bad&& bad, Value&& value, LabelFrame& f) {
  for (std::uint32_t v = 0; v < h; v += stride)
    for (std::uint32_t u = 0; u < w; u += stride) {
      if (bad(u, v)) {
        ++f.stats[2];
        continue;
      }
      bool touched = false;
      const std::int64_t cell = label_ray(g, max_z, cam, max_depth, u, v, touched);
      if (cell < 0) {
        ++f.stats[1];
        if (!touched) ++f.stats[3];
        continue;
      }
      ++f.stats[0];
      for (std::size_t k = 0; k < f.classes; ++k) f.sums[k * f.cells + std::size_t(cell)] += value(u, v, k);
      f.sums[f.classes * f.cells + std::size_t(cell)] += 1;
    }
}

// logp [K, H, W]: bad when any value is NaN or infinite.
inline void label_project_logp(const ElevGrid& g, const std::vector<float>& max_z, const LabelCamera& cam,
                               float max_depth, const std::vector<float>& logp, std::uint32_t w, std::uint32_t h,
                               std::uint32_t stride, LabelFrame& f) {
  const std::size_t plane = std::size_t(w) * h;
  auto at = [&](std::uint32_t u, std::uint32_t v, std::size_t k) { return logp[k * plane + std::size_t(v) * w + u]; };
  label_project(
      g, max_z, cam, max_depth, w, h, stride,
      [&](std::uint32_t u, std::uint32_t v) {
        for (std::size_t k = 0; k < f.classes; ++k)
          if (!std::isfinite(at(u, v, k))) return true;
        return false;
      },
      [&](std::uint32_t u, std::uint32_t v, std::size_t k) { return label_fixed(at(u, v, k)); }, f);
}

// ids [H, W]: `confidence` on the label, the rest spread evenly; bad when id >= K.
inline void label_project_ids(const ElevGrid& g, const std::vector<float>& max_z, const LabelCamera& cam,
                              float max_depth, const std::vector<std::uint32_t>& ids, float confidence,
                              std::uint32_t w, std::uint32_t h, std::uint32_t stride, LabelFrame& f) {
  const std::int32_t hit = label_fixed(std::log(double(confidence)));
  const std::int32_t miss = label_fixed(std::log((1.0 - double(confidence)) / double(f.classes - 1)));
  label_project(
      g, max_z, cam, max_depth, w, h, stride,
      [&](std::uint32_t u, std::uint32_t v) { return ids[std::size_t(v) * w + u] >= f.classes; },
      [&](std::uint32_t u, std::uint32_t v, std::size_t k) { return ids[std::size_t(v) * w + u] == k ? hit : miss; },
      f);
}

// The merge: per cell with pixels, sums[k] += float(frame[k]) / 256, counts +=
// pixels, the frame cleared; labels = the first largest sum where counts > 0.
inline void label_merge(LabelFrame& f, std::vector<float>& sums, std::vector<std::uint32_t>& counts,
                        std::vector<std::uint32_t>& labels) {
  const std::size_t n = f.cells, k = f.classes;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t pixels = f.sums[k * n + i];
    if (pixels != 0) {
      for (std::size_t c = 0; c < k; ++c) {
        const float add = static_cast<float>(f.sums[c * n + i]) / 256.f;
        sums[c * n + i] = sums[c * n + i] + add;
      }
      counts[i] += static_cast<std::uint32_t>(pixels);
    }
    for (std::size_t c = 0; c <= k; ++c) f.sums[c * n + i] = 0;
    labels[i] = 0xFFFFFFFFu;
    if (counts[i] > 0) {
      std::size_t best = 0;
      for (std::size_t c = 1; c < k; ++c)
        if (sums[c * n + i] > sums[best * n + i]) best = c;
      labels[i] = static_cast<std::uint32_t>(best);
    }
  }
}

}  // namespace umwelt::naive
