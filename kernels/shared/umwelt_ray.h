/* umwelt dense grids and exact ray traversal, shared by OpenCL C, GLSL and C++.
 *
 * GLSL users must enable
 * GL_EXT_shader_explicit_arithmetic_types_int64 before including it (the
 * traversal needs 64-bit integer products; the Vulkan backend enables
 * shaderInt64 where the device has it). The rules written here are the ones
 * docs/RAYCAST.md states; the three backends call these same functions, so
 * they visit exactly the same voxels.
 *
 * Grid storage and the grid geometry encoding: umwelt_grid.h.
 *
 * ---- Fixed-point traversal ------------------------------------------------
 * A world coordinate becomes a grid coordinate g = (p - roi_min) * inv_res
 * (one subtraction and one multiplication, each correctly rounded in C++,
 * OpenCL C and Vulkan, and not contractible into an FMA: bit-identical
 * everywhere), then fixed point q = floor(g * 2^15) (exact). Endpoints with
 * |g| >= 2^14 voxels, NaN or Inf are refused. Then every decision is integer
 * arithmetic on q: |q| < 2^29, |d| = |q1 - q0| < 2^30, products < 2^61.
 *
 * Voxel of a point: floor(q / 2^15) per axis (a point on a boundary belongs
 * to the voxel above it, as OctoMap's coordToKey). The walk goes from the
 * start voxel to the end voxel one axis at a time (6-connected), taking the
 * axis whose next boundary crossing t = num / den comes first, compared
 * exactly by cross-multiplication; on a tie z steps first, then y, then x.
 * Each axis takes exactly |end - start| steps, so the walk always ends in the
 * end voxel.
 */
#ifndef UMWELT_RAY_H
#define UMWELT_RAY_H
#include "umwelt_grid.h"

