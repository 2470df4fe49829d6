/* reduce family: parameter layouts of the reductions.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_REDUCE_H
#define UMWELT_REDUCE_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* One pass of a whole-buffer reduction: work-group g folds elements
 * [g * WG * ITEMS, (g+1) * WG * ITEMS) of n into out_val[g] (and out_idx[g]).
 * has_idx: input indices come from in_idx (later passes of argmax). */
#define UMW_FIELDS_ReduceBlocksParams(U, I, F) U(base) U(items) U(op) U(n) U(in_off) U(has_idx)
UMW_PARAMS(ReduceBlocksParams)
/* Reduction along one axis of a strided [outer, len, inner] view into a
 * contiguous [outer, inner] output at out_off; one item per output element.
 * Only the output the op produces is written: out_idx for argmax, else out_val. */
#define UMW_FIELDS_ReduceAxisParams(U, I, F) \
  U(base) U(items) U(op) U(inner) U(len) U(in_off) U(s_outer) U(s_axis) U(s_inner) U(out_off)
UMW_PARAMS(ReduceAxisParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
