/* raycast family: exact voxel traversal of rays through a dense ROI grid.
 * Contract: docs/RAYCAST.md. The arithmetic is the shared code in
 * umwelt_ray.h / umwelt_raycast.h; updates are 32-bit integer atomics, so the
 * grids do not depend on the order in which work-items run. */
#include "umwelt_abi.h"
#include "umwelt_ray.h"
#include "umwelt_raycast.h"

#define UMW_DIM(v) ((v) & 0xffffu)
#define UMW_RING(v) ((v) >> 16)

/* Quantize + drop + cut + clip. Returns the flags; *walk is 1 when there is a walk to do. */
inline uint umw_cl_ray_begin(__global const float* pts, __global const float* org, const RayParams* p, uint i,
                             int* cur, long* num, long* den, int* step, int* left, int* walk) {
  const uint o = p->org_off + ((p->flags & UMW_RAYF_ORIGIN_ONE) != 0u ? 0u : 3u * i);
  const uint q = p->pts_off + 3u * i;
  long q0[3];
  long q1[3];
  const uint flags = umw_ray_prepare(pts[q], pts[q + 1u], pts[q + 2u], org[o], org[o + 1u], org[o + 2u], p->min_x,
                                     p->min_y, p->min_z, p->inv_res, p->r_min, p->r_max, q0, q1);
  *walk = 0;
  if ((flags & UMW_RAY_DROPPED) != 0u) return flags;
  *walk = umw_ray_setup(q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], UMW_DIM(p->dim_ring_x), UMW_DIM(p->dim_ring_y),
                        UMW_DIM(p->dim_ring_z), cur, num, den, step, left);
  return flags;
}

inline void umw_cl_count_flags(volatile __global uint* stats, uint flags) {
  if ((flags & UMW_RAY_NONFINITE) != 0u) atomic_inc(&stats[UMW_STAT_NONFINITE]);
  if ((flags & UMW_RAY_FAR) != 0u) atomic_inc(&stats[UMW_STAT_FAR]);
  if ((flags & UMW_RAY_ZERO) != 0u) atomic_inc(&stats[UMW_STAT_ZERO]);
  if ((flags & UMW_RAY_SHORT) != 0u) atomic_inc(&stats[UMW_STAT_SHORT]);
  if ((flags & UMW_RAY_CUT) != 0u) atomic_inc(&stats[UMW_STAT_CUT]);
  if ((flags & UMW_RAY_MISSED) != 0u) atomic_inc(&stats[UMW_STAT_MISSED]);
}

inline uint umw_cl_index(const RayParams* p, const int* v) {
  return umw_ray_index(v[0], v[1], v[2], UMW_DIM(p->dim_ring_x), UMW_DIM(p->dim_ring_y), UMW_DIM(p->dim_ring_z),
                       UMW_RING(p->dim_ring_x), UMW_RING(p->dim_ring_y), UMW_RING(p->dim_ring_z),
                       (p->flags & UMW_RAYF_TWO_D) != 0u ? 0u : 3u);
}

/* Walks ray i with the fast walk (umw_ray_enter / umw_ray_advance); mode 0:
 * counters (a = hits, b = passes), 1: per-scan marks (a = marks, b = touched).
 * Returns the flags with MISSED set as it happened. */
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

inline uint umw_cl_ray(__global const float* pts, __global const float* org, __global uint* a, __global uint* b,
                       volatile __global uint* stats, const RayParams* p, uint i, int mode, uint* npass, uint* nhit) {
  int cur[3];
  long num[3];
  long den[3];
  int step[3];
  int left[3];
  int walk;
  uint flags = umw_cl_ray_begin(pts, org, p, i, cur, num, den, step, left, &walk);
  *npass = 0u;
  *nhit = 0u;
  if ((flags & UMW_RAY_DROPPED) != 0u) return flags;
  const uint dx = UMW_DIM(p->dim_ring_x), dy = UMW_DIM(p->dim_ring_y), dz = UMW_DIM(p->dim_ring_z);
  int rem[3];
  int exits[3];
  uint phys[3];
  long e[3];
  long s[3];
  if (walk == 0 || umw_ray_enter(cur, num, den, step, left, dx, dy, dz, UMW_RING(p->dim_ring_x),
                                 UMW_RING(p->dim_ring_y), UMW_RING(p->dim_ring_z), rem, exits, phys, e, s) == 0)
    return flags | UMW_RAY_MISSED;
  const bool end_counts = (flags & UMW_RAY_CUT) == 0u && (p->flags & UMW_RAYF_IGNORE_END) == 0u;
  const uint nbx = umw_grid_bricks(dx), nby = umw_grid_bricks(dy);
  const uint bz = (p->flags & UMW_RAYF_TWO_D) != 0u ? 0u : 3u;
  int k = 1;
  while (k == 1) {
    const uint cell = umw_grid_index(phys[0], phys[1], phys[2], nbx, nby, bz);
    k = umw_ray_advance(rem, exits, phys, step, e, s, dx, dy, dz);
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
  int cur[3];
  long num[3];
  long den[3];
  int step[3];
  int left[3];
  int vox[3];
  int walk;
  uint flags = umw_cl_ray_begin(pts, org, &p, i, cur, num, den, step, left, &walk);
  uint n = 0u, npass = 0u, nhit = 0u;
  if ((flags & UMW_RAY_DROPPED) == 0u) {
    const bool end_counts = (flags & UMW_RAY_CUT) == 0u && (p.flags & UMW_RAYF_IGNORE_END) == 0u;
    bool any = false;
    int k = walk != 0 ? 1 : 0;
    while (k == 1) {
      k = umw_ray_walk(cur, num, den, step, left, UMW_DIM(p.dim_ring_x), UMW_DIM(p.dim_ring_y),
                       UMW_DIM(p.dim_ring_z), vox);
      if (k == 0) break;
      any = true;
      if (k == 2 && !end_counts) break;
      if (n < p.extra) {
        const uint at = p.a_off + (i * p.extra + n) * 3u;
        visits[at] = (uint)vox[0];
        visits[at + 1u] = (uint)vox[1];
        visits[at + 2u] = (uint)vox[2];
      }
      ++n;
      if (k == 2) {
        flags |= UMW_RAY_HIT;
        nhit = 1u;
      } else {
        ++npass;
      }
    }
    if (!any) flags |= UMW_RAY_MISSED;
    if (n > p.extra) flags |= UMW_RAY_TRUNCATED;
  }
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
  const uint flags = umw_ray_quantize(pts[q], pts[q + 1u], pts[q + 2u], p.min_x, p.min_y, p.min_z, p.inv_res, g);
  if (flags != 0u) {
    umw_cl_count_flags(stats, flags);
    return;
  }
  int v[3];
  v[0] = umw_ray_voxel(g[0]);
  v[1] = umw_ray_voxel(g[1]);
  v[2] = umw_ray_voxel(g[2]);
  if (v[0] < 0 || v[1] < 0 || v[2] < 0 || v[0] >= (int)UMW_DIM(p.dim_ring_x) || v[1] >= (int)UMW_DIM(p.dim_ring_y) ||
      v[2] >= (int)UMW_DIM(p.dim_ring_z)) {
    atomic_inc(&stats[UMW_STAT_MISSED]);
    return;
  }
  atomic_inc(&hits[p.a_off + umw_cl_index(&p, v)]);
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
