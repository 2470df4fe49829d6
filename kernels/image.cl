/* image family: an 8-bit image to a normalised NCHW f32 tensor, one work-item per
 * output element. Contract: docs/KERNELS.md. */
#include "umwelt_image.h"

uint umw_image_fetch(__global const uint* src, const ImageInputParams* p, uint y, uint x, uint ch) {
  const uint b = p->src_off + y * p->src_stride + x * p->src_channels + ch;
  return umw_image_byte(src[b >> 2], b);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void image_input(__global const uint* src, __global float* out, ImageInputParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint plane = p.dst_w * p.dst_h;
  const uint c = i / plane, y = (i % plane) / p.dst_w, x = i % p.dst_w;
  const uint ch = c == 0u ? p.map0 : (c == 1u ? p.map1 : p.map2);
  float v;
  if (p.mode == UMW_IMAGE_NEAREST) {
    v = (float)umw_image_fetch(src, &p, umw_image_nearest(y, p.src_h, p.dst_h), umw_image_nearest(x, p.src_w, p.dst_w), ch);
  } else {
    const float fy = umw_image_position(y, p.sy), fx = umw_image_position(x, p.sx);
    const uint y0 = umw_image_lower(fy, p.src_h), x0 = umw_image_lower(fx, p.src_w);
    const uint y1 = umw_image_upper(y0, p.src_h), x1 = umw_image_upper(x0, p.src_w);
    v = umw_image_blend((float)umw_image_fetch(src, &p, y0, x0, ch), (float)umw_image_fetch(src, &p, y0, x1, ch),
                        (float)umw_image_fetch(src, &p, y1, x0, ch), (float)umw_image_fetch(src, &p, y1, x1, ch),
                        umw_image_weight(fx, x0, p.src_w), umw_image_weight(fy, y0, p.src_h));
  }
  const float mean = c == 0u ? p.mean0 : (c == 1u ? p.mean1 : p.mean2);
  const float scale = c == 0u ? p.scale0 : (c == 1u ? p.scale1 : p.scale2);
  out[p.out_off + i] = (v - mean) * scale;
}
