// CPU implementation of conv3d_direct. Each output element sums its terms in
// the devices' order (c, kd, kh, kw); a whole output row (all ow) advances
// together, so the innermost loop runs over contiguous outputs and vectorises
// for unit stride. This is the correct baseline, not the fast path.
#include <algorithm>
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// Smallest ow >= 0 with ow * s + offset >= 0, and one past the largest with
// ow * s + offset < limit (offset may be negative).
void valid_range(int offset, int s, int limit, int count, int& lo, int& hi) {
  lo = offset >= 0 ? 0 : (-offset + s - 1) / s;
  hi = limit - 1 - offset < 0 ? 0 : std::min(count, (limit - 1 - offset) / s + 1);
  lo = std::min(lo, hi);
}

__attribute__((target_clones("avx512f", "avx2", "default")))
void accumulate_row(float* __restrict acc, const float* __restrict in, float wv, int lo, int hi, int stride, int first) {
  for (int ow = lo; ow < hi; ++ow) acc[ow] += in[ow * stride + first] * wv;
}
}  // namespace

void conv3d_direct(const CpuCall& c) {
  const auto& p = params<abi::Conv3dParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  const float* w = buffer<const float>(c, 1) + p.w_off;
  const float* bias = buffer<const float>(c, 2) + p.b_off;
  float* out = buffer<float>(c, 3) + p.out_off;
  const int sd = int(abi::umw_geo_stride(p.geo_d)), sh = int(abi::umw_geo_stride(p.geo_h)), sw = int(abi::umw_geo_stride(p.geo_w));
  const int pd = int(abi::umw_geo_pad(p.geo_d)), ph = int(abi::umw_geo_pad(p.geo_h)), pw = int(abi::umw_geo_pad(p.geo_w));
  const int dd = int(abi::umw_geo_dilation(p.geo_d)), dh = int(abi::umw_geo_dilation(p.geo_h)), dw = int(abi::umw_geo_dilation(p.geo_w));
  const std::uint32_t ow_n = p.out_w;
  const std::uint64_t in_plane = std::uint64_t(p.in_d) * p.in_h * p.in_w;
  const std::uint64_t w_block = std::uint64_t(p.k_d) * p.k_h * p.k_w;
  // Rows of ow_n outputs; a dispatch range always covers whole rows except
  // possibly at its ends, which are handled by clipping [begin, end).
  const std::uint32_t first_row = c.begin / ow_n, last_row = (c.end + ow_n - 1) / ow_n;
  const std::uint32_t grain = std::max<std::uint32_t>(1, 256 / std::max<std::uint32_t>(1, p.channels));
  parallel_range(first_row, last_row, grain, [&](std::uint32_t r0, std::uint32_t r1) {
    std::vector<float> acc(ow_n);
    for (std::uint32_t row = r0; row < r1; ++row) {
      std::uint32_t r = row;
      const int oh = int(r % p.out_h); r /= p.out_h;
      const int od = int(r % p.out_d); r /= p.out_d;
      const std::uint32_t k = r % p.out_channels;
      const std::uint32_t n = r / p.out_channels;
      const std::uint32_t cg = p.channels / p.groups, c0 = k / (p.out_channels / p.groups) * cg;
      std::fill(acc.begin(), acc.end(), 0.f);
      for (std::uint32_t ch = 0; ch < cg; ++ch) {
        const float* in_c = in + (std::uint64_t(n) * p.channels + c0 + ch) * in_plane;
        const float* w_c = w + (std::uint64_t(k) * cg + ch) * w_block;
        for (int kd = 0; kd < int(p.k_d); ++kd) {
          const int id = od * sd - pd + kd * dd;
          if (id < 0 || id >= int(p.in_d)) continue;
          for (int kh = 0; kh < int(p.k_h); ++kh) {
            const int ih = oh * sh - ph + kh * dh;
            if (ih < 0 || ih >= int(p.in_h)) continue;
            const float* in_row = in_c + (std::uint64_t(id) * p.in_h + std::uint64_t(ih)) * p.in_w;
            const float* w_row = w_c + (std::uint64_t(kd) * p.k_h + std::uint64_t(kh)) * p.k_w;
            for (int kw = 0; kw < int(p.k_w); ++kw) {
              const int first = kw * dw - pw;  // iw = ow * sw + first
              int lo, hi;
              valid_range(first, sw, int(p.in_w), int(ow_n), lo, hi);
              accumulate_row(acc.data(), in_row, w_row[kw], lo, hi, sw, first);
            }
          }
        }
      }
      const std::uint32_t o0 = row * ow_n;
      const std::uint32_t b = std::max(c.begin, o0), e = std::min(c.end, o0 + ow_n);
      for (std::uint32_t o = b; o < e; ++o) {
        float v = acc[o - o0];
        if (p.flags & 1u) v += bias[k];
        out[o] = abi::umw_activate((p.flags >> 8) & 255u, v, p.slope);
      }
    }
  });
}

}  // namespace umwelt::detail::cpu
