// CPU implementation of conv_transpose: the devices' gather, a whole output row
// at a time. Along w the outputs of one row split into `stride` residue
// classes; the outputs ow = r + stride*j of class r take the same taps kw, and
// tap kw reads input iw = j + q (q fixed per class and tap), so each (channel,
// kd, kh, kw) term is one dense multiply-add over a contiguous run of inputs
// into a contiguous run of accumulators. Every output still sums its terms in
// the devices' order c, kd, kh, kw.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_conv_transpose.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// The input index each valid tap of output o reads along d or h (taps in order).
struct Taps {
  std::uint32_t count = 0;
  std::uint32_t k[256], at[256];
};

void axis_taps(std::uint32_t o, std::uint32_t geo, std::uint32_t n, std::uint32_t in, Taps& t) {
  const std::uint32_t s = abi::umw_geo_stride(geo), dil = abi::umw_geo_dilation(geo);
  const std::uint32_t pos = o + abi::umw_geo_pad(geo);
  t.count = 0;
  for (std::uint32_t k = abi::umw_ct_first(pos, s, dil, n); k < n; k += abi::umw_ct_step(s, dil)) {
    const std::int64_t q = std::int64_t(pos) - std::int64_t(k) * dil;
    if (q < 0) break;
    if (std::uint64_t(q) / s >= in) continue;
    t.k[t.count] = k;
    t.at[t.count++] = std::uint32_t(q) / s;
  }
}

// One tap kw of a residue class: accumulators [lo, hi) read inputs j + q.
struct ClassTap {
  std::uint32_t kw;
  int q, lo, hi;
};

__attribute__((target_clones("avx512f", "avx2", "default")))
void axpy(float* __restrict acc, const float* __restrict in, float wv, int lo, int hi, int q) {
  for (int j = lo; j < hi; ++j) acc[j] += in[j + q] * wv;
}
}  // namespace

void conv_transpose(const CpuCall& c) {
  const auto& p = params<abi::ConvTransposeParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  const float* w = buffer<const float>(c, 1) + p.w_off;
  const float* bias = buffer<const float>(c, 2) + p.b_off;
  float* out = buffer<float>(c, 3) + p.out_off;
  const std::uint32_t kg = p.out_channels / p.groups, cg = p.channels / p.groups;
  const std::uint64_t in_plane = std::uint64_t(p.in_d) * p.in_h * p.in_w;
  const std::uint64_t kvol = std::uint64_t(p.k_d) * p.k_h * p.k_w;
  const std::uint32_t ow_n = p.out_w;
  const int sw = int(abi::umw_geo_stride(p.geo_w)), pw = int(abi::umw_geo_pad(p.geo_w));
  const int dw = int(abi::umw_geo_dilation(p.geo_w));

  // The residue classes of a row (the same for every row): class r holds the
  // outputs r, r + sw, ... at accumulators first[r] + j, and its taps in kw order.
  const int classes = std::min(sw, int(ow_n));
  std::vector<int> first(classes + 1, 0);
  std::vector<std::vector<ClassTap>> taps(classes);
  for (int r = 0; r < classes; ++r) {
    const int count = (int(ow_n) - r + sw - 1) / sw;
    first[r + 1] = first[r] + count;
    for (int kw = 0; kw < int(p.k_w); ++kw) {
      const int t = r + pw - kw * dw;  // = (iw - j) * sw when the tap is taken
      if (((t % sw) + sw) % sw != 0) continue;
      const int q = t >= 0 ? t / sw : -((-t) / sw);
      const int lo = std::max(0, -q), hi = std::min(count, int(p.in_w) - q);
      if (lo < hi) taps[r].push_back({std::uint32_t(kw), q, lo, hi});
    }
  }

  const std::uint32_t first_row = c.begin / ow_n, last_row = (c.end + ow_n - 1) / ow_n;
  // Work per row: ow_n outputs times about cg * kvol / (sd * sh * sw) terms each.
  const std::uint64_t strides = std::uint64_t(abi::umw_geo_stride(p.geo_d)) * abi::umw_geo_stride(p.geo_h) * sw;
  const std::uint64_t per_row = std::uint64_t(ow_n) * cg * std::max<std::uint64_t>(1, kvol / strides);
  const std::uint32_t grain = std::uint32_t(std::max<std::uint64_t>(1, kGrainElements / per_row));
  parallel_range(first_row, last_row, grain, [&](std::uint32_t r0, std::uint32_t r1) {
    std::vector<float> acc(ow_n);
    Taps td, th;
    for (std::uint32_t row = r0; row < r1; ++row) {
      std::uint32_t r = row;
      const std::uint32_t oh = r % p.out_h; r /= p.out_h;
      const std::uint32_t od = r % p.out_d; r /= p.out_d;
      const std::uint32_t k = r % p.out_channels;
      const std::uint32_t n = r / p.out_channels;
      const std::uint32_t g = k / kg, kl = k - g * kg;
      axis_taps(od, p.geo_d, p.k_d, p.in_d, td);
      axis_taps(oh, p.geo_h, p.k_h, p.in_h, th);
      std::fill(acc.begin(), acc.end(), 0.f);
      for (std::uint32_t ch = 0; ch < cg; ++ch) {
        const float* in_c = in + (std::uint64_t(n) * p.channels + g * cg + ch) * in_plane;
        const float* w_c = w + (std::uint64_t(g * cg + ch) * kg + kl) * kvol;
        for (std::uint32_t a = 0; a < td.count; ++a)
          for (std::uint32_t b = 0; b < th.count; ++b) {
            const float* in_row = in_c + (std::uint64_t(td.at[a]) * p.in_h + th.at[b]) * p.in_w;
            const float* w_row = w_c + (std::uint64_t(td.k[a]) * p.k_h + th.k[b]) * p.k_w;
            for (int cl = 0; cl < classes; ++cl)
              for (const ClassTap& t : taps[cl]) axpy(acc.data() + first[cl], in_row, w_row[t.kw], t.lo, t.hi, t.q);
          }
      }
      // Back to output order, class by class (no division per element); a
      // dispatch may start or end inside the row.
      // (Locals, not the params: stores to `out` would make the compiler reload them.)
      const std::uint32_t o0 = row * ow_n;
      const std::uint32_t lo = std::max(c.begin, o0) - o0, hi = std::min(c.end, o0 + ow_n) - o0;
      const bool has_bias = p.flags & 1u;
      const float add = has_bias ? bias[k] : 0.f, slope = p.slope;
      const std::uint32_t act = (p.flags >> 8) & 255u, step = std::uint32_t(sw);
      float* const y = out + o0;
      for (int cl = 0; cl < classes; ++cl) {
        const float* a = acc.data() + first[cl];
        const std::uint32_t j0 = lo > std::uint32_t(cl) ? (lo - std::uint32_t(cl) + step - 1) / step : 0;
        for (std::uint32_t j = j0, ow = std::uint32_t(cl) + j0 * step; ow < hi; ++j, ow += step)
          y[ow] = abi::umw_activate(act, has_bias ? a[j] + add : a[j], slope);
      }
    }
  });
}

}  // namespace umwelt::detail::cpu
