// CPU implementation of the pool3d family. pool3d clips each window to the
// input with the same helpers as the device kernels (umwelt_abi.h) and folds
// its taps in the same order (kd, kh, kw), a whole output row at a time. global_avgpool reproduces the
// devices' lane-and-tree order exactly, so its sums match them bit for bit.
#include <algorithm>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_pool3d.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

struct Axis {
  int start;        // first tap, possibly in the leading padding
  std::uint32_t k0, k1, dil;
};

Axis axis(std::uint32_t o, std::uint32_t geo, std::uint32_t taps, std::uint32_t in) {
  Axis a;
  a.start = int(o * abi::umw_geo_stride(geo)) - int(abi::umw_geo_pad(geo));
  a.dil = abi::umw_geo_dilation(geo);
  a.k0 = abi::umw_tap_first(a.start, a.dil, 0);
  a.k1 = abi::umw_tap_end(a.start, taps, a.dil, int(in));
  return a;
}

std::uint32_t padded_taps(const Axis& a, std::uint32_t geo, std::uint32_t taps, std::uint32_t in, std::uint32_t end) {
  return abi::umw_tap_count(a.start, taps, a.dil, -int(abi::umw_geo_pad(geo)), int(in + end));
}

std::uint32_t span(const Axis& a) { return a.k1 > a.k0 ? a.k1 - a.k0 : 0u; }

// Outputs ow in [lo, hi) with 0 <= ow * s + first < limit.
void tap_outputs(int first, int s, int limit, int count, int& lo, int& hi) {
  lo = first >= 0 ? 0 : (-first + s - 1) / s;
  hi = limit - 1 - first < 0 ? 0 : std::min(count, (limit - 1 - first) / s + 1);
  lo = std::min(lo, hi);
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void max_row(float* __restrict acc, const float* __restrict line, int lo, int hi, int s, int first) {
  // umw_max_nan written as selects, not `||`: on random data a branch here
  // mispredicts half the time.
  for (int ow = lo; ow < hi; ++ow) {
    const float a = acc[ow], b = line[ow * s + first];
    const float m = a > b ? a : b;  // b when either is NaN
    acc[ow] = a != a ? a : m;       // a NaN accumulator stays
  }
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void add_row(float* __restrict acc, const float* __restrict line, int lo, int hi, int s, int first) {
  for (int ow = lo; ow < hi; ++ow) acc[ow] += line[ow * s + first];
}
}  // namespace

void pool3d(const CpuCall& c) {
  const auto& p = params<abi::Pool3dParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  const std::uint64_t plane = std::uint64_t(p.in_d) * p.in_h * p.in_w;
  const bool is_max = p.op == UMW_POOL_MAX;
  const int sw = int(abi::umw_geo_stride(p.geo_w)), pw = int(abi::umw_geo_pad(p.geo_w));
  const int dw = int(abi::umw_geo_dilation(p.geo_w));
  // Rows of out_w outputs: the d and h windows are fixed along a row, so each
  // (kd, kh, kw) tap updates the whole row at once (the loop vectorises), and
  // every output still folds its taps in the devices' order kd, kh, kw.
  const std::uint32_t ow_n = p.out_w;
  const std::uint32_t first_row = c.begin / ow_n, last_row = (c.end + ow_n - 1) / ow_n;
  const std::uint32_t taps = p.k_d * p.k_h * p.k_w;
  const std::uint32_t grain = std::max<std::uint32_t>(1, kGrainElements / std::max<std::uint32_t>(1, ow_n * taps));
  parallel_range(first_row, last_row, grain, [&](std::uint32_t r0, std::uint32_t r1) {
    std::vector<float> acc(ow_n);
    for (std::uint32_t row = r0; row < r1; ++row) {
      std::uint32_t r = row;
      const std::uint32_t oh = r % p.out_h; r /= p.out_h;
      const std::uint32_t od = r % p.out_d;
      const std::uint32_t nc = r / p.out_d;
      const Axis ad = axis(od, p.geo_d, p.k_d, p.in_d), ah = axis(oh, p.geo_h, p.k_h, p.in_h);
      const float* x = in + nc * plane;
      std::fill(acc.begin(), acc.end(), is_max ? -INFINITY : 0.f);
      for (std::uint32_t kd = ad.k0; kd < ad.k1; ++kd) {
        const std::uint32_t id = std::uint32_t(ad.start + int(kd * ad.dil));
        for (std::uint32_t kh = ah.k0; kh < ah.k1; ++kh) {
          const float* line = x + (std::uint64_t(id) * p.in_h + std::uint32_t(ah.start + int(kh * ah.dil))) * p.in_w;
          for (std::uint32_t kw = 0; kw < p.k_w; ++kw) {
            int lo, hi;  // outputs whose tap kw lies inside the row
            tap_outputs(int(kw) * dw - pw, sw, int(p.in_w), int(ow_n), lo, hi);
            if (is_max) max_row(acc.data(), line, lo, hi, sw, int(kw) * dw - pw);
            else add_row(acc.data(), line, lo, hi, sw, int(kw) * dw - pw);
          }
        }
      }
      const std::uint32_t o0 = row * ow_n;
      const std::uint32_t b = std::max(c.begin, o0), e = std::min(c.end, o0 + ow_n);
      for (std::uint32_t o = b; o < e; ++o) {
        float v = acc[o - o0];
        if (!is_max) {
          const Axis aw = axis(o - o0, p.geo_w, p.k_w, p.in_w);
          const std::uint32_t count = p.op == UMW_POOL_AVG_INCLUDE_PAD
                                          ? padded_taps(ad, p.geo_d, p.k_d, p.in_d, p.end_d) *
                                                padded_taps(ah, p.geo_h, p.k_h, p.in_h, p.end_h) *
                                                padded_taps(aw, p.geo_w, p.k_w, p.in_w, p.end_w)
                                          : span(ad) * span(ah) * span(aw);
          v = count > 0 ? v / float(count) : 0.f;
        }
        out[o] = v;
      }
    }
  });
}

void global_avgpool(const CpuCall& c) {
  const auto& p = params<abi::GlobalPoolParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  const std::uint32_t wg = c.work_group_size;
  const std::uint32_t g0 = c.begin / wg, g1 = (c.end + wg - 1) / wg;
  const std::uint32_t grain = std::max<std::uint32_t>(1, kGrainElements / std::max(p.spatial, wg));
  parallel_range(g0, g1, grain, [&](std::uint32_t b, std::uint32_t e) {
    std::vector<float> lanes(wg);
    for (std::uint32_t g = b; g < e; ++g) {
      const float* x = in + std::uint64_t(g) * p.spatial;
      // Lane l of the device's work-group sums elements l, l + WG, ... in order.
      std::fill(lanes.begin(), lanes.end(), 0.f);
      for (std::uint32_t first = 0; first < p.spatial; first += wg) {
        const std::uint32_t m = std::min(wg, p.spatial - first);
        for (std::uint32_t l = 0; l < m; ++l) lanes[l] += x[first + l];
      }
      for (std::uint32_t s = wg / 2; s > 0; s >>= 1)
        for (std::uint32_t l = 0; l < s; ++l) lanes[l] = lanes[l] + lanes[l + s];
      out[g] = lanes[0] / float(p.spatial);
    }
  });
}

}  // namespace umwelt::detail::cpu
