/* conv3d family: parameter layout of conv3d_direct and conv3d_tiled.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_CONV3D_H
#define UMWELT_CONV3D_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* out[n,k,od,oh,ow] = act(bias[k] + sum over c, kd, kh, kw (in that order) of
 * in[n,c,id,ih,iw] * w[k,c,kd,kh,kw]), id = od*stride - pad + kd*dilation, zero
 * outside the input. NCDHW, contiguous; one item per output element.
 * channels and out_channels are totals, each divisible by groups;
 * flags: bit 0 has bias, bits 8..15 the activation. */
#define UMW_FIELDS_Conv3dParams(U, I, F)                                                                        \
  U(base) U(items) U(channels) U(in_d) U(in_h) U(in_w) U(out_channels) U(k_d) U(k_h) U(k_w) U(out_d) U(out_h) \
  U(out_w) U(geo_d) U(geo_h) U(geo_w) U(in_off) U(w_off) U(b_off) U(out_off) U(groups) U(flags) F(slope)
UMW_PARAMS(Conv3dParams)
#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
