/* resize family: parameter layout and the per-axis source coordinate.
 * Shared by OpenCL C, GLSL and C++; the layout rules are in umwelt_abi.h. */
#ifndef UMWELT_RESIZE_H
#define UMWELT_RESIZE_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* mode: interpolation | coordinate transformation << 4 | nearest rounding << 8 */
#define UMW_RESIZE_NEAREST 0u
#define UMW_RESIZE_LINEAR 1u
#define UMW_RESIZE_HALF_PIXEL 0u         /* (x + 0.5) / scale - 0.5 */
#define UMW_RESIZE_PYTORCH_HALF_PIXEL 1u /* as half_pixel; -0.5 when the resized length is 1 */
#define UMW_RESIZE_ALIGN_CORNERS 2u      /* x * (in - 1) / (resized length - 1); 0 when that is 1 */
#define UMW_RESIZE_ASYMMETRIC 3u         /* x / scale */
#define UMW_RESIZE_TF_HALF_PIXEL_FOR_NN 4u /* (x + 0.5) / scale */
#define UMW_RESIZE_ROUND_PREFER_FLOOR 0u
#define UMW_RESIZE_ROUND_PREFER_CEIL 1u
#define UMW_RESIZE_FLOOR 2u
#define UMW_RESIZE_CEIL 3u

/* resize: out[nc, od, oh, ow] from in[nc, ...] (NCDHW contiguous), one item
 * per output element. Per axis: scale_* is ONNX's scale (output / input, f32),
 * span_* the resized length minus 1 (scale * in - 1, align_corners). */
#define UMW_FIELDS_ResizeParams(U, I, F)                                                                     \
  U(base) U(items) U(mode) U(in_d) U(in_h) U(in_w) U(out_d) U(out_h) U(out_w) F(scale_d) F(scale_h) F(scale_w) \
  F(span_d) F(span_h) F(span_w) U(in_off) U(out_off)
UMW_PARAMS(ResizeParams)

#if defined(__cplusplus)
#define UMW_FLOOR(x) std::floor(x)
#else
#define UMW_FLOOR(x) floor(x)
#endif

/* The source coordinate of output index o along one axis, in f32, in the order
 * of ONNX's reference formulas (docs/KERNELS.md). */
UMW_FN float umw_resize_coord(uint o, uint in_len, float scale, float span, uint coord) {
  const float x = UMW_FLOAT(o);
  if (coord == UMW_RESIZE_ALIGN_CORNERS) return span == 0.0f ? 0.0f : x * UMW_FLOAT(in_len - 1u) / span;
  if (coord == UMW_RESIZE_ASYMMETRIC) return x / scale;
  if (coord == UMW_RESIZE_TF_HALF_PIXEL_FOR_NN) return (x + 0.5f) / scale;
  if (coord == UMW_RESIZE_PYTORCH_HALF_PIXEL && span == 0.0f) return -0.5f;
  return (x + 0.5f) / scale - 0.5f;
}

UMW_FN int umw_resize_clamp(int i, uint len) { return i < 0 ? 0 : (i >= UMW_INT(len) ? UMW_INT(len) - 1 : i); }

/* Nearest: the source index (clamped to the input) of coordinate c. */
UMW_FN uint umw_resize_nearest(float c, uint len, uint rounding) {
  const float f = UMW_FLOOR(c);
  const float r = c - f;
  bool up = r > 0.5f;                                            /* round_prefer_floor */
  if (rounding == UMW_RESIZE_ROUND_PREFER_CEIL) up = r >= 0.5f;
  if (rounding == UMW_RESIZE_FLOOR) up = false;
  if (rounding == UMW_RESIZE_CEIL) up = r > 0.0f;
  return UMW_UINT(umw_resize_clamp(UMW_INT(f) + (up ? 1 : 0), len));
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
