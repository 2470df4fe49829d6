/* elementwise family: parameter layouts of fill, copy, unary and binary.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_ELEMENTWISE_H
#define UMWELT_ELEMENTWISE_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

#define UMW_FIELDS_FillParams(U, I, F) U(base) U(items) U(out_off) U(value_bits)
UMW_PARAMS(FillParams)
#define UMW_FIELDS_CopyParams(U, I, F) U(base) U(items) U(in_off) U(out_off)
UMW_PARAMS(CopyParams)
/* unary and binary: out = f(a [, b]) over shape d0 x d1 x d2 x d3 */
#define UMW_FIELDS_ElementwiseParams(U, I, F)                                                                    \
  U(base) U(items) U(op) U(d1) U(d2) U(d3) U(out_off) U(out_s0) U(out_s1) U(out_s2) U(out_s3) U(a_off) U(a_s0) \
  U(a_s1) U(a_s2) U(a_s3) U(b_off) U(b_s0) U(b_s1) U(b_s2) U(b_s3) F(alpha) F(beta)
UMW_PARAMS(ElementwiseParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
