/* image family: an 8-bit camera image to a normalised NCHW f32 network input in
 * one pass (channel order, resize, mean and scale). Shared by OpenCL C, GLSL
 * and C++; the layout rules are in umwelt_abi.h. Contract: docs/KERNELS.md. */
#ifndef UMWELT_IMAGE_H
#define UMWELT_IMAGE_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

/* out[c, y, x] = (sample(map_c, y, x) - mean_c) * scale_c for c < 3, one item per
 * output element. The source is src_h rows of src_w pixels of src_channels bytes,
 * rows src_stride bytes apart, from byte src_off of a u32 buffer (little-endian
 * bytes). sx, sy: source pixels per output pixel (src_w / dst_w, src_h / dst_h). */
#define UMW_FIELDS_ImageInputParams(U, I, F)                                                                       \
  U(base) U(items) U(src_w) U(src_h) U(src_stride) U(src_channels) U(src_off) U(dst_w) U(dst_h) U(out_off) U(mode) \
  U(map0) U(map1) U(map2) F(mean0) F(mean1) F(mean2) F(scale0) F(scale1) F(scale2) F(sx) F(sy)
UMW_PARAMS(ImageInputParams)

#define UMW_IMAGE_NEAREST 0u /* OpenCV INTER_NEAREST: source floor(o * n / m) */
#define UMW_IMAGE_LINEAR 1u  /* OpenCV INTER_LINEAR: half-pixel centres, edges clamped */

#if defined(__cplusplus)
#define UMW_IMAGE_FLOOR(x) std::floor(x)
#else
#define UMW_IMAGE_FLOOR(x) floor(x)
#endif

/* Nearest source index along an axis: floor(o * n / m) for an output of m pixels
 * from n, in integers (exact; n, m <= 65535 keeps o * n below 2^32). */
UMW_FN uint umw_image_nearest(uint o, uint n, uint m) { return (o * n) / m; }

/* Linear: the lower source index along an axis of n pixels; *upper and the upper's
 * weight come from umw_image_upper / umw_image_weight of the same position. */
UMW_FN float umw_image_position(uint o, float s) {
  const float f = (UMW_FLOAT(o) + 0.5f) * s - 0.5f;
  return f > 0.f ? f : 0.f;
}
UMW_FN uint umw_image_lower(float f, uint n) {
  const uint i = UMW_UINT(UMW_IMAGE_FLOOR(f));
  return i < n ? i : n - 1u;
}
UMW_FN uint umw_image_upper(uint lower, uint n) { return lower + 1u < n ? lower + 1u : n - 1u; }
UMW_FN float umw_image_weight(float f, uint lower, uint n) {
  return lower + 1u < n ? f - UMW_FLOAT(lower) : 0.f;
}

/* One byte of the packed source. */
UMW_FN uint umw_image_byte(uint word, uint byte_index) { return (word >> (8u * (byte_index & 3u))) & 255u; }

/* The bilinear blend, in this order on every backend. */
UMW_FN float umw_image_blend(float p00, float p01, float p10, float p11, float ax, float ay) {
  const float top = p00 + ax * (p01 - p00);
  const float bottom = p10 + ax * (p11 - p10);
  return top + ay * (bottom - top);
}

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif
