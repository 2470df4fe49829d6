/* gemm family: parameter layout of gemm_tiled and gemm_small.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_GEMM_H
#define UMWELT_GEMM_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* out[b,i,j] = act(alpha * sum_k a[b,i,k] * b[b,k,j] + beta * c[b,i,j]) with
 * out contiguous [batch, m, n] at out_off, a, b and c strided (a stride 0
 * broadcasts; c only if has_c). Items: batch * UMW_GEMM_TILES(m, n, WG) * WG. */
#define UMW_FIELDS_GemmParams(U, I, F)                                                                            \
  U(base) U(items) U(m) U(n) U(k) U(a_off) U(a_sb) U(a_sm) U(a_sk) U(b_off) U(b_sb) U(b_sk) U(b_sn) U(c_off) \
  U(c_sb) U(c_sm) U(c_sn) U(out_off) U(has_c) U(act) F(alpha) F(beta) F(slope)
UMW_PARAMS(GemmParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
