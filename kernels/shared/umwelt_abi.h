/* umwelt kernel ABI: op codes, parameter layouts and scalar math shared by
 * OpenCL C (kernels/NAME.cl), GLSL (shaders/NAME.comp) and the C++ runtime.
 *
 * One definition of each op's arithmetic keeps the three backends in step:
 * the CPU kernels call these same functions. Only scalar code that means the
 * same thing in all three languages belongs here (no pointers, no vectors).
 *
 * Parameter structs: every kernel's parameters start with `base` (first item of
 * this dispatch: the runtime splits dispatches larger than the device's group
 * count limit) and `items` (total items; invocations at or past it return).
 * Buffer offsets are in elements, added by the kernel. The C++ structs below
 * are the push-constant / kernel-argument layout; the GLSL shaders declare the
 * same fields in the same order after the buffer addresses.
 */
#ifndef UMWELT_ABI_H
#define UMWELT_ABI_H

#if defined(__OPENCL_VERSION__)
#define UMW_FN
#define UMW_ISNAN(x) isnan(x)
#define UMW_NEG_INF (-INFINITY)
#define UMW_SQRT(x) sqrt(x)
#elif defined(__cplusplus)
#include <bit>
#include <cmath>
#include <cstdint>
namespace umwelt::abi {
typedef std::uint32_t uint;
#define UMW_FN inline
#define UMW_ISNAN(x) std::isnan(x)
#define UMW_NEG_INF (-INFINITY)
#define UMW_SQRT(x) std::sqrt(x)
#else /* GLSL */
#define UMW_FN
#define UMW_ISNAN(x) isnan(x)
#define UMW_NEG_INF uintBitsToFloat(0xff800000u)
#define UMW_SQRT(x) sqrt(x)
#endif
#if defined(__OPENCL_VERSION__)
#define UMW_AS_FLOAT(x) as_float(x)
#elif defined(__cplusplus)
#define UMW_AS_FLOAT(x) std::bit_cast<float>(x)
#else
#define UMW_AS_FLOAT(x) uintBitsToFloat(x)
#endif
#if defined(__cplusplus)
#define UMW_EXP(x) std::exp(x)
#define UMW_LOG(x) std::log(x)
#else
#define UMW_EXP(x) exp(x)
#define UMW_LOG(x) log(x)
#endif

/* Conversions spelled so C, C++ and GLSL all accept them (GLSL has no casts). */
#if defined(__OPENCL_VERSION__) || defined(__cplusplus)
#define UMW_INT(x) ((int)(x))
#define UMW_UINT(x) ((uint)(x))
#define UMW_FLOAT(x) ((float)(x))
#else
#define UMW_INT(x) int(x)
#define UMW_UINT(x) uint(x)
#define UMW_FLOAT(x) float(x)
#endif

/* ---- element-wise ---------------------------------------------------- */
/* conv3d_tiled on the devices: a work item computes TILE_K output channels
 * times TILE_W neighbouring outputs along w. Host and device code both read
 * them (the host sizes the launch). TILE_W is the float16 lane count. */
#ifndef UMW_CONV3D_TILE_K
#define UMW_CONV3D_TILE_K 8
#endif
#define UMW_CONV3D_TILE_W 16

#define UMW_UNARY_IDENTITY 0u
#define UMW_UNARY_SCALE_SHIFT 1u /* alpha * x + beta */
#define UMW_UNARY_CLAMP 2u       /* clamp to [alpha, beta]; NaN stays NaN */
#define UMW_UNARY_RELU 3u        /* x < 0 ? 0 : x; NaN stays NaN */
#define UMW_UNARY_ABS 4u
#define UMW_UNARY_NEG 5u
#define UMW_UNARY_SQUARE 6u
#define UMW_UNARY_LEAKY_RELU 7u /* x >= 0 ? x : alpha * x; NaN stays NaN */
#define UMW_UNARY_RSQRT 8u      /* 1 / sqrt(x), x >= 0 (batch normalisation with run-time statistics) */
#define UMW_UNARY_COUNT 9u

#define UMW_BINARY_ADD 0u
#define UMW_BINARY_SUB 1u
#define UMW_BINARY_MUL 2u
#define UMW_BINARY_DIV 3u
#define UMW_BINARY_MAX 4u /* NaN in either operand gives NaN */
#define UMW_BINARY_MIN 5u
#define UMW_BINARY_PRELU 6u /* a >= 0 ? a : a * b (b: the slope); NaN stays NaN */
#define UMW_BINARY_COUNT 7u

/* Element-wise kernels see every operand as a 4-D strided view of the output
 * shape [d0, d1, d2, d3]; a broadcast dimension has stride 0. */
UMW_FN uint umw_offset4(uint i, uint d1, uint d2, uint d3, uint s0, uint s1, uint s2, uint s3) {
  uint c3 = i % d3;
  i = i / d3;
  uint c2 = i % d2;
  i = i / d2;
  uint c1 = i % d1;
  uint c0 = i / d1;
  return c0 * s0 + c1 * s1 + c2 * s2 + c3 * s3;
}

/* The same offset for a device work-item. When the whole launch lies in the
 * last dimension (the coalesced contiguous case) it needs no division; the test
 * depends only on parameters, so it is uniform and compilers hoist it out of
 * the work-item loop (PoCL) or keep warps coherent (GPUs). */
UMW_FN uint umw_item_offset(uint i, uint items, uint d1, uint d2, uint d3, uint s0, uint s1, uint s2, uint s3) {
  if (d1 == 1u && d2 == 1u && items <= d3) return i * s3;
  return umw_offset4(i, d1, d2, d3, s0, s1, s2, s3);
}

UMW_FN float umw_unary(uint op, float x, float alpha, float beta) {
  if (op == UMW_UNARY_SCALE_SHIFT) return alpha * x + beta;
  if (op == UMW_UNARY_CLAMP) return x < alpha ? alpha : (x > beta ? beta : x);
  if (op == UMW_UNARY_RELU) return x < 0.0f ? 0.0f : x;
  if (op == UMW_UNARY_ABS) return x < 0.0f ? -x : x;
  if (op == UMW_UNARY_NEG) return -x;
  if (op == UMW_UNARY_SQUARE) return x * x;
  if (op == UMW_UNARY_LEAKY_RELU) return x >= 0.0f ? x : alpha * x;
  if (op == UMW_UNARY_RSQRT) return 1.0f / UMW_SQRT(x);
  return x;
}

UMW_FN float umw_max_nan(float a, float b) { return (a > b || UMW_ISNAN(a)) ? a : b; }
UMW_FN float umw_min_nan(float a, float b) { return (a < b || UMW_ISNAN(a)) ? a : b; }

UMW_FN float umw_binary(uint op, float a, float b) {
  if (op == UMW_BINARY_ADD) return a + b;
  if (op == UMW_BINARY_SUB) return a - b;
  if (op == UMW_BINARY_MUL) return a * b;
  if (op == UMW_BINARY_DIV) return a / b;
  if (op == UMW_BINARY_MAX) return umw_max_nan(a, b);
  if (op == UMW_BINARY_PRELU) return a >= 0.0f ? a : a * b;
  return umw_min_nan(a, b);
}

/* ---- reductions -------------------------------------------------------- */
#define UMW_REDUCE_SUM 0u
#define UMW_REDUCE_MAX 1u    /* NaN propagates */
#define UMW_REDUCE_ARGMAX 2u /* first index of the maximum; a NaN counts as the maximum */
#define UMW_REDUCE_COUNT 3u

/* Elements each work-item folds before the work-group tree; a work-group of
 * WG items therefore reduces WG * UMW_REDUCE_ITEMS consecutive elements. */
#define UMW_REDUCE_ITEMS 16u

/* True when candidate (a, ia) should replace (b, ib) as the argmax. */
UMW_FN bool umw_argmax_better(float a, uint ia, float b, uint ib) {
  if (UMW_ISNAN(a)) return !UMW_ISNAN(b) || ia < ib;
  if (UMW_ISNAN(b)) return false;
  return a > b || (a == b && ia < ib);
}

/* Argmax candidates carry this index when they hold no element yet. */
#define UMW_NO_INDEX 0xffffffffu

/* True when candidate (a, ia) should replace the running (b, ib); either may be empty. */
UMW_FN bool umw_argmax_take(float a, uint ia, float b, uint ib) {
  if (ia == UMW_NO_INDEX) return false;
  return ib == UMW_NO_INDEX || umw_argmax_better(a, ia, b, ib);
}

/* ---- conv3d ------------------------------------------------------------ */
#define UMW_ACT_NONE 0u
#define UMW_ACT_RELU 1u
#define UMW_ACT_LEAKY_RELU 2u /* x < 0 ? slope * x : x */

UMW_FN float umw_activate(uint act, float x, float slope) {
  if (act == UMW_ACT_RELU) return x < 0.0f ? 0.0f : x;
  if (act == UMW_ACT_LEAKY_RELU) return x < 0.0f ? slope * x : x;
  return x;
}

/* Per-axis convolution geometry packed in one word: stride | pad << 8 | dilation << 16. */
UMW_FN uint umw_geo_stride(uint g) { return g & 255u; }
UMW_FN uint umw_geo_pad(uint g) { return (g >> 8) & 255u; }
UMW_FN uint umw_geo_dilation(uint g) { return g >> 16; }

/* ---- pool3d ------------------------------------------------------------ */
#define UMW_POOL_MAX 0u
#define UMW_POOL_AVG 1u             /* divide by the in-bounds taps */
#define UMW_POOL_AVG_INCLUDE_PAD 2u /* divide by the taps inside the padded input */

/* A window axis has n taps at start + k * dil (start may be negative, in the
 * leading padding). The taps inside [lo, hi) are k in [umw_tap_first, umw_tap_end). */
UMW_FN uint umw_tap_first(int start, uint dil, int lo) {
  return start >= lo ? 0u : UMW_UINT((lo - start + UMW_INT(dil) - 1) / UMW_INT(dil));
}
UMW_FN uint umw_tap_end(int start, uint n, uint dil, int hi) {
  if (start >= hi) return 0u;
  const uint e = UMW_UINT((hi - 1 - start) / UMW_INT(dil)) + 1u;
  return e < n ? e : n;
}
UMW_FN uint umw_tap_count(int start, uint n, uint dil, int lo, int hi) {
  const uint f = umw_tap_first(start, dil, lo), e = umw_tap_end(start, n, dil, hi);
  return e > f ? e - f : 0u;
}

/* ---- gemm ---------------------------------------------------------------
 * A work-group of WG items computes a TILE_M x TILE_N block of one output
 * matrix: its items form UMW_GEMM_TY rows of WG / UMW_GEMM_TY, and each item
 * holds RM x RN results in registers: rows ty + i*TY, columns RN*tx + j
 * (a float4 / vec4 per row, so RN is 4).
 * TILE_N follows the device's work-group size (-DUMW_WG / specialisation
 * constant 0); the launch has one work-group per tile per batch. */
#define UMW_GEMM_RM 8u
#define UMW_GEMM_RN 4u
#define UMW_GEMM_TY 8u
#define UMW_GEMM_BK 16u /* k-values staged in local memory per step */
#define UMW_GEMM_TILE_M (UMW_GEMM_TY * UMW_GEMM_RM)
#define UMW_GEMM_TILE_N(wg) ((wg) / UMW_GEMM_TY * UMW_GEMM_RN)
#define UMW_GEMM_TILES(m, n, wg) \
  ((((m) + UMW_GEMM_TILE_M - 1u) / UMW_GEMM_TILE_M) * (((n) + UMW_GEMM_TILE_N(wg) - 1u) / UMW_GEMM_TILE_N(wg)))

/* ---- softmax ----------------------------------------------------------- */
/* The last step of a softmax line with maximum m and s = sum exp(x - m):
 * exp(x - m) / s, or for log-softmax x - m - log(s). */
UMW_FN float umw_softmax_value(float x, float m, float s, uint log_out) {
  return log_out != 0u ? (x - m) - UMW_LOG(s) : UMW_EXP(x - m) / s;
}

/* ---- occupancy_input --------------------------------------------------- */
/* The network input of one voxel (thesis 4.3.1-4.3.2), from grid word a and
 * pass count b. binary_logodds: a is an f32 log-odds, clamped to [-4, 4].
 * density: hits h = a, passes p = b; (mu - 0.5) * 2 with mu = (1 + h) / (2 + h + p),
 * computed as the equal (h - p) / (h + p + 2), which does not cancel near mu = 0.5.
 * hit: (min(h, 1) - 0.5) * 2, i.e. 1 for a hit, else -1. */
#define UMW_OCC_BINARY_LOGODDS 0u
#define UMW_OCC_DENSITY 1u
#define UMW_OCC_HIT 2u

UMW_FN float umw_occupancy(uint model, uint a, uint b) {
  if (model == UMW_OCC_BINARY_LOGODDS) {
    const float l = UMW_AS_FLOAT(a);
    return l < -4.0f ? -4.0f : (l > 4.0f ? 4.0f : l); /* NaN stays NaN */
  }
  if (model == UMW_OCC_DENSITY) {
    const float h = UMW_FLOAT(a), p = UMW_FLOAT(b);
    return (h - p) / ((h + p) + 2.0f);
  }
  return a > 0u ? 1.0f : -1.0f;
}

#if defined(__cplusplus) || defined(__OPENCL_VERSION__)
/* ---- parameter layouts (C++ and OpenCL C; the GLSL shaders mirror them) - */
typedef struct FillParams {
  uint base, items, out_off, value_bits;
} FillParams;
typedef struct CopyParams {
  uint base, items, in_off, out_off;
} CopyParams;
/* unary and binary: out = f(a [, b]) over shape d0 x d1 x d2 x d3 */
typedef struct ElementwiseParams {
  uint base, items, op, d1, d2, d3;
  uint out_off, out_s0, out_s1, out_s2, out_s3;
  uint a_off, a_s0, a_s1, a_s2, a_s3;
  uint b_off, b_s0, b_s1, b_s2, b_s3;
  float alpha, beta;
} ElementwiseParams;
/* One pass of a whole-buffer reduction: work-group g folds elements
 * [g * WG * ITEMS, (g+1) * WG * ITEMS) of n into out_val[g] (and out_idx[g]).
 * has_idx: input indices come from in_idx (later passes of argmax). */
typedef struct ReduceBlocksParams {
  uint base, items, op, n, in_off, has_idx;
} ReduceBlocksParams;
/* Reduction along one axis of a strided [outer, len, inner] view into a
 * contiguous [outer, inner] output at out_off; one item per output element.
 * Only the output the op produces is written: out_idx for argmax, else out_val. */
typedef struct ReduceAxisParams {
  uint base, items, op, inner, len, in_off, s_outer, s_axis, s_inner, out_off;
} ReduceAxisParams;
/* grid[idx[i]] += (has_values ? values[i] : 1); idx >= grid_size is dropped
 * and counted in dropped[0]. */
typedef struct ScatterAddParams {
  uint base, items, idx_off, val_off, grid_off, grid_size, has_values, dropped_off;
} ScatterAddParams;
/* out[n,k,od,oh,ow] = act(bias[k] + sum over c, kd, kh, kw (in that order) of
 * in[n,c,id,ih,iw] * w[k,c,kd,kh,kw]), id = od*stride - pad + kd*dilation, zero
 * outside the input. NCDHW, contiguous; one item per output element. */
typedef struct Conv3dParams {
  uint base, items;
  uint channels, in_d, in_h, in_w;
  uint out_channels, k_d, k_h, k_w;
  uint out_d, out_h, out_w;
  uint geo_d, geo_h, geo_w;
  uint in_off, w_off, b_off, out_off;
  uint groups; /* channels and out_channels are totals, each divisible by groups */
  uint flags;  /* bit 0: has bias; bits 8..15: activation */
  float slope;
} Conv3dParams;
/* pool3d: out[nc, od, oh, ow] = max or mean over the window taps of
 * in[nc, id, ih, iw], id = od*stride - pad + kd*dilation (geo_* packs stride,
 * pad and dilation as in conv3d; end_* is the padding after the last element).
 * nc runs over N*C; NCDHW contiguous; one item per output element. */
typedef struct Pool3dParams {
  uint base, items, op;
  uint in_d, in_h, in_w;
  uint out_d, out_h, out_w;
  uint k_d, k_h, k_w;
  uint geo_d, geo_h, geo_w;
  uint end_d, end_h, end_w;
  uint in_off, out_off;
} Pool3dParams;
/* global_avgpool: out[g] = (sum of in[g*spatial .. (g+1)*spatial)) / spatial.
 * One work-group per output: item l of the group sums elements l, l+WG, ...
 * in order, then the group adds its items in a halving tree. items = outputs*WG. */
typedef struct GlobalPoolParams {
  uint base, items, spatial, in_off, out_off;
} GlobalPoolParams;
/* out[b,i,j] = act(alpha * sum_k a[b,i,k] * b[b,k,j] + beta * c[b,i,j]) with
 * out contiguous [batch, m, n] at out_off, a, b and c strided (a stride 0
 * broadcasts; c only if has_c). Items: batch * UMW_GEMM_TILES(m, n, WG) * WG. */
typedef struct GemmParams {
  uint base, items;
  uint m, n, k;
  uint a_off, a_sb, a_sm, a_sk;
  uint b_off, b_sb, b_sk, b_sn;
  uint c_off, c_sb, c_sm, c_sn;
  uint out_off, has_c, act;
  float alpha, beta, slope;
} GemmParams;

/* occupancy_input uses ElementwiseParams: op = model, out = the input
 * (f32), a = grid, b = passes (the grid again when there are none). */
/* softmax along the middle axis of a contiguous [outer, len, inner] tensor;
 * a line is the len elements of one (outer, inner) pair, inner apart.
 * softmax: one item per line, folding in index order. softmax_wide: one
 * work-group per line (lane-strided folds, then a halving tree), for long lines.
 * items = lines (softmax) or lines * WG (softmax_wide). */
typedef struct SoftmaxParams {
  uint base, items, len, inner, in_off, out_off, log_out;
} SoftmaxParams;
/* elevation_rays: one item per ray (points[i], origins[i * org_stride / 3]),
 * f32 xyz triples; updates the i32 scan aggregates (3 channels of `chan`
 * cells at scan_off, see umwelt_elevation.h) and the u32 stats counters.
 * rmin / rmax: ranges in fixed-point voxels (2^-15), 0 = no limit. */
typedef struct ElevationRaysParams {
  uint base, items, pts_off, org_off, org_stride, scan_off, chan, stats_off;
  float roi_x, roi_y, roi_z, inv_res;
  uint dimx, dimy, ringx, ringy, nbx, nby, rmin, rmax;
} ElevationRaysParams;
/* elevation_merge: one item per storage cell; folds the scan aggregates into
 * the f32 min_z / max_z maps and resets them. Height of fixed-point q:
 * z0 + float(q) * zscale (zscale = resolution * 2^-15). */
typedef struct ElevationMergeParams {
  uint base, items, scan_off, chan, min_off, max_off;
  float z0, zscale;
} ElevationMergeParams;
/* grid family (kernels/shared/umwelt_ray.h has the storage layout): a box of
 * ext_x * ext_y * ext_z ROI voxels starting at ROI voxel lo (x fastest), one
 * item per box voxel. grid_fill: every box voxel = value (the host clips the
 * box to the ROI first). grid_read: dense[dense_off + i] = the voxel, 0 where
 * it lies outside the ROI. grid_write: the voxel = dense[dense_off + i] where
 * it lies inside the ROI. nbx, nby: bricks along x and y; bz_shift 3 (3-D) or
 * 0 (2-D grids, dim_z == 1). */
typedef struct GridBoxParams {
  uint base, items;
  uint dim_x, dim_y, dim_z;
  uint ring_x, ring_y, ring_z;
  uint nbx, nby, bz_shift;
  int lo_x, lo_y, lo_z;
  uint ext_x, ext_y, ext_z;
  uint grid_off, dense_off, value;
} GridBoxParams;
#endif

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif

#endif /* UMWELT_ABI_H */
