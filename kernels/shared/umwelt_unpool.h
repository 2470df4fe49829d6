/* unpool family: max pooling that also writes where each maximum came from,
 * and max unpooling (its inverse scatter). Contract: docs/KERNELS.md.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_UNPOOL_H
#define UMWELT_UNPOOL_H
#include "umwelt_abi.h"
#include "umwelt_pool3d.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* maxpool_indices: pool3d's parameters (umwelt_pool3d.h: the same geometry,
 * out_off for the values) and idx_off for the indices; `op` is the index order: */
#define UMW_INDEX_ROW_MAJOR 0u    /* n, c, d, h, w: w fastest (PyTorch, ONNX storage_order 0) */
#define UMW_INDEX_COLUMN_MAJOR 1u /* per (n, c) plane d fastest (ONNX storage_order 1) */
#define UMW_INDEX_ORDER_MASK 1u
#define UMW_INDEX_NO_VALUES 2u /* or'ed in: only the indices are written (`out` is not) */

/* One tap of a max window: (v, at) replaces the running (m, best) when it is
 * larger or NaN, so the first maximum wins and a NaN replaces any value,
 * even an earlier NaN: the last NaN wins, as in PyTorch's CPU max_pool. */
#define UMW_FIELDS_MaxPoolIndicesParams(U, I, F) UMW_FIELDS_Pool3dParams(U, I, F) U(idx_off)
UMW_PARAMS(MaxPoolIndicesParams)

UMW_FN bool umw_max_tap_wins(float v, float m) { return v > m || UMW_ISNAN(v); }

/* Flat index of element (id, ih, iw) of plane `plane` (the plane's first element). */
UMW_FN uint umw_pool_index(uint order, uint plane, uint id, uint ih, uint iw, uint d, uint h, uint w) {
  if (order == UMW_INDEX_COLUMN_MAJOR) return plane + (iw * h + ih) * d + id;
  return plane + (id * h + ih) * w + iw;
}

/* unpool_claim (items = input count): claim[t(idx[j])] = max(claim, j + 1)
 * with 32-bit integer atomics, so the last input that names an output wins
 * whatever order items run in. Indices count in an index grid [NC, g_d, g_h,
 * g_w] (idx_size elements) placed at the origin of out [NC, out_d, out_h,
 * out_w]; t maps a grid index to out's (the identity when the two agree);
 * indices past the grid, or whose position lies outside out, are skipped.
 * unpool_gather (items = out_size): out[o] = claim[o] ? in[claim[o] - 1] : 0.
 * `claim` is out's own storage read as u32 (zeroed first by the host). */
#define UMW_FIELDS_UnpoolParams(U, I, F)                                                                         \
  U(base) U(items) U(out_size) U(idx_size) U(g_d) U(g_h) U(g_w) U(out_d) U(out_h) U(out_w) U(in_off) U(idx_off) \
  U(out_off)
UMW_PARAMS(UnpoolParams)

/* Out's index of grid index `at`, or UMW_NO_INDEX when it names nothing in out. */
UMW_FN uint umw_unpool_target(uint at, uint idx_size, uint g_d, uint g_h, uint g_w, uint out_d, uint out_h,
                              uint out_w) {
  if (at >= idx_size) return UMW_NO_INDEX;
  if (g_d == out_d && g_h == out_h && g_w == out_w) return at;
  const uint w = at % g_w;
  uint r = at / g_w;
  const uint h = r % g_h;
  r = r / g_h;
  const uint d = r % g_d;
  const uint nc = r / g_d;
  if (d >= out_d || h >= out_h || w >= out_w) return UMW_NO_INDEX;
  return ((nc * out_d + d) * out_h + h) * out_w + w;
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
