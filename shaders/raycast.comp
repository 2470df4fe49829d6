#version 450
// raycast family: exact voxel traversal of rays through a dense ROI grid.
// Contract: docs/RAYCAST.md. The arithmetic is the shared code in
// umwelt_ray.h / umwelt_raycast.h (64-bit integers: shaderInt64); updates are
// 32-bit integer atomics, so grids do not depend on invocation order.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "common.glsl"
#include "umwelt_raycast.h"
#include "raycast_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_ray_count) || defined(UMW_ENTRY_ray_mark) || defined(UMW_ENTRY_ray_visits)
#define UMW_HAS_RAYS 1
#endif

#if defined(UMW_ENTRY_scan_logodds)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint overflow = Uints(p.stats_addr).v[p.stats_off + UMW_STAT_OVERFLOW];
  if ((overflow != 0u) != (p.full != 0u)) return;  // the other pass does the work
  const uint limit = p.full != 0u ? p.size : min(Uints(p.stats_addr).v[p.stats_off + UMW_STAT_TOUCHED], p.touched_cap);
  for (uint k = i; k < limit; k += p.items) {
    const uint cell = p.full != 0u ? k : Uints(p.touched_addr).v[p.touched_off + k];
    const uint m = Uints(p.marks_addr).v[p.marks_off + cell];
    if (m != p.scan2 && m != p.scan2 + 1u) continue;
    const uint at = p.logodds_off + cell;
    Floats(p.logodds_addr).v[at] =
        umw_scan_logodds(Floats(p.logodds_addr).v[at], m == p.scan2 + 1u, p.l_occ, p.l_free, p.l_min, p.l_max);
  }
}
#else

void add_stat(uint k, uint v) {
  if (v != 0u) atomicAdd(Uints(p.stats_addr).v[p.stats_off + k], v);
}

void count_flags(uint flags) {
  add_stat(UMW_STAT_NONFINITE, (flags & UMW_RAY_NONFINITE) != 0u ? 1u : 0u);
  add_stat(UMW_STAT_FAR, (flags & UMW_RAY_FAR) != 0u ? 1u : 0u);
  add_stat(UMW_STAT_ZERO, (flags & UMW_RAY_ZERO) != 0u ? 1u : 0u);
  add_stat(UMW_STAT_SHORT, (flags & UMW_RAY_SHORT) != 0u ? 1u : 0u);
  add_stat(UMW_STAT_CUT, (flags & UMW_RAY_CUT) != 0u ? 1u : 0u);
  add_stat(UMW_STAT_MISSED, (flags & UMW_RAY_MISSED) != 0u ? 1u : 0u);
}

#if defined(UMW_HAS_RAYS)
void ray_stats(uint flags, uint npass, uint nhit) {
  add_stat(UMW_STAT_RAYS, 1u);
  count_flags(flags);
  add_stat(UMW_STAT_PASSES, npass);
  add_stat(UMW_STAT_HITS, nhit);
}

