/* umwelt 2.5-D elevation rays, shared by OpenCL C, GLSL and C++.
 *
 * Include after umwelt_abi.h and umwelt_ray.h. For umw_elev_ray, define these
 * first (host code that only converts or merges needs none of them):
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

/* Storage index of ROI cell (cx, cy) of a 2-D grid. */
UMW_FN uint umw_elev_cell(int cx, int cy, uint dimx, uint dimy, uint ringx, uint ringy, uint nbx, uint nby) {
  return umw_grid_index(umw_grid_wrap(UMW_UINT(cx), ringx, dimx), umw_grid_wrap(UMW_UINT(cy), ringy, dimy), 0u, nbx,
                        nby, 0u);
}

#if defined(UMW_ELEV_SCAN) /* host code without atomics gets the rest */
/* One ray from origin o to point p (world coordinates): traverse the 2-D grid
 * and update the scan aggregates. rx, ry, rz: the ROI's low corner; inv_res:
 * 1 / resolution; rmin, rmax: ranges in fixed-point voxels (0: no limit).
 * Returns UMW_ELEV_* bits (0: an ordinary ray that touched the ROI). */
UMW_FN uint umw_elev_ray(float ox, float oy, float oz, float px, float py, float pz, float rx, float ry, float rz,
                         float inv_res, uint dimx, uint dimy, uint ringx, uint ringy, uint nbx, uint nby, uint rmin,
                         uint rmax, UMW_ELEV_SCAN scan, uint scan_off, uint chan) {
  const float g0x = umw_ray_grid(ox, rx, inv_res), g0y = umw_ray_grid(oy, ry, inv_res),
              g0z = umw_ray_grid(oz, rz, inv_res);
  const float g1x = umw_ray_grid(px, rx, inv_res), g1y = umw_ray_grid(py, ry, inv_res),
              g1z = umw_ray_grid(pz, rz, inv_res);
  if (!(umw_ray_coord_ok(g0x) && umw_ray_coord_ok(g0y) && umw_ray_coord_ok(g0z) && umw_ray_coord_ok(g1x) &&
        umw_ray_coord_ok(g1y) && umw_ray_coord_ok(g1z)))
    return UMW_ELEV_BAD;
  const umw_i64 q0x = umw_ray_fixed(g0x), q0y = umw_ray_fixed(g0y), q0z = umw_ray_fixed(g0z);
  umw_i64 q1x = umw_ray_fixed(g1x), q1y = umw_ray_fixed(g1y), q1z = umw_ray_fixed(g1z);
  const umw_i64 len2 = (q1x - q0x) * (q1x - q0x) + (q1y - q0y) * (q1y - q0y) + (q1z - q0z) * (q1z - q0z);
  if (len2 == UMW_I64(0)) return UMW_ELEV_BAD;
  if (rmin != 0u && len2 < UMW_I64(rmin) * UMW_I64(rmin)) return UMW_ELEV_SHORT;
  uint flags = 0u;
  bool hit = true;
  if (rmax != 0u && len2 > UMW_I64(rmax) * UMW_I64(rmax)) {
    const umw_i64 len = umw_isqrt(len2);
    q1x = umw_ray_cut(q0x, q1x, UMW_I64(rmax), len);
    q1y = umw_ray_cut(q0y, q1y, UMW_I64(rmax), len);
    q1z = umw_ray_cut(q0z, q1z, UMW_I64(rmax), len);
    hit = false;
    flags = UMW_ELEV_CUT;
  }
  const umw_i64 dz = q1z - q0z;

  int cur[3];
  umw_i64 num[3];
  umw_i64 den[3];
  int step[3];
  int left[3];
  /* z equal at both ends and inside [0, ONE) of a one-voxel-high ROI: the walk
   * is the 2-D walk over x-y cells (z never steps), with the 3-D parameter t. */
  if (umw_ray_setup(q0x, q0y, UMW_I64(0), q1x, q1y, UMW_I64(0), dimx, dimy, 1u, cur, num, den, step, left) == 0)
    return flags | UMW_ELEV_MISS;
  /* Entry parameter tn / td: the largest x-y slab entry, as umw_ray_setup. */
  umw_i64 tn = UMW_I64(0);
  umw_i64 td = UMW_I64(1);
  {
    umw_i64 q0[2];
    q0[0] = q0x;
    q0[1] = q0y;
    for (int i = 0; i < 2; ++i) {
      const umw_i64 lim = UMW_I64(i == 0 ? dimx : dimy) * UMW_I64(UMW_RAY_ONE);
      umw_i64 n = UMW_I64(-1);
      if (q0[i] < UMW_I64(0))
        n = -q0[i];
      else if (q0[i] >= lim)
        n = q0[i] - lim;
      if (n >= UMW_I64(0) && n * td > tn * den[i]) {
        tn = n;
        td = den[i];
      }
    }
  }
  umw_i64 za = q0z + umw_floordiv(tn * dz, td); /* z where the walk entered the current cell */
  bool touched = false;
  /* One loop, and no loops inside it (umw_ray_inside / umw_ray_next are
   * loop-free; z never steps here): llvmpipe
   * (lavapipe) ends an invocation's loops after 65535 iterations in all, so a
   * walk may take at most that many steps there; inside the ROI it takes at
   * most dims[0] + dims[1] + 1 <= 32769. */
  bool done = false;
  while (!done) {
    const int state = umw_ray_inside(cur[0], cur[1], cur[2], step[0], step[1], step[2], dimx, dimy, 1u);
    const int axis = state < 0 ? -1 : umw_ray_next(num, den, left);
    if (state < 0) {
      done = true; /* left the ROI for good */
    } else if (axis < 0 && hit) {
      if (state == 1) { /* the endpoint cell */
        const uint c = scan_off + umw_elev_cell(cur[0], cur[1], dimx, dimy, ringx, ringy, nbx, nby);
        UMW_ELEV_ATOMIC_MAX(scan, c + UMW_ELEV_CH_HI * chan, UMW_INT(q1z));
        UMW_ELEV_ATOMIC_MIN(scan, c + UMW_ELEV_CH_LO * chan, UMW_INT(q1z));
        touched = true;
      }
      done = true;
    } else {
      /* a passed cell: z at the exit (the next crossing, or the cut end) */
      const umw_i64 zb = axis < 0 ? q1z : q0z + umw_floordiv(num[axis] * dz, den[axis]);
      if (state == 1) {
        const uint c = scan_off + umw_elev_cell(cur[0], cur[1], dimx, dimy, ringx, ringy, nbx, nby);
        UMW_ELEV_ATOMIC_MIN(scan, c + UMW_ELEV_CH_PASS * chan, UMW_INT(za > zb ? za : zb));
        touched = true;
      }
      if (axis < 0) {
        done = true;
      } else {
        za = zb;
        cur[axis] += step[axis];
        num[axis] += UMW_I64(UMW_RAY_ONE);
        left[axis] -= 1;
      }
    }
  }
  return touched ? flags : flags | UMW_ELEV_MISS;
}
#endif /* UMW_ELEV_SCAN */

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_ELEVATION_H */
