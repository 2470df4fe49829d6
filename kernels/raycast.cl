/* raycast family: exact voxel traversal of rays through a dense ROI grid.
 * Contract: docs/RAYCAST.md. The arithmetic is the shared code in
 * umwelt_ray.h / umwelt_raycast.h; updates are 32-bit integer atomics, so the
 * grids do not depend on the order in which work-items run. */
#include "umwelt_raycast.h"

/* Quantize + drop + cut (umw_ray_prepare), then the walker's init. Returns the
 * flags (MISSED added when the walk visits no ROI voxel); *walk is 1 when
 * there is a walk to do. */
inline uint umw_cl_ray_begin(__global const float* pts, __global const float* org, const RayParams* p, uint i,
                             UmwRay* ray, int* walk) {
  const uint o = p->org_off + ((p->flags & UMW_RAYF_ORIGIN_ONE) != 0u ? 0u : 3u * i);
  const uint q = p->pts_off + 3u * i;
  long q0[3];
  long q1[3];
  uint flags = umw_ray_prepare(pts[q], pts[q + 1u], pts[q + 2u], org[o], org[o + 1u], org[o + 2u], p->roi_x,
                               p->roi_y, p->roi_z, p->inv_res, p->r_min, p->r_max, q0, q1);
  *walk = 0;
  if ((flags & UMW_RAY_DROPPED) != 0u) return flags;
  *walk = umw_ray_begin(ray, q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], umw_grid_dim(p->grid_x),
                        umw_grid_dim(p->grid_y), umw_grid_dim(p->grid_z), umw_grid_ring(p->grid_x),
                        umw_grid_ring(p->grid_y), umw_grid_ring(p->grid_z));
  return *walk != 0 ? flags : flags | UMW_RAY_MISSED;
}

inline void umw_cl_count_flags(volatile __global uint* stats, uint flags) {
  if ((flags & UMW_RAY_NONFINITE) != 0u) atomic_inc(&stats[UMW_STAT_NONFINITE]);
  if ((flags & UMW_RAY_FAR) != 0u) atomic_inc(&stats[UMW_STAT_FAR]);
  if ((flags & UMW_RAY_ZERO) != 0u) atomic_inc(&stats[UMW_STAT_ZERO]);
  if ((flags & UMW_RAY_SHORT) != 0u) atomic_inc(&stats[UMW_STAT_SHORT]);
  if ((flags & UMW_RAY_CUT) != 0u) atomic_inc(&stats[UMW_STAT_CUT]);
  if ((flags & UMW_RAY_MISSED) != 0u) atomic_inc(&stats[UMW_STAT_MISSED]);
}

/* One visit of ray_count (mode 0: counters, a = hits, b = passes) or ray_mark
 * (mode 1: per-scan marks, a = marks, b = touched). */
inline void umw_cl_visit(__global uint* a, __global uint* b, volatile __global uint* stats, const RayParams* p,
                         int mode, uint cell, bool hit) {
  if (mode == 0) {
    atomic_inc(hit ? &a[p->a_off + cell] : &b[p->b_off + cell]);
  } else {
    const uint old = atomic_max(&a[p->a_off + cell], hit ? p->extra + 1u : p->extra);
    if (old < p->extra) {
      const uint slot = atomic_inc(&stats[UMW_STAT_TOUCHED]);
      if (slot < p->c_off)
        b[p->b_off + slot] = cell;
      else
        atomic_inc(&stats[UMW_STAT_OVERFLOW]);
    }
  }
}

/* Walks ray i (ray_count, ray_mark); returns its flags. */
inline uint umw_cl_ray(__global const float* pts, __global const float* org, __global uint* a, __global uint* b,
                       volatile __global uint* stats, const RayParams* p, uint i, int mode, uint* npass, uint* nhit) {
  UmwRay ray;
  int walk;
  const uint flags = umw_cl_ray_begin(pts, org, p, i, &ray, &walk);
  *npass = 0u;
  *nhit = 0u;
  if (walk == 0) return flags;
  const uint dx = umw_grid_dim(p->grid_x), dy = umw_grid_dim(p->grid_y), dz = umw_grid_dim(p->grid_z);
  const bool end_counts = (flags & UMW_RAY_CUT) == 0u && (p->flags & UMW_RAYF_IGNORE_END) == 0u;
  const uint nbx = umw_grid_bricks(dx), nby = umw_grid_bricks(dy), bz = umw_grid_bz_shift(p->grid_z);
  int k = 1;
  while (k == 1) {
    const uint cell = umw_ray_cell(&ray, nbx, nby, bz);
    k = umw_ray_step(&ray, dx, dy, dz);
    if (k == 2) {
      if (end_counts) {
        umw_cl_visit(a, b, stats, p, mode, cell, true);
        *nhit = 1u;
      }
    } else {
      umw_cl_visit(a, b, stats, p, mode, cell, false);
      *npass += 1u;
    }
  }
  return flags;
}

