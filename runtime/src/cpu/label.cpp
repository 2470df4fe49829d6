// CPU implementation of the label family. The per-pixel ray and the merge
// arithmetic are the shared functions of umwelt_label.h (the same code the
// OpenCL and Vulkan kernels run); the frame sums are updated with
// std::atomic_ref integer adds, so they do not depend on thread order.
// Built with -ffp-contract=off (runtime/CMakeLists.txt): the ray end points and
// the merge must round like the devices do.
#include <atomic>

#include "parallel.hpp"
#include "umwelt_label.h"

namespace umwelt::detail::cpu {
namespace {
namespace abi = umwelt::abi;

void atomic_add(int* s, int v) { std::atomic_ref<int>(*s).fetch_add(v, std::memory_order_relaxed); }

// The projection of both entries; Lp(u, v, k) is the fixed-point value of
// class k for a good pixel, Bad(u, v) says whether the pixel is bad.
template <class Bad, class Lp>
void project(const CpuCall& c, Bad&& bad, Lp&& lp) {
  const auto& p = params<abi::LabelProjectParams>(c);
  const float* maxz = buffer<const float>(c, 0);
  const float* cam = buffer<const float>(c, 2);
  int* frame = buffer<int>(c, 3) + p.frame_off;
  std::uint32_t* stats = buffer<std::uint32_t>(c, 4) + p.stats_off;
  // A ray walks up to a few hundred cells: small grains still make big tasks.
  parallel_range(c.begin, c.end, 256, [&](std::uint32_t b, std::uint32_t e) {
    std::uint32_t counts[UMW_LABEL_STATS] = {};
    for (std::uint32_t i = b; i < e; ++i) {
      const std::uint32_t u = (i % p.cols) * p.stride, v = (i / p.cols) * p.stride;
      std::uint32_t r = UMW_LABEL_BAD;
      if (!bad(u, v)) {
        std::uint32_t cell[1] = {0};
        r = abi::umw_label_ray(u, v, cam, maxz, p.maxz_off, p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.zscale, p.grid_x,
                               p.grid_y, cell);
        if (r == UMW_LABEL_HIT) {
          int* f = frame + cell[0];
          for (std::uint32_t k = 0; k < p.classes; ++k) atomic_add(f + std::size_t{k} * p.chan, lp(u, v, k));
          atomic_add(f + std::size_t{p.classes} * p.chan, 1);
        }
      }
      for (std::uint32_t k = 0; k < UMW_LABEL_STATS; ++k) counts[k] += (r >> k) & 1u;
    }
    for (std::uint32_t k = 0; k < UMW_LABEL_STATS; ++k)
      if (counts[k]) std::atomic_ref<std::uint32_t>(stats[k]).fetch_add(counts[k], std::memory_order_relaxed);
  });
}

}  // namespace

void label_project(const CpuCall& c) {
  const auto& p = params<abi::LabelProjectParams>(c);
  const float* lp = buffer<const float>(c, 1) + p.pix_off;
  project(
      c, [&](std::uint32_t u, std::uint32_t v) { return abi::umw_label_bad(lp, v * p.width + u, p.plane, p.classes); },
      [&](std::uint32_t u, std::uint32_t v, std::uint32_t k) {
        return abi::umw_label_fixed(lp[std::size_t{k} * p.plane + v * p.width + u]);
      });
}

void label_project_ids(const CpuCall& c) {
  const auto& p = params<abi::LabelProjectParams>(c);
  const std::uint32_t* ids = buffer<const std::uint32_t>(c, 1) + p.pix_off;
  project(
      c, [&](std::uint32_t u, std::uint32_t v) { return ids[v * p.width + u] >= p.classes; },
      [&](std::uint32_t u, std::uint32_t v, std::uint32_t k) {
        return k == ids[v * p.width + u] ? p.lp_hit : p.lp_miss;
      });
}

void label_blocks(const CpuCall& c) {
  const auto& p = params<abi::LabelBlocksParams>(c);
  const float* maxz = buffer<const float>(c, 0);
  float* cam = buffer<float>(c, 1);
  parallel_range(c.begin, c.end, kGrainElements / 64, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      std::uint32_t word[1] = {0};
      const float m = abi::umw_label_blocks_item(maxz, p.maxz_off, cam, p.level, i, p.grid_x, p.grid_y, word);
      cam[word[0]] = m;
    }
  });
}

void label_merge(const CpuCall& c) {
  const auto& p = params<abi::LabelMergeParams>(c);
  int* frame = buffer<int>(c, 0) + p.frame_off;
  float* sums = buffer<float>(c, 1) + p.sums_off;
  std::uint32_t* counts = buffer<std::uint32_t>(c, 2) + p.counts_off;
  std::uint32_t* labels = buffer<std::uint32_t>(c, 3) + p.labels_off;
  const std::size_t chan = p.chan;
  parallel_range(c.begin, c.end, kGrainElements / 8, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      const int n = frame[i + p.classes * chan];
      std::uint32_t count = counts[i];
      if (n != 0) {
        for (std::uint32_t k = 0; k < p.classes; ++k) {
          sums[i + k * chan] = abi::umw_label_accumulate(sums[i + k * chan], frame[i + k * chan]);
          frame[i + k * chan] = 0;
        }
        frame[i + p.classes * chan] = 0;
        count += static_cast<std::uint32_t>(n);
        counts[i] = count;
      }
      std::uint32_t best = UMW_LABEL_UNKNOWN;
      if (count > 0) {
        best = 0;
        float top = sums[i];
        for (std::uint32_t k = 1; k < p.classes; ++k)  // ties: the lowest class
          if (sums[i + k * chan] > top) {
            top = sums[i + k * chan];
            best = k;
          }
      }
      labels[i] = best;
    }
  });
}

}  // namespace umwelt::detail::cpu
