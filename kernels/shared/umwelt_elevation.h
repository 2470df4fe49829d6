/* umwelt 2.5-D elevation rays, shared by OpenCL C, GLSL and C++.
 *
 * For umw_elev_ray, define these before including it (host code that only converts or merges needs none of them):
 *   UMW_ELEV_SCAN                 the parameter type of the scan buffer
 *                                 (OpenCL `__global int*`, C++ `int*`, GLSL `ElevInts`)
 *   UMW_ELEV_ATOMIC_MIN(s, i, v)  atomic s[i] = min(s[i], v) on int
 *   UMW_ELEV_ATOMIC_MAX(s, i, v)  atomic s[i] = max(s[i], v) on int
 * The rules are the ones docs/ELEVATION.md states; all three backends run these
 * functions, so they update exactly the same cells with the same integers.
 *
 * Scan aggregates: three int32 channels of `chan` cells each, heights in the
 * traversal's fixed point (2^-15 voxel above the ROI's z origin), integer min /
 * max atomics, so a scan's aggregates do not depend on ray or thread order:
 *   channel 0  lowest pass height  (UMW_ELEV_NONE_LO: no ray passed)
 *   channel 1  highest endpoint    (UMW_ELEV_NONE_HI: no endpoint)
 *   channel 2  lowest endpoint     (UMW_ELEV_NONE_LO: no endpoint)
 * The pass height of a cell crossed by a ray is the ray's highest z over its
 * span in the cell: max(z at entry, z at exit), z(t) = q0z + floor(t dz) at
 * crossing t = num / den (exact). Passed cells: every cell the 2-D walk visits
 * except the endpoint cell (the origin cell counts); the endpoint cell gets the
 * endpoint height. A ray cut at max range has no endpoint cell: its last cell
 * is passed up to the cut point.
 */
#ifndef UMWELT_ELEVATION_H
#define UMWELT_ELEVATION_H
#include "umwelt_ray.h"

