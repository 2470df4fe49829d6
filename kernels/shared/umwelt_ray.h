/* umwelt dense grids and exact ray traversal, shared by OpenCL C, GLSL and C++.
 *
 * Include after umwelt_abi.h. GLSL users must enable
 * GL_EXT_shader_explicit_arithmetic_types_int64 before including it (the
 * traversal needs 64-bit integer products; the Vulkan backend enables
 * shaderInt64 where the device has it). The rules written here are the ones
 * docs/RAYCAST.md states; the three backends call these same functions, so
 * they visit exactly the same voxels.
 *
 * ---- Grid storage ---------------------------------------------------------
 * A dense grid covers an axis-aligned region of interest (ROI) of dim voxels
 * per axis. ROI voxel v (0 <= v < dim) is stored at physical coordinate
 * p = (v + ring) mod dim: scrolling the ROI by whole voxels changes `ring`
 * (and clears the voxels that left), never moves the kept data. Storage is
 * brick-major: bricks of 8 x 8 x 8 voxels (8 x 8 x 1 for 2-D grids, bz_shift 0),
 * bricks in x-fastest order, voxels in a brick x-fastest, so a ray stays in
 * one 2 KiB brick per channel for several steps.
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

#if defined(__OPENCL_VERSION__)
#define umw_i64 long
#define UMW_I64(x) ((long)(x))
#define UMW_INOUT
#define UMW_FLOOR(x) floor(x)
#elif defined(__cplusplus)
namespace umwelt::abi {
typedef std::int64_t umw_i64;
#define UMW_I64(x) (static_cast<std::int64_t>(x))
#define UMW_INOUT
#define UMW_FLOOR(x) std::floor(x)
#else /* GLSL */
#define umw_i64 int64_t
#define UMW_I64(x) int64_t(x)
#define UMW_INOUT inout
#define UMW_FLOOR(x) floor(x)
#endif

#define UMW_RAY_FRAC_BITS 15
#define UMW_RAY_ONE 32768             /* 2^15: one voxel in fixed point */
#define UMW_RAY_LIMIT 16384.0f        /* |grid coordinate| must be below this (voxels) */

/* ---- grid storage ---------------------------------------------------- */
#define UMW_BRICK_SHIFT 3u
#define UMW_BRICK_MASK 7u

/* Bricks along an axis of `dim` voxels. */
UMW_FN uint umw_grid_bricks(uint dim) { return (dim + UMW_BRICK_MASK) >> UMW_BRICK_SHIFT; }

/* Storage index of physical coordinate p (already ring-shifted). nbx, nby:
 * bricks along x and y; bz_shift: 3 for 3-D grids, 0 for 2-D grids (pz = 0). */
UMW_FN uint umw_grid_index(uint px, uint py, uint pz, uint nbx, uint nby, uint bz_shift) {
  const uint bx = px >> UMW_BRICK_SHIFT, by = py >> UMW_BRICK_SHIFT, bz = pz >> bz_shift;
  const uint brick = (bz * nby + by) * nbx + bx;
  const uint zmask = (1u << bz_shift) - 1u;
  const uint inner = (((pz & zmask) << UMW_BRICK_SHIFT) | (py & UMW_BRICK_MASK)) << UMW_BRICK_SHIFT | (px & UMW_BRICK_MASK);
  return (brick << (UMW_BRICK_SHIFT + UMW_BRICK_SHIFT + bz_shift)) | inner;
}

/* Physical coordinate of ROI coordinate v (0 <= v < dim) with ring offset r (0 <= r < dim). */
UMW_FN uint umw_grid_wrap(uint v, uint r, uint dim) {
  const uint p = v + r;
  return p >= dim ? p - dim : p;
}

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

/* ---- traversal --------------------------------------------------------- */
/* Walk state per axis (arrays of 3: x, y, z):
 *   cur  voxel the walk is in (may lie outside the ROI before entry)
 *   num  numerator of the next boundary crossing, t = num / den (>= 0)
 *   den  |q1 - q0| (0: the axis never steps)
 *   step +1 / -1 / 0
 *   left steps still to take on the axis
 *
 * umw_ray_setup: q0 start, q1 end (fixed point), dim the ROI size in voxels.
 * The ray is clipped to the ROI: a start outside it moves to where the ray
 * enters (exactly: t_in is the largest slab-entry parameter, the start voxel
 * is floor of the point at t_in). Returns 0 when the ray lies entirely
 * outside the ROI (nothing to visit), else 1. */
UMW_FN int umw_ray_setup(umw_i64 q0x, umw_i64 q0y, umw_i64 q0z, umw_i64 q1x, umw_i64 q1y, umw_i64 q1z,
                         uint dimx, uint dimy, uint dimz, UMW_INOUT int cur[3], UMW_INOUT umw_i64 num[3],
                         UMW_INOUT umw_i64 den[3], UMW_INOUT int step[3], UMW_INOUT int left[3]) {
  umw_i64 q0[3];
  umw_i64 q1[3];
  umw_i64 lim[3];
  q0[0] = q0x; q0[1] = q0y; q0[2] = q0z;
  q1[0] = q1x; q1[1] = q1y; q1[2] = q1z;
  lim[0] = UMW_I64(dimx) * UMW_I64(UMW_RAY_ONE);
  lim[1] = UMW_I64(dimy) * UMW_I64(UMW_RAY_ONE);
  lim[2] = UMW_I64(dimz) * UMW_I64(UMW_RAY_ONE);
  /* Entry parameter t_in = tn / td (0 when the start is inside every slab). */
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

/* End point of a ray cut at max range: q0 + d * r / |d| (fixed point, r the
 * range in fixed-point voxel units), per axis. len = umw_isqrt(|d|^2). */
UMW_FN umw_i64 umw_ray_cut(umw_i64 q0, umw_i64 q1, umw_i64 r, umw_i64 len) {
  const umw_i64 d = q1 - q0;
  return q0 + (d >= UMW_I64(0) ? umw_floordiv(d * r, len) : -umw_floordiv(-d * r, len));
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_RAY_H */
