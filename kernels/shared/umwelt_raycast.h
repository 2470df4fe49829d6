/* umwelt raycast family: the per-ray steps every backend shares (OpenCL C,
 * GLSL, C++). Include after umwelt_ray.h. Contract: docs/RAYCAST.md.
 *
 * A ray runs from its origin to its point. umw_ray_prepare quantizes both
 * ends, drops bad rays (flags below) and cuts rays longer than the maximum
 * range; umw_ray_setup (umwelt_ray.h) clips the rest to the ROI; then
 * umw_ray_walk yields the ROI voxels in order: every one but the end voxel is
 * a PASS, the end voxel (if inside the ROI) the HIT candidate. */
#ifndef UMWELT_RAYCAST_H
#define UMWELT_RAYCAST_H

#if defined(__OPENCL_VERSION__)
#define UMW_ISINF(x) isinf(x)
#elif defined(__cplusplus)
namespace umwelt::abi {
#define UMW_ISINF(x) std::isinf(x)
#else
#define UMW_ISINF(x) isinf(x)
#endif

/* Per-ray outcome flags (ray_visits writes them; stats[k + 1] counts bit k
 * for k = 0..5). At most one of the four drop reasons is set, in this order. */
#define UMW_RAY_NONFINITE 1u  /* a coordinate is NaN or Inf */
#define UMW_RAY_FAR 2u        /* an end lies 2^14 voxels or more from roi_min */
#define UMW_RAY_ZERO 4u       /* origin and point quantize to the same fixed-point position */
#define UMW_RAY_SHORT 8u      /* shorter than the minimum range */
#define UMW_RAY_DROPPED 15u
#define UMW_RAY_CUT 16u       /* longer than the maximum range: walked to the cut point, no hit */
#define UMW_RAY_MISSED 32u    /* the walk reached no ROI voxel */
#define UMW_RAY_HIT 64u       /* the last visit is the hit (ray_visits) */
#define UMW_RAY_TRUNCATED 128u /* more visits than max_visits (ray_visits) */

/* Layout of the stats counters (u32, added atomically; the caller zeroes). */
#define UMW_STAT_RAYS 0u
#define UMW_STAT_NONFINITE 1u
#define UMW_STAT_FAR 2u
#define UMW_STAT_ZERO 3u
#define UMW_STAT_SHORT 4u
#define UMW_STAT_CUT 5u
#define UMW_STAT_MISSED 6u
#define UMW_STAT_PASSES 7u
#define UMW_STAT_HITS 8u
#define UMW_STAT_TOUCHED 9u
#define UMW_STAT_OVERFLOW 10u
#define UMW_STAT_COUNT 11u

/* RayParams.flags */
#define UMW_RAYF_IGNORE_END 1u  /* the end voxel is never a hit */
#define UMW_RAYF_ORIGIN_ONE 2u  /* one origin for every ray */
#define UMW_RAYF_TWO_D 4u       /* grid storage with 8 x 8 x 1 bricks (dims z == 1) */
#define UMW_RAYF_STATS 8u       /* ray_mark: also count stats[0..8] */

/* Grid coordinates of world point (x, y, z) into q; returns 0, UMW_RAY_NONFINITE or UMW_RAY_FAR. */
UMW_FN uint umw_ray_quantize(float x, float y, float z, float lox, float loy, float loz, float inv_res,
                             UMW_INOUT umw_i64 q[3]) {
  if (UMW_ISNAN(x) || UMW_ISNAN(y) || UMW_ISNAN(z) || UMW_ISINF(x) || UMW_ISINF(y) || UMW_ISINF(z))
    return UMW_RAY_NONFINITE;
  const float gx = umw_ray_grid(x, lox, inv_res);
  const float gy = umw_ray_grid(y, loy, inv_res);
  const float gz = umw_ray_grid(z, loz, inv_res);
  if (!umw_ray_coord_ok(gx) || !umw_ray_coord_ok(gy) || !umw_ray_coord_ok(gz)) return UMW_RAY_FAR;
  q[0] = umw_ray_fixed(gx);
  q[1] = umw_ray_fixed(gy);
  q[2] = umw_ray_fixed(gz);
  return 0u;
}

/* Both ends of a ray, the drop rules and the max-range cut. r_min, r_max:
 * ranges in fixed point (2^-15 voxel), r_max 0 for none, both < 2^31.
 * Returns the flags; q0, q1 are valid when no UMW_RAY_DROPPED bit is set. */
UMW_FN uint umw_ray_prepare(float px, float py, float pz, float ox, float oy, float oz, float lox, float loy,
                            float loz, float inv_res, uint r_min, uint r_max, UMW_INOUT umw_i64 q0[3],
                            UMW_INOUT umw_i64 q1[3]) {
  const uint a = umw_ray_quantize(ox, oy, oz, lox, loy, loz, inv_res, q0);
  const uint b = umw_ray_quantize(px, py, pz, lox, loy, loz, inv_res, q1);
  if (a == UMW_RAY_NONFINITE || b == UMW_RAY_NONFINITE) return UMW_RAY_NONFINITE;
  if (a != 0u || b != 0u) return UMW_RAY_FAR;
  const umw_i64 dx = q1[0] - q0[0];
  const umw_i64 dy = q1[1] - q0[1];
  const umw_i64 dz = q1[2] - q0[2];
  const umw_i64 len2 = dx * dx + dy * dy + dz * dz; /* < 3 * 2^60 */
  if (len2 == UMW_I64(0)) return UMW_RAY_ZERO;
  const umw_i64 rmin = UMW_I64(r_min);
  if (len2 < rmin * rmin) return UMW_RAY_SHORT;
  const umw_i64 rmax = UMW_I64(r_max);
  if (r_max != 0u && len2 > rmax * rmax) {
    const umw_i64 len = umw_isqrt(len2);
    const umw_i64 c0 = umw_ray_cut(q0[0], q1[0], rmax, len);
    const umw_i64 c1 = umw_ray_cut(q0[1], q1[1], rmax, len);
    const umw_i64 c2 = umw_ray_cut(q0[2], q1[2], rmax, len);
    q1[0] = c0;
    q1[1] = c1;
    q1[2] = c2;
    return UMW_RAY_CUT;
  }
  return 0u;
}

/* One visit of the walk set up by umw_ray_setup. Returns 1: vox is a passed
 * ROI voxel and the walk goes on; 2: vox is the end voxel, inside the ROI,
 * and the walk is over; 0: the walk is over (it left the ROI, or its end
 * voxel lies outside). */
UMW_FN int umw_ray_walk(UMW_INOUT int cur[3], UMW_INOUT umw_i64 num[3], UMW_INOUT umw_i64 den[3], UMW_INOUT int step[3],
                        UMW_INOUT int left[3], uint dimx, uint dimy, uint dimz, UMW_INOUT int vox[3]) {
  while (true) {
    const int s = umw_ray_inside(cur[0], cur[1], cur[2], step[0], step[1], step[2], dimx, dimy, dimz);
    if (s < 0) return 0;
    const int a = umw_ray_next(num, den, left);
    vox[0] = cur[0];
    vox[1] = cur[1];
    vox[2] = cur[2];
    if (a < 0) return s > 0 ? 2 : 0;
    cur[a] += step[a];
    num[a] += UMW_I64(UMW_RAY_ONE);
    left[a] -= 1;
    if (s > 0) return 1;
  }
  return 0;
}

/* The same walk, faster (ray_count, ray_mark on every backend): identical
 * decisions, restructured. umw_ray_enter takes the state of umw_ray_setup,
 * runs the general steps until the walk is inside the ROI (returns 0 if it
 * never gets there: missed), then per axis keeps rem (steps it still takes
 * inside the ROI), exits (1 when its last step leaves the ROI), phys (the
 * wrapped physical coordinate) and, instead of the products of
 * umw_ray_next, the exact differences e = {e01, e02, e12},
 * e_ij = num_i * den_j - num_j * den_i (|e| < 2^62), which change by
 * s_j = den_j * ONE per step: e_ij < 0 exactly when umw_ray_next would
 * prefer i to j. */
UMW_FN int umw_ray_enter(UMW_INOUT int cur[3], UMW_INOUT umw_i64 num[3], UMW_INOUT umw_i64 den[3],
                         UMW_INOUT int step[3], UMW_INOUT int left[3], uint dimx, uint dimy, uint dimz, uint rx,
                         uint ry, uint rz, UMW_INOUT int rem[3], UMW_INOUT int exits[3], UMW_INOUT uint phys[3],
                         UMW_INOUT umw_i64 e[3], UMW_INOUT umw_i64 s[3]) {
  while (true) {
    const int inside = umw_ray_inside(cur[0], cur[1], cur[2], step[0], step[1], step[2], dimx, dimy, dimz);
    if (inside > 0) break;
    const int a = inside < 0 ? -1 : umw_ray_next(num, den, left);
    if (a < 0) return 0; /* left the ROI, or the end voxel lies outside */
    cur[a] += step[a];
    num[a] += UMW_I64(UMW_RAY_ONE);
    left[a] -= 1;
  }
  uint dim[3];
  uint ring[3];
  dim[0] = dimx; dim[1] = dimy; dim[2] = dimz;
  ring[0] = rx; ring[1] = ry; ring[2] = rz;
  for (int a = 0; a < 3; ++a) {
    const int to_exit = step[a] > 0 ? UMW_INT(dim[a]) - cur[a] : cur[a] + 1;
    exits[a] = (step[a] != 0 && left[a] >= to_exit) ? 1 : 0;
    rem[a] = exits[a] != 0 ? to_exit : left[a];
    phys[a] = umw_grid_wrap(UMW_UINT(cur[a]), ring[a], dim[a]);
    s[a] = den[a] * UMW_I64(UMW_RAY_ONE);
  }
  e[0] = num[0] * den[1] - num[1] * den[0];
  e[1] = num[0] * den[2] - num[2] * den[0];
  e[2] = num[1] * den[2] - num[2] * den[1];
  return 1;
}

/* One step of the entered walk; phys is the current voxel. Returns 2: it is
 * the end voxel (the walk is over); 1: it is passed and the walk goes on;
 * 0: it is passed and the walk then leaves the ROI (over). */
UMW_FN int umw_ray_advance(UMW_INOUT int rem[3], UMW_INOUT int exits[3], UMW_INOUT uint phys[3], UMW_INOUT int step[3],
                           UMW_INOUT umw_i64 e[3], UMW_INOUT umw_i64 s[3], uint dimx, uint dimy, uint dimz) {
  const bool a0 = rem[0] > 0;
  const bool a1 = rem[1] > 0;
  const bool a2 = rem[2] > 0;
  if (!(a0 || a1 || a2)) return 2;
  const bool y_first = a1 && (!a2 || e[2] < UMW_I64(0)); /* ties: z */
  const bool x_first = a0 && (!(y_first || a2) || (y_first ? e[0] : e[1]) < UMW_I64(0));
  const int a = x_first ? 0 : (y_first ? 1 : 2);
  rem[a] -= 1;
  if (rem[a] == 0 && exits[a] != 0) return 0;
  /* all-ones masks instead of branches on a (selects, not mispredictions) */
  const umw_i64 m0 = -UMW_I64(a == 0);
  const umw_i64 m1 = -UMW_I64(a == 1);
  const umw_i64 m2 = -UMW_I64(a == 2);
  e[0] += (s[1] & m0) - (s[0] & m1);
  e[1] += (s[2] & m0) - (s[0] & m2);
  e[2] += (s[2] & m1) - (s[1] & m2);
  const uint dim = a == 0 ? dimx : (a == 1 ? dimy : dimz);
  uint ph = phys[a] + UMW_UINT(step[a]);
  ph = ph == dim ? 0u : ph;
  ph = ph == 0xffffffffu ? dim - 1u : ph;
  phys[a] = ph;
  return 1;
}

/* Per-scan log-odds update of one voxel (OctoMap's updateNodeLogOdds): add,
 * then clamp to [l_min, l_max]. */
UMW_FN float umw_scan_logodds(float l, bool occupied, float l_occ, float l_free, float l_min, float l_max) {
  const float v = l + (occupied ? l_occ : l_free);
  return v < l_min ? l_min : (v > l_max ? l_max : v);
}

/* Storage index of ROI voxel v (0 <= v < dim) with ring offsets r. */
UMW_FN uint umw_ray_index(int vx, int vy, int vz, uint dimx, uint dimy, uint dimz, uint rx, uint ry, uint rz,
                          uint bz_shift) {
  return umw_grid_index(umw_grid_wrap(UMW_UINT(vx), rx, dimx), umw_grid_wrap(UMW_UINT(vy), ry, dimy),
                        umw_grid_wrap(UMW_UINT(vz), rz, dimz), umw_grid_bricks(dimx), umw_grid_bricks(dimy),
                        bz_shift);
}

#if defined(__cplusplus) || defined(__OPENCL_VERSION__)
/* ---- parameter layouts (the GLSL shaders mirror them) ------------------
 * One item per ray (ray_count, ray_mark, ray_visits) or point (point_count).
 * dim_ring: dims | ring << 16 per axis (dims <= 16384). pts_off / org_off:
 * element offsets of the [n, 3] points and the [n, 3] or [1, 3] origins.
 * a_off, b_off, c_off by entry:
 *   ray_count   hits, passes, -
 *   ray_mark    marks, touched, touched capacity (c_off), extra = 2 * scan
 *   ray_visits  visits [n, max_visits, 3], info [n, 2], -, extra = max_visits
 *   point_count hits, -, - */
typedef struct RayParams {
  uint base, items;
  float min_x, min_y, min_z, inv_res;
  uint dim_ring_x, dim_ring_y, dim_ring_z;
  uint pts_off, org_off;
  uint r_min, r_max, flags;
  uint a_off, b_off, c_off, stats_off, extra;
} RayParams;
/* scan_logodds: a grid-stride loop of `items` invocations (at most
 * UMW_LOGODDS_ITEMS) over the touched list (full = 0: its first
 * min(stats[TOUCHED], touched_cap) slots) or over the storage elements
 * (full = 1: `size` of them), so that the pass that has nothing to do costs
 * `items` early returns rather than one per slot; see docs/RAYCAST.md. */
#define UMW_LOGODDS_ITEMS 65536u
typedef struct ScanLogoddsParams {
  uint base, items, full, scan2;
  uint marks_off, touched_off, stats_off, logodds_off, touched_cap;
  float l_occ, l_free, l_min, l_max;
  uint size;
} ScanLogoddsParams;
#endif

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_RAYCAST_H */
