/* pool3d family: parameter layouts of pool3d and global_avgpool.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_POOL3D_H
#define UMWELT_POOL3D_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* pool3d: out[nc, od, oh, ow] = max or mean over the window taps of
 * in[nc, id, ih, iw], id = od*stride - pad + kd*dilation (geo_* packs stride,
 * pad and dilation as in conv3d; end_* is the padding after the last element).
 * nc runs over N*C; NCDHW contiguous; one item per output element. */
#define UMW_FIELDS_Pool3dParams(U, I, F)                                                                     \
  U(base) U(items) U(op) U(in_d) U(in_h) U(in_w) U(out_d) U(out_h) U(out_w) U(k_d) U(k_h) U(k_w) U(geo_d) \
  U(geo_h) U(geo_w) U(end_d) U(end_h) U(end_w) U(in_off) U(out_off)
UMW_PARAMS(Pool3dParams)
/* global_avgpool: out[g] = (sum of in[g*spatial .. (g+1)*spatial)) / spatial.
 * One work-group per output: item l of the group sums elements l, l+WG, ...
 * in order, then the group adds its items in a halving tree. items = outputs*WG. */
#define UMW_FIELDS_GlobalPoolParams(U, I, F) U(base) U(items) U(spatial) U(in_off) U(out_off)
UMW_PARAMS(GlobalPoolParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
