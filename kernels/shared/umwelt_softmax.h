/* softmax family: parameter layout of softmax and softmax_wide.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_SOFTMAX_H
#define UMWELT_SOFTMAX_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* softmax along the middle axis of a contiguous [outer, len, inner] tensor;
 * a line is the len elements of one (outer, inner) pair, inner apart.
 * softmax: one item per line, folding in index order. softmax_wide: one
 * work-group per line (lane-strided folds, then a halving tree), for long lines.
 * items = lines (softmax) or lines * WG (softmax_wide). */
#define UMW_FIELDS_SoftmaxParams(U, I, F) U(base) U(items) U(len) U(inner) U(in_off) U(out_off) U(log_out)
UMW_PARAMS(SoftmaxParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