inline void umw_cl_ray_stats(volatile __global uint* stats, uint flags, uint npass, uint nhit) {
  atomic_inc(&stats[UMW_STAT_RAYS]);
  umw_cl_count_flags(stats, flags);
  if (npass != 0u) atomic_add(&stats[UMW_STAT_PASSES], npass);
  if (nhit != 0u) atomic_inc(&stats[UMW_STAT_HITS]);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void ray_count(__global const float* pts, __global const float* org, __global uint* hits, __global uint* passes,
               __global uint* stats_buf, RayParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  volatile __global uint* stats = stats_buf + p.stats_off;
  uint np, nh;
  const uint flags = umw_cl_ray(pts, org, hits, passes, stats, &p, i, 0, &np, &nh);
  umw_cl_ray_stats(stats, flags, np, nh);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void ray_mark(__global const float* pts, __global const float* org, __global uint* marks, __global uint* touched,
              __global uint* stats_buf, RayParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  volatile __global uint* stats = stats_buf + p.stats_off;
  uint np, nh;
  const uint flags = umw_cl_ray(pts, org, marks, touched, stats, &p, i, 1, &np, &nh);
  if ((p.flags & UMW_RAYF_STATS) != 0u) umw_cl_ray_stats(stats, flags, np, nh);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void ray_visits(__global const float* pts, __global const float* org, __global uint* visits, __global uint* info,
                __global uint* stats_buf, RayParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  volatile __global uint* stats = stats_buf + p.stats_off;
  UmwRay ray;
  int walk;
  uint flags = umw_cl_ray_begin(pts, org, &p, i, &ray, &walk);
  uint n = 0u, npass = 0u, nhit = 0u;
  if (walk != 0) {
    const uint dx = umw_grid_dim(p.grid_x), dy = umw_grid_dim(p.grid_y), dz = umw_grid_dim(p.grid_z);
    const uint rx = umw_grid_ring(p.grid_x), ry = umw_grid_ring(p.grid_y), rz = umw_grid_ring(p.grid_z);
    const bool end_counts = (flags & UMW_RAY_CUT) == 0u && (p.flags & UMW_RAYF_IGNORE_END) == 0u;
    int k = 1;
    while (k == 1) {
      const int vx = umw_ray_roi(&ray, 0, dx, rx), vy = umw_ray_roi(&ray, 1, dy, ry), vz = umw_ray_roi(&ray, 2, dz, rz);
      k = umw_ray_step(&ray, dx, dy, dz);
      if (k == 2 && !end_counts) break;
      if (n < p.extra) {
        const uint at = p.a_off + (i * p.extra + n) * 3u;
        visits[at] = (uint)vx;
        visits[at + 1u] = (uint)vy;
        visits[at + 2u] = (uint)vz;
      }
      ++n;
      if (k == 2) {
        flags |= UMW_RAY_HIT;
        nhit = 1u;
      } else {
        ++npass;
      }
    }
  }
  if (n > p.extra) flags |= UMW_RAY_TRUNCATED;
  info[p.b_off + 2u * i] = n;
  info[p.b_off + 2u * i + 1u] = flags;
  umw_cl_ray_stats(stats, flags, npass, nhit);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void point_count(__global const float* pts, __global uint* hits, __global uint* stats_buf, RayParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  volatile __global uint* stats = stats_buf + p.stats_off;
  atomic_inc(&stats[UMW_STAT_RAYS]);
  const uint q = p.pts_off + 3u * i;
  long g[3];
  const uint flags = umw_ray_quantize(pts[q], pts[q + 1u], pts[q + 2u], p.roi_x, p.roi_y, p.roi_z, p.inv_res, g);
  if (flags != 0u) {
    umw_cl_count_flags(stats, flags);
    return;
  }
  int v[3];
  v[0] = umw_ray_voxel(g[0]);
  v[1] = umw_ray_voxel(g[1]);
  v[2] = umw_ray_voxel(g[2]);
  if (v[0] < 0 || v[1] < 0 || v[2] < 0 || v[0] >= (int)umw_grid_dim(p.grid_x) || v[1] >= (int)umw_grid_dim(p.grid_y) ||
      v[2] >= (int)umw_grid_dim(p.grid_z)) {
    atomic_inc(&stats[UMW_STAT_MISSED]);
    return;
  }
  atomic_inc(&hits[p.a_off + umw_grid_voxel((uint)v[0], (uint)v[1], (uint)v[2], p.grid_x, p.grid_y, p.grid_z)]);
  atomic_inc(&stats[UMW_STAT_HITS]);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void scan_logodds(__global const uint* marks, __global const uint* touched, __global const uint* stats,
                  __global float* logodds, ScanLogoddsParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint overflow = stats[p.stats_off + UMW_STAT_OVERFLOW];
  if ((overflow != 0u) != (p.full != 0u)) return; /* the other pass does the work */
  const uint limit = p.full != 0u ? p.size : min(stats[p.stats_off + UMW_STAT_TOUCHED], p.touched_cap);
  for (uint k = i; k < limit; k += p.items) {
    const uint cell = p.full != 0u ? k : touched[p.touched_off + k];
    const uint m = marks[p.marks_off + cell];
    if (m != p.scan2 && m != p.scan2 + 1u) continue;
    logodds[p.logodds_off + cell] = umw_scan_logodds(logodds[p.logodds_off + cell], m == p.scan2 + 1u, p.l_occ,
                                                     p.l_free, p.l_min, p.l_max);
  }
}
