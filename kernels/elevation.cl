/* elevation family: 2.5-D elevation map from lidar rays. Contract:
 * docs/ELEVATION.md; the per-ray and per-cell rules are in
 * shared/umwelt_elevation.h. 32-bit integer min / max atomics (OpenCL 1.1
 * atomic_min / atomic_max on int) make a scan's aggregates independent of the
 * order in which work-items run. */
#pragma OPENCL FP_CONTRACT OFF
#define UMW_ELEV_SCAN __global int*
#define UMW_ELEV_ATOMIC_MIN(s, i, v) atomic_min(&(s)[i], (v))
#define UMW_ELEV_ATOMIC_MAX(s, i, v) atomic_max(&(s)[i], (v))
#include "umwelt_elevation.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void elevation_rays(__global const float* pts, __global const float* org, __global int* scan, __global uint* stats,
                    ElevationRaysParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint a = p.pts_off + 3u * i;
  const uint b = p.org_off + p.org_stride * i;
  const uint r = umw_elev_ray(org[b], org[b + 1u], org[b + 2u], pts[a], pts[a + 1u], pts[a + 2u], p.roi_x, p.roi_y,
                              p.roi_z, p.inv_res, p.grid_x, p.grid_y, p.rmin, p.rmax, scan, p.scan_off, p.chan);
  for (uint k = 0u; k < UMW_ELEV_STATS; ++k)
    if ((r >> k) & 1u) atomic_inc(&stats[p.stats_off + k]);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void elevation_merge(__global int* scan, __global float* min_z, __global float* max_z, ElevationMergeParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint s = p.scan_off + i;
  float mm[2];
  mm[0] = min_z[p.min_off + i];
  mm[1] = max_z[p.max_off + i];
  umw_elev_merge(scan[s], scan[s + p.chan], scan[s + 2u * p.chan], p.z0, p.zscale, mm);
  min_z[p.min_off + i] = mm[0];
  max_z[p.max_off + i] = mm[1];
  scan[s] = UMW_ELEV_NONE_LO;
  scan[s + p.chan] = UMW_ELEV_NONE_HI;
  scan[s + 2u * p.chan] = UMW_ELEV_NONE_LO;
}
