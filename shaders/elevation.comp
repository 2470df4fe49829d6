#version 450
// elevation family: 2.5-D elevation map from lidar rays, with 32-bit integer
// min / max atomics so a scan's aggregates do not depend on invocation order.
// Contract: docs/ELEVATION.md; the rules are in shared/umwelt_elevation.h.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "common.glsl"

layout(buffer_reference, std430, buffer_reference_align = 4) buffer ElevInts { int v[]; };
#define UMW_ELEV_SCAN ElevInts
#define UMW_ELEV_ATOMIC_MIN(s, i, val) atomicMin((s).v[i], (val))
#define UMW_ELEV_ATOMIC_MAX(s, i, val) atomicMax((s).v[i], (val))
#include "umwelt_elevation.h"
#include "elevation_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_elevation_rays)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint a = p.pts_off + 3u * i;
  const uint b = p.org_off + p.org_stride * i;
  Floats pts = Floats(p.pts_addr);
  Floats org = Floats(p.org_addr);
  const uint r = umw_elev_ray(org.v[b], org.v[b + 1u], org.v[b + 2u], pts.v[a], pts.v[a + 1u], pts.v[a + 2u], p.roi_x,
                              p.roi_y, p.roi_z, p.inv_res, p.grid_x, p.grid_y, p.rmin, p.rmax, ElevInts(p.scan_addr),
                              p.scan_off, p.chan);
  for (uint k = 0u; k < UMW_ELEV_STATS; ++k)
    if (((r >> k) & 1u) != 0u) atomicAdd(Uints(p.stats_addr).v[p.stats_off + k], 1u);
}
#endif

#if defined(UMW_ENTRY_elevation_merge)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint s = p.scan_off + i;
  ElevInts scan = ElevInts(p.scan_addr);
  Floats mn = Floats(p.min_addr);
  Floats mx = Floats(p.max_addr);
  float mm[2];
  mm[0] = mn.v[p.min_off + i];
  mm[1] = mx.v[p.max_off + i];
  umw_elev_merge(scan.v[s], scan.v[s + p.chan], scan.v[s + 2u * p.chan], p.z0, p.zscale, mm);
  mn.v[p.min_off + i] = mm[0];
  mx.v[p.max_off + i] = mm[1];
  scan.v[s] = UMW_ELEV_NONE_LO;
  scan.v[s + p.chan] = UMW_ELEV_NONE_HI;
  scan.v[s + 2u * p.chan] = UMW_ELEV_NONE_LO;
}
#endif
