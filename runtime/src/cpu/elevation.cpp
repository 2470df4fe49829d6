// CPU implementation of the elevation family. The per-ray walk and the
// per-cell merge are the shared functions of umwelt_elevation.h (the same
// code the OpenCL and Vulkan kernels run); the scan aggregates are updated with
// atomic integer min / max (compare-exchange loops: std::atomic_ref has no
// fetch_min before C++26), so their values do not depend on thread order.
// Built with -ffp-contract=off (runtime/CMakeLists.txt): the height conversion
// must round like the devices do.
#include <atomic>

#include "parallel.hpp"

namespace umwelt::detail::cpu {
namespace {

void atomic_min(int* s, int v) {
  std::atomic_ref<int> a(*s);
  int cur = a.load(std::memory_order_relaxed);
  while (v < cur && !a.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
  }
}

void atomic_max(int* s, int v) {
  std::atomic_ref<int> a(*s);
  int cur = a.load(std::memory_order_relaxed);
  while (v > cur && !a.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
  }
}

}  // namespace
}  // namespace umwelt::detail::cpu

#define UMW_ELEV_SCAN int*
#define UMW_ELEV_ATOMIC_MIN(s, i, v) ::umwelt::detail::cpu::atomic_min((s) + (i), (v))
#define UMW_ELEV_ATOMIC_MAX(s, i, v) ::umwelt::detail::cpu::atomic_max((s) + (i), (v))
#include "umwelt_elevation.h"

namespace umwelt::detail::cpu {

void elevation_rays(const CpuCall& c) {
  namespace abi = umwelt::abi;
  const auto& p = params<abi::ElevationRaysParams>(c);
  const float* pts = buffer<const float>(c, 0) + p.pts_off;
  const float* org = buffer<const float>(c, 1) + p.org_off;
  int* scan = buffer<int>(c, 2);
  std::uint32_t* stats = buffer<std::uint32_t>(c, 3) + p.stats_off;
  // A ray visits up to a few hundred cells: small grains still make big tasks.
  parallel_range(c.begin, c.end, 256, [&](std::uint32_t b, std::uint32_t e) {
    std::uint32_t counts[UMW_ELEV_STATS] = {};
    for (std::uint32_t i = b; i < e; ++i) {
      const float* q = pts + 3u * std::size_t{i};
      const float* o = org + std::size_t{p.org_stride} * i;
      const std::uint32_t r =
          abi::umw_elev_ray(o[0], o[1], o[2], q[0], q[1], q[2], p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.grid_x, p.grid_y,
                            p.rmin, p.rmax, scan, p.scan_off, p.chan);
      for (std::uint32_t k = 0; k < UMW_ELEV_STATS; ++k) counts[k] += (r >> k) & 1u;
    }
    for (std::uint32_t k = 0; k < UMW_ELEV_STATS; ++k)
      if (counts[k]) std::atomic_ref<std::uint32_t>(stats[k]).fetch_add(counts[k], std::memory_order_relaxed);
  });
}

void elevation_merge(const CpuCall& c) {
  namespace abi = umwelt::abi;
  const auto& p = params<abi::ElevationMergeParams>(c);
  int* scan = buffer<int>(c, 0) + p.scan_off;
  float* min_z = buffer<float>(c, 1) + p.min_off;
  float* max_z = buffer<float>(c, 2) + p.max_off;
  parallel_range(c.begin, c.end, kGrainElements, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      float mm[2] = {min_z[i], max_z[i]};
      abi::umw_elev_merge(scan[i], scan[i + p.chan], scan[i + 2u * p.chan], p.z0, p.zscale, mm);
      min_z[i] = mm[0];
      max_z[i] = mm[1];
      scan[i] = UMW_ELEV_NONE_LO;
      scan[i + p.chan] = UMW_ELEV_NONE_HI;
      scan[i + 2u * p.chan] = UMW_ELEV_NONE_LO;
    }
  });
}

}  // namespace umwelt::detail::cpu
