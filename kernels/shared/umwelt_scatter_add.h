/* scatter_add family: parameter layout.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_SCATTER_ADD_H
#define UMWELT_SCATTER_ADD_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* grid[idx[i]] += (has_values ? values[i] : 1); idx >= grid_size is dropped
 * and counted in dropped[0]. */
#define UMW_FIELDS_ScatterAddParams(U, I, F) \
  U(base) U(items) U(idx_off) U(val_off) U(grid_off) U(grid_size) U(has_values) U(dropped_off)
UMW_PARAMS(ScatterAddParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
