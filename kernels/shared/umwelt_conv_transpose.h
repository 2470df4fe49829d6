/* conv_transpose family: parameter layout of conv_transpose and the tap rule
 * shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_CONV_TRANSPOSE_H
#define UMWELT_CONV_TRANSPOSE_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* Transposed convolution as a gather: out[n,k,od,oh,ow] = act(bias[k] + sum over
 * c (of k's group), kd, kh, kw (in that order) of in[n,c,id,ih,iw] *
 * w[c,k',kd,kh,kw]) over the taps with od + pad_d - kd*dil_d = id*stride_d,
 * 0 <= id < in_d (likewise h, w); k' = k mod (out_channels / groups).
 * NCDHW, contiguous; weight [channels, out_channels / groups, kD, kH, kW]; one
 * item per output element. geo_* packs stride | pad_begin << 8 | dilation << 16
 * (umw_geo_*); the padding after the input and output_padding only change the
 * output size (host). channels and out_channels are totals, each divisible by
 * groups; flags: bit 0 has bias, bits 8..15 the activation. */
#define UMW_FIELDS_ConvTransposeParams(U, I, F)                                                                 \
  U(base) U(items) U(channels) U(in_d) U(in_h) U(in_w) U(out_channels) U(k_d) U(k_h) U(k_w) U(out_d) U(out_h) \
  U(out_w) U(geo_d) U(geo_h) U(geo_w) U(in_off) U(w_off) U(b_off) U(out_off) U(groups) U(flags) F(slope)
UMW_PARAMS(ConvTransposeParams)

/* Along one axis an output at t = o + pad_begin takes tap k when t - k*dil is a
 * non-negative multiple of stride. Those k are umw_ct_first(t, ...) and every
 * umw_ct_step(...) after it; the caller stops once t - k*dil < 0 and skips the
 * taps whose input index (t - k*dil) / stride is past the input. */
UMW_FN uint umw_ct_first(uint t, uint stride, uint dil, uint n) {
  const uint r = t % stride;
  for (uint k = 0u; k < stride && k < n; ++k)
    if ((k * dil) % stride == r) return k;
  return n;
}
UMW_FN uint umw_ct_step(uint stride, uint dil) {
  uint j = 1u;
  while ((j * dil) % stride != 0u) ++j; /* stride / gcd(stride, dil) */
  return j;
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