void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint o = p.org_off + ((p.flags & UMW_RAYF_ORIGIN_ONE) != 0u ? 0u : 3u * i);
  const uint q = p.pts_off + 3u * i;
  Floats pts = Floats(p.pts_addr);
  Floats org = Floats(p.org_addr);
  int64_t q0[3];
  int64_t q1[3];
  uint flags = umw_ray_prepare(pts.v[q], pts.v[q + 1u], pts.v[q + 2u], org.v[o], org.v[o + 1u], org.v[o + 2u],
                               p.roi_x, p.roi_y, p.roi_z, p.inv_res, p.r_min, p.r_max, q0, q1);
  uint n = 0u;
  uint npass = 0u;
  uint nhit = 0u;
  if ((flags & UMW_RAY_DROPPED) == 0u) {
    const uint dx = umw_grid_dim(p.grid_x), dy = umw_grid_dim(p.grid_y), dz = umw_grid_dim(p.grid_z);
    // The ray walker of umwelt_ray.h (the same voxels on every backend).
    UmwRay ray;
    int k = umw_ray_begin(ray, q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], dx, dy, dz, umw_grid_ring(p.grid_x),
                          umw_grid_ring(p.grid_y), umw_grid_ring(p.grid_z));
    if (k == 0) flags |= UMW_RAY_MISSED;
    const bool end_counts = (flags & UMW_RAY_CUT) == 0u && (p.flags & UMW_RAYF_IGNORE_END) == 0u;
    const uint nbx = umw_grid_bricks(dx), nby = umw_grid_bricks(dy), bz = umw_grid_bz_shift(p.grid_z);
    while (k == 1) {
      const uint cell = umw_ray_cell(ray, nbx, nby, bz);
#if defined(UMW_ENTRY_ray_visits)
      const int vx = umw_ray_roi(ray, 0, dx, umw_grid_ring(p.grid_x));
      const int vy = umw_ray_roi(ray, 1, dy, umw_grid_ring(p.grid_y));
      const int vz = umw_ray_roi(ray, 2, dz, umw_grid_ring(p.grid_z));
#endif
      k = umw_ray_step(ray, dx, dy, dz);
      const bool hit = k == 2;
      if (hit && !end_counts) break;
#if defined(UMW_ENTRY_ray_count)
      if (hit)
        atomicAdd(Uints(p.a_addr).v[p.a_off + cell], 1u);
      else
        atomicAdd(Uints(p.b_addr).v[p.b_off + cell], 1u);
#elif defined(UMW_ENTRY_ray_mark)
      const uint old = atomicMax(Uints(p.a_addr).v[p.a_off + cell], hit ? p.extra + 1u : p.extra);
      if (old < p.extra) {
        const uint slot = atomicAdd(Uints(p.stats_addr).v[p.stats_off + UMW_STAT_TOUCHED], 1u);
        if (slot < p.c_off)
          Uints(p.b_addr).v[p.b_off + slot] = cell;
        else
          atomicAdd(Uints(p.stats_addr).v[p.stats_off + UMW_STAT_OVERFLOW], 1u);
      }
#else
      if (n < p.extra) {
        const uint at = p.a_off + (i * p.extra + n) * 3u;
        Uints(p.a_addr).v[at] = uint(vx);
        Uints(p.a_addr).v[at + 1u] = uint(vy);
        Uints(p.a_addr).v[at + 2u] = uint(vz);
      }
      if (hit) flags |= UMW_RAY_HIT;
      n += 1u;
#endif
      if (hit)
        nhit = 1u;
      else
        npass += 1u;
    }
  }
#if defined(UMW_ENTRY_ray_visits)
  if (n > p.extra) flags |= UMW_RAY_TRUNCATED;
  Uints(p.b_addr).v[p.b_off + 2u * i] = n;
  Uints(p.b_addr).v[p.b_off + 2u * i + 1u] = flags;
#endif
#if defined(UMW_ENTRY_ray_mark)
  if ((p.flags & UMW_RAYF_STATS) == 0u) return;
#endif
  ray_stats(flags, npass, nhit);
}
#endif

#if defined(UMW_ENTRY_point_count)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  add_stat(UMW_STAT_RAYS, 1u);
  const uint q = p.pts_off + 3u * i;
  Floats pts = Floats(p.pts_addr);
  int64_t g[3];
  const uint flags = umw_ray_quantize(pts.v[q], pts.v[q + 1u], pts.v[q + 2u], p.roi_x, p.roi_y, p.roi_z, p.inv_res, g);
  if (flags != 0u) {
    count_flags(flags);
    return;
  }
  int v[3];
  v[0] = umw_ray_voxel(g[0]);
  v[1] = umw_ray_voxel(g[1]);
  v[2] = umw_ray_voxel(g[2]);
  if (v[0] < 0 || v[1] < 0 || v[2] < 0 || v[0] >= int(umw_grid_dim(p.grid_x)) || v[1] >= int(umw_grid_dim(p.grid_y)) ||
      v[2] >= int(umw_grid_dim(p.grid_z))) {
    add_stat(UMW_STAT_MISSED, 1u);
    return;
  }
  atomicAdd(Uints(p.a_addr).v[p.a_off + umw_grid_voxel(uint(v[0]), uint(v[1]), uint(v[2]), p.grid_x, p.grid_y, p.grid_z)], 1u);
  add_stat(UMW_STAT_HITS, 1u);
}
#endif
#endif
