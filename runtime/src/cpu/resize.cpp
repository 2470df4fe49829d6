// CPU implementation of the resize family: the device kernel's arithmetic
// (umwelt_resize.h) with the per-axis coordinates computed once per call
// instead of once per output; each output folds its taps in the same order
// (w, then h, then d), so the contract and its bound are the devices'.
#include <vector>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_resize.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

// The taps of one output index along one axis: 1 or 2 source indices and weights.
struct Taps {
  std::uint32_t n = 1, i[2] = {0, 0};
  float w[2] = {1.f, 0.f};
};

std::vector<Taps> axis_taps(std::uint32_t out_len, std::uint32_t in_len, float scale, float span, std::uint32_t mode) {
  const std::uint32_t interp = mode & 15u, coord = (mode >> 4) & 15u, rounding = (mode >> 8) & 15u;
  std::vector<Taps> taps(out_len);
  for (std::uint32_t o = 0; o < out_len; ++o) {
    const float c = abi::umw_resize_coord(o, in_len, scale, span, coord);
    Taps& t = taps[o];
    if (interp == UMW_RESIZE_NEAREST) {
      t.i[0] = abi::umw_resize_nearest(c, in_len, rounding);
      continue;
    }
    const float f = std::floor(c), r = c - f;
    t.i[0] = std::uint32_t(abi::umw_resize_clamp(int(f), in_len));
    if (r > 0.f) {
      t.n = 2;
      t.i[1] = std::uint32_t(abi::umw_resize_clamp(int(f) + 1, in_len));
      t.w[0] = 1.f - r;
      t.w[1] = r;
    }
  }
  return taps;
}
}  // namespace

void resize(const CpuCall& c) {
  const auto& p = params<abi::ResizeParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  const std::vector<Taps> td = axis_taps(p.out_d, p.in_d, p.scale_d, p.span_d, p.mode);
  const std::vector<Taps> th = axis_taps(p.out_h, p.in_h, p.scale_h, p.span_h, p.mode);
  const std::vector<Taps> tw = axis_taps(p.out_w, p.in_w, p.scale_w, p.span_w, p.mode);
  const std::uint64_t plane = std::uint64_t(p.in_d) * p.in_h * p.in_w;
  parallel_range(c.begin, c.end, kGrainElements / 8, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t o = b; o < e; ++o) {
      std::uint32_t r = o;
      const std::uint32_t ow = r % p.out_w; r /= p.out_w;
      const std::uint32_t oh = r % p.out_h; r /= p.out_h;
      const std::uint32_t od = r % p.out_d;
      const float* x = in + std::uint64_t(r / p.out_d) * plane;
      const Taps &a = td[od], &bh = th[oh], &cw = tw[ow];
      if ((p.mode & 15u) == UMW_RESIZE_NEAREST) {  // a copy, as on the devices (-0 stays -0)
        out[o] = x[(std::uint64_t(a.i[0]) * p.in_h + bh.i[0]) * p.in_w + cw.i[0]];
        continue;
      }
      float acc = 0.f;
      for (std::uint32_t i = 0; i < a.n; ++i) {
        float acc_h = 0.f;
        for (std::uint32_t j = 0; j < bh.n; ++j) {
          const float* row = x + (std::uint64_t(a.i[i]) * p.in_h + bh.i[j]) * p.in_w;
          float acc_w = 0.f;
          for (std::uint32_t k = 0; k < cw.n; ++k) acc_w += cw.w[k] * row[cw.i[k]];
          acc_h += bh.w[j] * acc_w;
        }
        acc += a.w[i] * acc_h;
      }
      out[o] = acc;
    }
  });
}

}  // namespace umwelt::detail::cpu
