/* umwelt raycast family: the per-ray steps every backend shares (OpenCL C,
 * GLSL, C++). Contract: docs/RAYCAST.md.
 *
 * A ray runs from its origin to its point. umw_ray_prepare quantizes both
 * ends, drops bad rays (flags below) and cuts rays longer than the maximum
 * range; the walker of umwelt_ray.h (umw_ray_begin / umw_ray_step) clips the
 * rest to the ROI and yields its voxels in order: every one but the end voxel
 * is a PASS, the end voxel (if inside the ROI) the HIT candidate. */
#ifndef UMWELT_RAYCAST_H
#define UMWELT_RAYCAST_H
#include "umwelt_ray.h"

#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* Per-ray outcome flags (ray_visits writes them; stats[k + 1] counts bit k
 * for k = 0..5): UMW_RAY_NONFINITE .. UMW_RAY_CUT of umw_ray_prepare
 * (umwelt_ray.h), then: */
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
#define UMW_RAYF_STATS 8u       /* ray_mark: also count stats[0..8] */

/* Per-scan log-odds update of one voxel (OctoMap's updateNodeLogOdds): add,
 * then clamp to [l_min, l_max]. */
UMW_FN float umw_scan_logodds(float l, bool occupied, float l_occ, float l_free, float l_min, float l_max) {
  const float v = l + (occupied ? l_occ : l_free);
  return v < l_min ? l_min : (v > l_max ? l_max : v);
}

/* ---- parameter layouts ----------------------------------------------------
 * One item per ray (ray_count, ray_mark, ray_visits) or point (point_count).
 * roi_x..z, inv_res: the ROI's low corner and 1 / resolution; grid_x..z: the
 * geometry (umwelt_grid.h). pts_off / org_off: element offsets of the [n, 3]
 * points and the [n, 3] or [1, 3] origins. a_off, b_off, c_off by entry:
 *   ray_count   hits, passes, -
 *   ray_mark    marks, touched, touched capacity (c_off), extra = 2 * scan
 *   ray_visits  visits [n, max_visits, 3], info [n, 2], -, extra = max_visits
 *   point_count hits, -, - */
#define UMW_FIELDS_RayParams(U, I, F)                                                                      \
  U(base) U(items) F(roi_x) F(roi_y) F(roi_z) F(inv_res) UMW_GRID_FIELDS(U) U(pts_off) U(org_off) U(r_min) \
  U(r_max) U(flags) U(a_off) U(b_off) U(c_off) U(stats_off) U(extra)
UMW_PARAMS(RayParams)
/* scan_logodds: a grid-stride loop of `items` invocations (at most
 * UMW_LOGODDS_ITEMS) over the touched list (full = 0: its first
 * min(stats[TOUCHED], touched_cap) slots) or over the storage elements
 * (full = 1: `size` of them), so that the pass that has nothing to do costs
 * `items` early returns rather than one per slot; see docs/RAYCAST.md. */
#define UMW_LOGODDS_ITEMS 65536u
#define UMW_FIELDS_ScanLogoddsParams(U, I, F)                                                              \
  U(base) U(items) U(full) U(scan2) U(marks_off) U(touched_off) U(stats_off) U(logodds_off) U(touched_cap) \
  F(l_occ) F(l_free) F(l_min) F(l_max) U(size)
UMW_PARAMS(ScanLogoddsParams)

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_RAYCAST_H */
