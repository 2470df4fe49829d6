// CPU implementation of conv_transpose.
//
// 2-D, dilation 1 (every network's decoder layer): split by output phase. The
// outputs (oh, ow) = (rh + sh*jh, rw + sw*jw) of phase (rh, rw) take the same
// taps, kh = kh0 + th*sh and kw = kw0 + tw*sw, which read input (jh + qh - th,
// jw + qw - tw): per phase and group a regular convolution, computed as one
// GEMM (out channels x phase outputs x channels*taps) with the input gathered
// straight into the GEMM's packed panels, then written to its strided outputs.
//
// Otherwise the devices' gather, a whole output row at a time. Along w the
// outputs of one row split into `stride` residue classes; the outputs
// ow = r + stride*j of class r take the same taps kw, and tap kw reads input
// iw = j + q (q fixed per class and tap), so each (channel, kd, kh, kw) term is
// one dense multiply-add over a contiguous run of inputs into a contiguous run
// of accumulators, in the devices' order c, kd, kh, kw.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "gemm.hpp"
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

// The taps of one output phase r along an axis (stride s, padding pad, kernel
// k): kernel index k0 + t*s and input index j + q - t for t < count.
struct PhaseTaps {
  int k0 = 0, q = 0, count = 0;
};
PhaseTaps phase_taps(int r, int s, int pad, int k) {
  PhaseTaps t;
  t.k0 = (r + pad) % s;
  t.q = (r + pad - t.k0) / s;
  t.count = t.k0 < k ? (k - t.k0 + s - 1) / s : 0;
  return t;
}

// The 2-D dilation-1 case as one GEMM per phase and group (the file's comment).
bool conv_transpose_2d_phases(const CpuCall& c, const abi::ConvTransposeParams& p) {
  if (p.k_d != 1 || p.in_d != 1 || p.out_d != 1 || abi::umw_geo_stride(p.geo_d) != 1 ||
      abi::umw_geo_pad(p.geo_d) != 0 || abi::umw_geo_dilation(p.geo_h) != 1 || abi::umw_geo_dilation(p.geo_w) != 1 ||
      c.begin != 0 || c.end != p.items)
    return false;
  const float* in = buffer<const float>(c, 0) + p.in_off;
  const float* w = buffer<const float>(c, 1) + p.w_off;
  const float* bias = buffer<const float>(c, 2) + p.b_off;
  float* out = buffer<float>(c, 3) + p.out_off;
  const int sh = int(abi::umw_geo_stride(p.geo_h)), sw = int(abi::umw_geo_stride(p.geo_w));
  const int ph = int(abi::umw_geo_pad(p.geo_h)), pw = int(abi::umw_geo_pad(p.geo_w));
  const int in_h = int(p.in_h), in_w = int(p.in_w), out_h = int(p.out_h), out_w = int(p.out_w);
  const std::size_t kg = p.out_channels / p.groups, cg = p.channels / p.groups;
  const std::size_t kvol = std::size_t(p.k_h) * p.k_w, in_plane = std::size_t(in_h) * in_w;
  const std::size_t out_plane = std::size_t(out_h) * out_w;
  const std::uint32_t act = (p.flags >> 8) & 255u;
  const bool has_bias = p.flags & 1u;
  const std::uint32_t batch = std::uint32_t(p.items / (std::size_t(p.out_channels) * out_plane));
  std::vector<float> a, y;
  for (int rh = 0; rh < std::min(sh, out_h); ++rh)
    for (int rw = 0; rw < std::min(sw, out_w); ++rw) {
      const PhaseTaps th = phase_taps(rh, sh, ph, int(p.k_h)), tw = phase_taps(rw, sw, pw, int(p.k_w));
      const int nh = (out_h - rh + sh - 1) / sh, nw = (out_w - rw + sw - 1) / sw;
      const std::size_t taps = std::size_t(th.count) * tw.count, depth = cg * taps, cols = std::size_t(nh) * nw;
      y.resize(kg * cols);
      for (std::uint32_t g = 0; g < p.groups; ++g) {
        // A [kg, cg * taps]: the phase's weights, rows by output channel, in (c, th, tw) order.
        a.resize(kg * depth);
        for (std::size_t i = 0; i < kg; ++i)
          for (std::size_t ch = 0; ch < cg; ++ch)
            for (int u = 0; u < th.count; ++u)
              for (int v = 0; v < tw.count; ++v)
                a[i * depth + (ch * th.count + u) * tw.count + v] =
                    w[((g * cg + ch) * kg + i) * kvol + std::size_t(th.k0 + u * sh) * p.k_w + (tw.k0 + v * sw)];
        for (std::uint32_t n = 0; n < batch; ++n) {
          const float* in_g = in + (std::size_t(n) * p.channels + g * cg) * in_plane;
          // B (k = (c, th, tw), j = (jh, jw)) = in[c, jh + qh - th, jw + qw - tw], 0 outside.
          auto pack = [&](std::size_t k0, std::size_t kc, std::size_t j0, std::size_t count, std::size_t nr,
                          float* dst) {
            for (std::size_t k = 0; k < kc; ++k) {
              const std::size_t kk = k0 + k, ch = kk / taps, t = kk % taps;
              const int dh = th.q - int(t / tw.count), dw = tw.q - int(t % tw.count);
              const float* plane = in_g + ch * in_plane;
              int jh = int(j0 / nw), jw = int(j0 % nw);
              float* row = dst + k * nr;
              for (std::size_t j = 0; j < count;) {  // runs of one phase row: a copy between zeros
                const int run = int(std::min<std::size_t>(count - j, std::size_t(nw - jw)));
                const int ih = jh + dh, lo = std::clamp(-(jw + dw), 0, run), hi = std::clamp(in_w - (jw + dw), lo, run);
                float* r = row + j;
                if (ih < 0 || ih >= in_h) {
                  std::fill(r, r + run, 0.f);
                } else {
                  std::fill(r, r + lo, 0.f);
                  std::copy(plane + std::size_t(ih) * in_w + (jw + dw + lo),
                            plane + std::size_t(ih) * in_w + (jw + dw + hi), r + lo);
                  std::fill(r + hi, r + run, 0.f);
                }
                j += std::size_t(run);
                jw += run;
                if (jw == nw) jw = 0, ++jh;
              }
            }
          };
          const GemmEpilogue e = GemmEpilogue::row_bias(has_bias ? bias + g * kg : nullptr, act, p.slope);
          sgemm(kg, cols, depth, a.data(), std::ptrdiff_t(depth), 1, pack, y.data(), cols, e);
          // The phase's outputs, strided in the output planes.
          float* out_g = out + (std::size_t(n) * p.out_channels + g * kg) * out_plane;
          parallel_range(0, std::uint32_t(kg * nh), std::max(1, 4096 / std::max(1, nw)),
                         [&](std::uint32_t r0, std::uint32_t r1) {
                           for (std::uint32_t r = r0; r < r1; ++r) {
                             const std::size_t i = r / nh, jh = r % nh;
                             const float* src = y.data() + i * cols + jh * nw;
                             float* dst = out_g + i * out_plane + (rh + jh * sh) * out_w + rw;
                             for (int jw = 0; jw < nw; ++jw) dst[std::size_t(jw) * sw] = src[jw];
                           }
                         });
        }
      }
    }
  return true;
}
}  // namespace

void conv_transpose(const CpuCall& c) {
  const auto& p = params<abi::ConvTransposeParams>(c);
  if (conv_transpose_2d_phases(c, p)) return;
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
