/* lrn family: local response normalisation across channels (ONNX LRN,
 * PyTorch nn.LocalResponseNorm). Shared by OpenCL C, GLSL and C++; the layout
 * rules are in umwelt_abi.h. Contract: docs/KERNELS.md. */
#ifndef UMWELT_LRN_H
#define UMWELT_LRN_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* lrn: in and out contiguous [outer, channels, inner] (N, C, spatial); one item
 * per element. Element (n, c, s) sums in[n, k, s]^2 over the channels
 * k in [c - before, c + after] clipped to [0, channels), in order of k, then
 * out = in * (bias + alpha_over_size * sum)^-beta. */
#define UMW_FIELDS_LrnParams(U, I, F) \
  U(base) U(items) U(channels) U(inner) U(before) U(after) U(in_off) U(out_off) F(alpha_over_size) F(bias) F(beta)
UMW_PARAMS(LrnParams)

/* The power as exp(-beta * log(base)) on every backend (base > 0: the host
 * requires bias > 0 and alpha >= 0), so the three share one formula. */
UMW_FN float umw_lrn_value(float x, float sum, float alpha_over_size, float bias, float beta) {
  return x * UMW_EXP(-beta * UMW_LOG(bias + alpha_over_size * sum));
}

/* The channel window [first, last] of channel c. */
UMW_FN uint umw_lrn_first(uint c, uint before) { return c > before ? c - before : 0u; }
UMW_FN uint umw_lrn_last(uint c, uint after, uint channels) {
  return c + after < channels ? c + after : channels - 1u;
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