#if defined(__cplusplus)
namespace umwelt::abi {
#endif

#if defined(__OPENCL_VERSION__) || defined(__cplusplus)
#define UMW_PRECISE
#else
#define UMW_PRECISE precise
#endif

#define UMW_ELEV_NONE_LO 2147483647
#define UMW_ELEV_NONE_HI (-2147483647 - 1)
#define UMW_ELEV_CH_PASS 0u
#define UMW_ELEV_CH_HI 1u
#define UMW_ELEV_CH_LO 2u

/* Bits of umw_elev_ray's result; stats[k] counts rays with bit k. */
#define UMW_ELEV_BAD 1u   /* NaN / Inf, |grid coordinate| >= 2^14, zero length: dropped */
#define UMW_ELEV_SHORT 2u /* shorter than min range: dropped */
#define UMW_ELEV_CUT 4u   /* longer than max range: free space up to max range, no endpoint */
#define UMW_ELEV_MISS 8u  /* no cell of the ROI touched */
#define UMW_ELEV_STATS 4u

/* World height of fixed-point height q: one rounding for the conversion, one
 * for the product, one for the sum; never fused (GLSL: precise; OpenCL: the
 * kernel turns FP_CONTRACT off; C++: -ffp-contract=off). */
UMW_FN float umw_elev_height(int q, float z0, float zscale) {
  UMW_PRECISE float m = UMW_FLOAT(q) * zscale;
  UMW_PRECISE float z = z0 + m;
  return z;
}

/* Folds one scan's aggregates of a cell into its map heights mm = {min_z, max_z}
 * (unknown: +inf, -inf). First the passes: free space above the lowest pass
 * lowers max_z to it (and min_z with it, so min_z <= max_z stays true); then
 * the endpoints, which win over passes of the same scan: max_z = max(max_z,
 * highest endpoint), min_z = min(min_z, lowest endpoint). A pass over an
 * unknown cell (max_z = -inf) changes nothing. */
UMW_FN void umw_elev_merge(int lo_pass, int hi_end, int lo_end, float z0, float zscale, UMW_INOUT float mm[2]) {
  if (lo_pass != UMW_ELEV_NONE_LO) {
    const float p = umw_elev_height(lo_pass, z0, zscale);
    if (p < mm[1]) {
      mm[1] = p;
      if (mm[0] > p) mm[0] = p;
    }
  }
  if (hi_end != UMW_ELEV_NONE_HI) {
    const float hi = umw_elev_height(hi_end, z0, zscale);
    const float lo = umw_elev_height(lo_end, z0, zscale);
    if (!(mm[1] >= hi)) mm[1] = hi;
    if (!(mm[0] <= lo)) mm[0] = lo;
  }
}

/* elevation_rays: one item per ray (points[i], origins[i * org_stride / 3]),
 * f32 xyz triples; updates the i32 scan aggregates (3 channels of `chan`
 * cells at scan_off) and the u32 stats counters. roi_x..z, inv_res: the
 * ROI's low corner and 1 / resolution; grid_x..z: the 2-D geometry
 * (umwelt_grid.h, dims z == 1). rmin / rmax: ranges in fixed-point voxels
 * (2^-15), 0 = no limit. */
#define UMW_FIELDS_ElevationRaysParams(U, I, F)                                                             \
  U(base) U(items) U(pts_off) U(org_off) U(org_stride) U(scan_off) U(chan) U(stats_off) F(roi_x) F(roi_y) \
  F(roi_z) F(inv_res) UMW_GRID_FIELDS(U) U(rmin) U(rmax)
UMW_PARAMS(ElevationRaysParams)
/* elevation_merge: one item per storage cell; folds the scan aggregates into
 * the f32 min_z / max_z maps and resets them. Height of fixed-point q:
 * z0 + float(q) * zscale (zscale = resolution * 2^-15). */
#define UMW_FIELDS_ElevationMergeParams(U, I, F) \
  U(base) U(items) U(scan_off) U(chan) U(min_off) U(max_off) F(z0) F(zscale)
UMW_PARAMS(ElevationMergeParams)

#if defined(UMW_ELEV_SCAN) /* host code without atomics gets the rest */
/* One ray from origin o to point p (world coordinates): traverse the 2-D grid
 * and update the scan aggregates. rx, ry, rz: the ROI's low corner; inv_res:
 * 1 / resolution; gx, gy: the grid geometry (umwelt_grid.h); rmin, rmax:
 * ranges in fixed-point voxels (0: no limit). The ends, the drops and the
 * max-range cut are umw_ray_prepare's, the walk is the ray walker of
 * umwelt_ray.h. Returns UMW_ELEV_* bits (0: an ordinary ray that touched the ROI). */
UMW_FN uint umw_elev_ray(float ox, float oy, float oz, float px, float py, float pz, float rx, float ry, float rz,
                         float inv_res, uint gx, uint gy, uint rmin, uint rmax, UMW_ELEV_SCAN scan, uint scan_off,
                         uint chan) {
  umw_i64 q0[3];
  umw_i64 q1[3];
  for (int a = 0; a < 3; ++a) { /* set by umw_ray_prepare unless the ray is dropped */
    q0[a] = UMW_I64(0);
    q1[a] = UMW_I64(0);
  }
  const uint prep = umw_ray_prepare(px, py, pz, ox, oy, oz, rx, ry, rz, inv_res, rmin, rmax, q0, q1);
  if ((prep & UMW_RAY_SHORT) != 0u) return UMW_ELEV_SHORT;
  if ((prep & UMW_RAY_DROPPED) != 0u) return UMW_ELEV_BAD;
  const bool hit = (prep & UMW_RAY_CUT) == 0u;
  const uint flags = hit ? 0u : UMW_ELEV_CUT;
  const umw_i64 dz = q1[2] - q0[2];
  const uint dimx = umw_grid_dim(gx), dimy = umw_grid_dim(gy);
  /* z equal at both ends and inside [0, ONE) of a one-voxel-high ROI: the walk
   * is the 2-D walk over x-y cells (z never steps), with the 3-D parameter t. */
  UmwRay ray;
  if (umw_ray_begin(UMW_RAY_ADDR(ray), q0[0], q0[1], UMW_I64(0), q1[0], q1[1], UMW_I64(0), dimx, dimy, 1u,
                    umw_grid_ring(gx), umw_grid_ring(gy), 0u) == 0)
    return flags | UMW_ELEV_MISS;
  const uint nbx = umw_grid_bricks(dimx), nby = umw_grid_bricks(dimy);
  umw_i64 za = umw_ray_at(q0[2], dz, ray.t_in[0], ray.t_in[1]); /* z where the walk entered the current cell */
  /* One loop, and no loops inside it (umw_ray_step is loop-free): llvmpipe
   * (lavapipe) ends an invocation's loops after 65535 iterations in all, so a
   * walk may take at most that many steps there; inside the ROI it takes at
   * most dims[0] + dims[1] + 1 <= 32769. */
  int k = 1;
  while (k == 1) {
    const uint c = scan_off + umw_ray_cell(UMW_RAY_ADDR(ray), nbx, nby, 0u);
    k = umw_ray_step(UMW_RAY_ADDR(ray), dimx, dimy, 1u);
    if (k == 2 && hit) { /* the endpoint cell */
      UMW_ELEV_ATOMIC_MAX(scan, c + UMW_ELEV_CH_HI * chan, UMW_INT(q1[2]));
      UMW_ELEV_ATOMIC_MIN(scan, c + UMW_ELEV_CH_LO * chan, UMW_INT(q1[2]));
    } else {
      /* a passed cell: z at the exit (the crossing of the step, or the cut end) */
      const umw_i64 zb = k == 2 ? q1[2]
                                : umw_ray_at(q0[2], dz, umw_ray_crossing_num(UMW_RAY_ADDR(ray)),
                                             umw_ray_crossing_den(UMW_RAY_ADDR(ray)));
      UMW_ELEV_ATOMIC_MIN(scan, c + UMW_ELEV_CH_PASS * chan, UMW_INT(za > zb ? za : zb));
      za = zb;
    }
  }
  return flags;
}
#endif /* UMW_ELEV_SCAN */

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_ELEVATION_H */
