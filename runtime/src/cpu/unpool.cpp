// CPU implementation of the unpool family. maxpool_indices clips each window
// with the device kernels' helpers (umwelt_abi.h) and folds its taps in their
// order (kd, kh, kw) with the same tie and NaN rule (umw_max_tap_wins), so the
// values and indices are the devices' bit for bit. unpool_claim uses a 32-bit
// atomic maximum (a compare-exchange loop), so the claims, like the devices',
// do not depend on the order in which threads run.
#include <algorithm>
#include <atomic>
#include <bit>

#include "parallel.hpp"
#include "umwelt_abi.h"
#include "umwelt_unpool.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

struct Axis {
  int start;  // first tap, possibly in the leading padding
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

std::uint32_t at(const Axis& a, std::uint32_t k) { return std::uint32_t(a.start + int(k * a.dil)); }
}  // namespace

void maxpool_indices(const CpuCall& c) {
  const auto& p = params<abi::MaxPoolIndicesParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  std::uint32_t* idx = buffer<std::uint32_t>(c, 2) + p.idx_off;
  const std::uint32_t order = p.op & UMW_INDEX_ORDER_MASK;
  const bool values = (p.op & UMW_INDEX_NO_VALUES) == 0;
  const std::uint32_t taps = std::max<std::uint32_t>(1, p.k_d * p.k_h * p.k_w);
  parallel_range(c.begin, c.end, std::max<std::uint32_t>(1, kGrainElements / taps), [&](std::uint32_t b,
                                                                                         std::uint32_t e) {
    for (std::uint32_t o = b; o < e; ++o) {
      std::uint32_t r = o;
      const std::uint32_t ow = r % p.out_w; r /= p.out_w;
      const std::uint32_t oh = r % p.out_h; r /= p.out_h;
      const std::uint32_t od = r % p.out_d;
      const std::uint32_t nc = r / p.out_d;
      const Axis ad = axis(od, p.geo_d, p.k_d, p.in_d), ah = axis(oh, p.geo_h, p.k_h, p.in_h),
                 aw = axis(ow, p.geo_w, p.k_w, p.in_w);
      const std::uint32_t plane = nc * p.in_d * p.in_h * p.in_w;
      float m = -INFINITY;
      std::uint32_t best = UMW_NO_INDEX;
      if (ad.k0 < ad.k1 && ah.k0 < ah.k1 && aw.k0 < aw.k1)
        best = abi::umw_pool_index(order, plane, at(ad, ad.k0), at(ah, ah.k0), at(aw, aw.k0), p.in_d, p.in_h, p.in_w);
      for (std::uint32_t kd = ad.k0; kd < ad.k1; ++kd) {
        const std::uint32_t id = at(ad, kd);
        for (std::uint32_t kh = ah.k0; kh < ah.k1; ++kh) {
          const std::uint32_t ih = at(ah, kh);
          const float* row = in + plane + (std::uint64_t(id) * p.in_h + ih) * p.in_w;
          for (std::uint32_t kw = aw.k0; kw < aw.k1; ++kw) {
            const std::uint32_t iw = at(aw, kw);
            if (abi::umw_max_tap_wins(row[iw], m)) {
              m = row[iw];
              best = abi::umw_pool_index(order, plane, id, ih, iw, p.in_d, p.in_h, p.in_w);
            }
          }
        }
      }
      if (values) out[o] = m;
      idx[o] = best;
    }
  });
}

void unpool_claim(const CpuCall& c) {
  const auto& p = params<abi::UnpoolParams>(c);
  const std::uint32_t* idx = buffer<const std::uint32_t>(c, 0) + p.idx_off;
  std::uint32_t* claim = buffer<std::uint32_t>(c, 1) + p.out_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t j = b; j < e; ++j) {
      const std::uint32_t at =
          abi::umw_unpool_target(idx[j], p.idx_size, p.g_d, p.g_h, p.g_w, p.out_d, p.out_h, p.out_w);
      if (at == UMW_NO_INDEX) continue;  // out of range: skipped
      std::atomic_ref<std::uint32_t> cell(claim[at]);
      std::uint32_t seen = cell.load(std::memory_order_relaxed);
      while (seen < j + 1 && !cell.compare_exchange_weak(seen, j + 1, std::memory_order_relaxed)) {
      }
    }
  });
}

void unpool_gather(const CpuCall& c) {
  const auto& p = params<abi::UnpoolParams>(c);
  const float* in = buffer<const float>(c, 0) + p.in_off;
  float* out = buffer<float>(c, 1) + p.out_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t o = b; o < e; ++o) {
      const auto claim = std::bit_cast<std::uint32_t>(out[o]);
      out[o] = claim ? in[claim - 1] : 0.f;
    }
  });
}

}  // namespace umwelt::detail::cpu