#if defined(__OPENCL_VERSION__)
#define umw_i64 long
#define UMW_I64(x) ((long)(x))
#define UMW_INOUT
#define UMW_FLOOR(x) floor(x)
#define UMW_ISINF(x) isinf(x)
#elif defined(__cplusplus)
namespace umwelt::abi {
typedef std::int64_t umw_i64;
#define UMW_I64(x) (static_cast<std::int64_t>(x))
#define UMW_INOUT
#define UMW_FLOOR(x) std::floor(x)
#define UMW_ISINF(x) std::isinf(x)
#else /* GLSL */
#define umw_i64 int64_t
#define UMW_I64(x) int64_t(x)
#define UMW_INOUT inout
#define UMW_FLOOR(x) floor(x)
#define UMW_ISINF(x) isinf(x)
#endif

#define UMW_RAY_FRAC_BITS 15
#define UMW_RAY_ONE 32768             /* 2^15: one voxel in fixed point */
#define UMW_RAY_LIMIT 16384.0f        /* |grid coordinate| must be below this (voxels) */

/* ---- fixed point ----------------------------------------------------- */
/* Grid coordinate of world coordinate w on one axis (voxel units). */
UMW_FN float umw_ray_grid(float w, float roi_min, float inv_res) { return (w - roi_min) * inv_res; }

/* True for a grid coordinate the traversal accepts (false for NaN and Inf). */
UMW_FN bool umw_ray_coord_ok(float g) { return g > -UMW_RAY_LIMIT && g < UMW_RAY_LIMIT; }

/* Fixed-point value of an accepted grid coordinate (exact). */
UMW_FN umw_i64 umw_ray_fixed(float g) { return UMW_I64(UMW_FLOOR(g * 32768.0f)); }

/* floor(a / b) for b > 0, with divisions of non-negative values only (GLSL
 * leaves signed division of negative operands loosely specified). */
UMW_FN umw_i64 umw_floordiv(umw_i64 a, umw_i64 b) {
  if (a >= UMW_I64(0)) return a / b;
  return -((-a + b - UMW_I64(1)) / b);
}

/* Voxel of a fixed-point coordinate. */
UMW_FN int umw_ray_voxel(umw_i64 q) { return UMW_INT(umw_floordiv(q, UMW_I64(UMW_RAY_ONE))); }

/* floor(sqrt(n)) for 0 <= n < 2^62, exactly: a float estimate refined by
 * integer Newton steps and fixed up by at most a few unit steps. */
UMW_FN umw_i64 umw_isqrt(umw_i64 n) {
  if (n <= UMW_I64(0)) return UMW_I64(0);
  umw_i64 r = UMW_I64(UMW_SQRT(UMW_FLOAT(n)));
  if (r < UMW_I64(1)) r = UMW_I64(1);
  for (int k = 0; k < 3; ++k) r = (r + n / r) >> 1;
  while (r * r > n) r -= UMW_I64(1);
  while ((r + UMW_I64(1)) * (r + UMW_I64(1)) <= n) r += UMW_I64(1);
  return r;
}

/* ---- the ray walker -----------------------------------------------------
 * One walker for every walk (ray_count, ray_mark, ray_visits, elevation_rays),
 * in the manner of OpenVDB's DDA: init (umw_ray_begin: clip to the ROI and take
 * the steps before the ray enters it), step (umw_ray_step), the current voxel
 * (phys, umw_ray_cell, umw_ray_roi) and the walk parameter t, 0 at q0 and 1 at
 * q1, as exact fractions n / d: where the walk enters the ROI (t_in) and the
 * boundary crossing of the last step (umw_ray_crossing_num / _den).
 *
 * umw_ray_setup and the per-step helpers umw_ray_inside / umw_ray_next are the
 * general walk that the walker runs up to the ROI entry; inside the ROI it
 * keeps, instead of the products of umw_ray_next, per axis rem (steps it still
 * takes inside the ROI), exits (1 when its last step leaves the ROI), phys (the
 * wrapped physical coordinate) and the exact differences e = {e01, e02, e12},
 * e_ij = num_i * den_j - num_j * den_i (|e| < 2^62), which change by
 * s_j = den_j * ONE per step: e_ij < 0 exactly when umw_ray_next would
 * prefer i to j. Identical decisions, a few operations per step. */

/* Walk state per axis (arrays of 3: x, y, z) of the general walk:
 *   cur  voxel the walk is in (may lie outside the ROI before entry)
 *   num  numerator of the next boundary crossing, t = num / den (>= 0)
 *   den  |q1 - q0| (0: the axis never steps)
 *   step +1 / -1 / 0
 *   left steps still to take on the axis
 *
 * umw_ray_setup: q0 start, q1 end (fixed point), dim the ROI size in voxels.
 * The ray is clipped to the ROI: a start outside it moves to where the ray
 * enters (exactly: t_in = t[0] / t[1] is the largest slab-entry parameter, 0
 * when the start is inside every slab; the start voxel is floor of the point
 * at t_in). Returns 0 when the ray lies entirely outside the ROI (nothing to
 * visit), else 1. */
UMW_FN int umw_ray_setup(umw_i64 q0x, umw_i64 q0y, umw_i64 q0z, umw_i64 q1x, umw_i64 q1y, umw_i64 q1z,
                         uint dimx, uint dimy, uint dimz, UMW_INOUT int cur[3], UMW_INOUT umw_i64 num[3],
                         UMW_INOUT umw_i64 den[3], UMW_INOUT int step[3], UMW_INOUT int left[3],
                         UMW_INOUT umw_i64 t[2]) {
  umw_i64 q0[3];
  umw_i64 q1[3];
  umw_i64 lim[3];
  q0[0] = q0x; q0[1] = q0y; q0[2] = q0z;
  q1[0] = q1x; q1[1] = q1y; q1[2] = q1z;
  lim[0] = UMW_I64(dimx) * UMW_I64(UMW_RAY_ONE);
  lim[1] = UMW_I64(dimy) * UMW_I64(UMW_RAY_ONE);
  lim[2] = UMW_I64(dimz) * UMW_I64(UMW_RAY_ONE);
  umw_i64 tn = UMW_I64(0);
  umw_i64 td = UMW_I64(1);
  for (int i = 0; i < 3; ++i) {
    const umw_i64 d = q1[i] - q0[i];
    step[i] = d > UMW_I64(0) ? 1 : (d < UMW_I64(0) ? -1 : 0);
    den[i] = d < UMW_I64(0) ? -d : d;
    umw_i64 n = UMW_I64(-1); /* slab-entry numerator on this axis, -1: inside the slab */
    if (q0[i] < UMW_I64(0)) {
      if (step[i] <= 0) return 0; /* outside and not moving in */
      n = -q0[i];
    } else if (q0[i] >= lim[i]) {
      if (step[i] >= 0) return 0;
      n = q0[i] - lim[i];
    }
    if (n >= UMW_I64(0) && n * td > tn * den[i]) {
      tn = n;
      td = den[i];
    }
  }
  t[0] = tn;
  t[1] = td;
  for (int i = 0; i < 3; ++i) {
    /* floor of the coordinate at t_in: (q0 * td + tn * d) / (td * ONE) */
    const umw_i64 d = q1[i] - q0[i];
    cur[i] = UMW_INT(umw_floordiv(q0[i] * td + tn * d, td * UMW_I64(UMW_RAY_ONE)));
    const int end = umw_ray_voxel(q1[i]);
    left[i] = step[i] > 0 ? end - cur[i] : cur[i] - end;
    if (left[i] < 0) return 0; /* the ray ends before it reaches the ROI */
    if (step[i] > 0)
      num[i] = UMW_I64(cur[i] + 1) * UMW_I64(UMW_RAY_ONE) - q0[i];
    else if (step[i] < 0)
      num[i] = q0[i] - UMW_I64(cur[i]) * UMW_I64(UMW_RAY_ONE);
    else
      num[i] = UMW_I64(0);
  }
  return 1;
}

/* 1 while cur lies inside the ROI; 0 inside-pending (before entry on some
 * axis, still moving in); -1 when the walk has left the ROI for good.
 * Written without loops, as umw_ray_next: llvmpipe (lavapipe) ends an
 * invocation's loops after 65535 iterations in all, so a walk's per-step
 * helpers must not spend iterations of their own. */
UMW_FN int umw_ray_inside(int cx, int cy, int cz, int sx, int sy, int sz, uint dimx, uint dimy, uint dimz) {
  int state = 1;
  if (cx < 0) {
    if (sx <= 0) return -1;
    state = 0;
  } else if (cx >= UMW_INT(dimx)) {
    if (sx >= 0) return -1;
    state = 0;
  }
  if (cy < 0) {
    if (sy <= 0) return -1;
    state = 0;
  } else if (cy >= UMW_INT(dimy)) {
    if (sy >= 0) return -1;
    state = 0;
  }
  if (cz < 0) {
    if (sz <= 0) return -1;
    state = 0;
  } else if (cz >= UMW_INT(dimz)) {
    if (sz >= 0) return -1;
    state = 0;
  }
  return state;
}

/* The axis to step next (crossing first; ties: z, then y, then x), or -1 when
 * every axis is done (cur is the end voxel). */
UMW_FN int umw_ray_next(umw_i64 num[3], umw_i64 den[3], int left[3]) {
  int best = -1;
  if (left[2] > 0) best = 2;
  if (left[1] > 0 && (best < 0 || num[1] * den[best] < num[best] * den[1])) best = 1;
  if (left[0] > 0 && (best < 0 || num[0] * den[best] < num[best] * den[0])) best = 0;
  return best;
}

/* The walker's state. C and OpenCL C pass it by pointer, GLSL as inout. */
#if defined(__cplusplus) || defined(__OPENCL_VERSION__)
typedef struct UmwRay {
#else
struct UmwRay {
#endif
  int step[3];    /* +1 / -1 / 0 */
  int rem[3];     /* steps the axis still takes inside the ROI */
  int exits[3];   /* 1 when the axis' last step leaves the ROI */
  uint phys[3];   /* physical (ring-shifted) coordinate of the current voxel */
  umw_i64 e[3];   /* e01, e02, e12 */
  umw_i64 s[3];   /* den * ONE */
  umw_i64 num[3]; /* numerator of the first crossing inside the ROI */
  umw_i64 den[3]; /* |q1 - q0| */
  int rem0[3];    /* rem at entry */
  umw_i64 t_in[2]; /* entry parameter t_in[0] / t_in[1] */
  int axis;       /* the axis of the last step */
#if defined(__cplusplus) || defined(__OPENCL_VERSION__)
} UmwRay;
#define UMW_RAY_REF UmwRay*
#define UMW_RAY(r) (*(r))
#define UMW_RAY_ADDR(r) (&(r))
#else
};
#define UMW_RAY_REF inout UmwRay
#define UMW_RAY(r) (r)
#define UMW_RAY_ADDR(r) (r)
#endif

/* Init: the walk of q0 -> q1 (fixed point) through the ROI of dim voxels with
 * ring offsets r. Returns 1 when the walk visits a ROI voxel (the current
 * voxel is the first), 0 when it visits none (missed). */
UMW_FN int umw_ray_begin(UMW_RAY_REF ray, umw_i64 q0x, umw_i64 q0y, umw_i64 q0z, umw_i64 q1x, umw_i64 q1y,
                         umw_i64 q1z, uint dimx, uint dimy, uint dimz, uint rx, uint ry, uint rz) {
  int cur[3];
  umw_i64 num[3];
  int left[3];
  if (umw_ray_setup(q0x, q0y, q0z, q1x, q1y, q1z, dimx, dimy, dimz, cur, num, UMW_RAY(ray).den, UMW_RAY(ray).step,
                    left, UMW_RAY(ray).t_in) == 0)
    return 0;
  while (true) { /* the steps before the walk is inside the ROI */
    const int inside = umw_ray_inside(cur[0], cur[1], cur[2], UMW_RAY(ray).step[0], UMW_RAY(ray).step[1],
                                      UMW_RAY(ray).step[2], dimx, dimy, dimz);
    if (inside > 0) break;
    const int a = inside < 0 ? -1 : umw_ray_next(num, UMW_RAY(ray).den, left);
    if (a < 0) return 0; /* left the ROI, or the end voxel lies outside */
    cur[a] += UMW_RAY(ray).step[a];
    num[a] += UMW_I64(UMW_RAY_ONE);
    left[a] -= 1;
  }
  uint dim[3];
  uint ring[3];
  dim[0] = dimx; dim[1] = dimy; dim[2] = dimz;
  ring[0] = rx; ring[1] = ry; ring[2] = rz;
  for (int a = 0; a < 3; ++a) {
    const int st = UMW_RAY(ray).step[a];
    const int to_exit = st > 0 ? UMW_INT(dim[a]) - cur[a] : cur[a] + 1;
    UMW_RAY(ray).exits[a] = (st != 0 && left[a] >= to_exit) ? 1 : 0;
    UMW_RAY(ray).rem[a] = UMW_RAY(ray).exits[a] != 0 ? to_exit : left[a];
    UMW_RAY(ray).rem0[a] = UMW_RAY(ray).rem[a];
    UMW_RAY(ray).phys[a] = umw_grid_wrap(UMW_UINT(cur[a]), ring[a], dim[a]);
    UMW_RAY(ray).s[a] = UMW_RAY(ray).den[a] * UMW_I64(UMW_RAY_ONE);
    UMW_RAY(ray).num[a] = num[a];
  }
  UMW_RAY(ray).e[0] = num[0] * UMW_RAY(ray).den[1] - num[1] * UMW_RAY(ray).den[0];
  UMW_RAY(ray).e[1] = num[0] * UMW_RAY(ray).den[2] - num[2] * UMW_RAY(ray).den[0];
  UMW_RAY(ray).e[2] = num[1] * UMW_RAY(ray).den[2] - num[2] * UMW_RAY(ray).den[1];
  UMW_RAY(ray).axis = -1;
  return 1;
}

/* Step: leaves the current voxel. Returns 2: it is the end voxel (the walk is
 * over, no step taken); 1: it is passed and the walk goes on in the next
 * voxel; 0: it is passed and the walk then leaves the ROI (over). */
UMW_FN int umw_ray_step(UMW_RAY_REF ray, uint dimx, uint dimy, uint dimz) {
  const bool a0 = UMW_RAY(ray).rem[0] > 0;
  const bool a1 = UMW_RAY(ray).rem[1] > 0;
  const bool a2 = UMW_RAY(ray).rem[2] > 0;
  if (!(a0 || a1 || a2)) return 2;
  const bool y_first = a1 && (!a2 || UMW_RAY(ray).e[2] < UMW_I64(0)); /* ties: z */
  const bool x_first = a0 && (!(y_first || a2) || (y_first ? UMW_RAY(ray).e[0] : UMW_RAY(ray).e[1]) < UMW_I64(0));
  const int a = x_first ? 0 : (y_first ? 1 : 2);
  UMW_RAY(ray).axis = a;
  UMW_RAY(ray).rem[a] -= 1;
  if (UMW_RAY(ray).rem[a] == 0 && UMW_RAY(ray).exits[a] != 0) return 0;
  /* all-ones masks instead of branches on a (selects, not mispredictions) */
  const umw_i64 m0 = -UMW_I64(a == 0);
  const umw_i64 m1 = -UMW_I64(a == 1);
  const umw_i64 m2 = -UMW_I64(a == 2);
  UMW_RAY(ray).e[0] += (UMW_RAY(ray).s[1] & m0) - (UMW_RAY(ray).s[0] & m1);
  UMW_RAY(ray).e[1] += (UMW_RAY(ray).s[2] & m0) - (UMW_RAY(ray).s[0] & m2);
  UMW_RAY(ray).e[2] += (UMW_RAY(ray).s[2] & m1) - (UMW_RAY(ray).s[1] & m2);
  const uint dim = a == 0 ? dimx : (a == 1 ? dimy : dimz);
  uint ph = UMW_RAY(ray).phys[a] + UMW_UINT(UMW_RAY(ray).step[a]);
  ph = ph == dim ? 0u : ph;
  ph = ph == 0xffffffffu ? dim - 1u : ph;
  UMW_RAY(ray).phys[a] = ph;
  return 1;
}

/* Current voxel: its storage index (nbx, nby, bz_shift as umw_grid_index). */
UMW_FN uint umw_ray_cell(UMW_RAY_REF ray, uint nbx, uint nby, uint bz_shift) {
  return umw_grid_index(UMW_RAY(ray).phys[0], UMW_RAY(ray).phys[1], UMW_RAY(ray).phys[2], nbx, nby, bz_shift);
}

/* Current voxel: its ROI coordinate on axis a (dim, ring of that axis). */
UMW_FN int umw_ray_roi(UMW_RAY_REF ray, int a, uint dim, uint ring) {
  const uint ph = UMW_RAY(ray).phys[a];
  return UMW_INT(ph >= ring ? ph - ring : ph + dim - ring);
}

/* Parameter of the boundary crossing of the last step (after umw_ray_step
 * returned 0 or 1): numerator and denominator. */
UMW_FN umw_i64 umw_ray_crossing_num(UMW_RAY_REF ray) {
  const int a = UMW_RAY(ray).axis;
  return UMW_RAY(ray).num[a] +
         UMW_I64(UMW_RAY(ray).rem0[a] - UMW_RAY(ray).rem[a] - 1) * UMW_I64(UMW_RAY_ONE);
}
UMW_FN umw_i64 umw_ray_crossing_den(UMW_RAY_REF ray) { return UMW_RAY(ray).den[UMW_RAY(ray).axis]; }

/* Fixed-point coordinate at parameter n / d on an axis from q0 with q1 - q0 = dq. */
UMW_FN umw_i64 umw_ray_at(umw_i64 q0, umw_i64 dq, umw_i64 n, umw_i64 d) { return q0 + umw_floordiv(n * dq, d); }

/* End point of a ray cut at max range: q0 + d * r / |d| (fixed point, r the
 * range in fixed-point voxel units), per axis. len = umw_isqrt(|d|^2). */
UMW_FN umw_i64 umw_ray_cut(umw_i64 q0, umw_i64 q1, umw_i64 r, umw_i64 len) {
  const umw_i64 d = q1 - q0;
  return q0 + (d >= UMW_I64(0) ? umw_floordiv(d * r, len) : -umw_floordiv(-d * r, len));
}

/* ---- ray preparation (every walk) ---------------------------------------- */
/* The outcome of umw_ray_prepare. At most one of the four drop reasons is
 * set, in this order. */
#define UMW_RAY_NONFINITE 1u  /* a coordinate is NaN or Inf */
#define UMW_RAY_FAR 2u        /* an end lies 2^14 voxels or more from roi_min */
#define UMW_RAY_ZERO 4u       /* origin and point quantize to the same fixed-point position */
#define UMW_RAY_SHORT 8u      /* shorter than the minimum range */
#define UMW_RAY_DROPPED 15u
#define UMW_RAY_CUT 16u       /* longer than the maximum range: walked to the cut point, no hit */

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

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_RAY_H */
