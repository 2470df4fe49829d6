#version 450
// image family: the same arithmetic as kernels/image.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "image_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_image_input)
uint fetch(uint y, uint x, uint ch) {
  const uint b = p.src_off + y * p.src_stride + x * p.src_channels + ch;
  return umw_image_byte(Uints(p.src_addr).v[b >> 2], b);
}

void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint plane = p.dst_w * p.dst_h;
  const uint c = i / plane, y = (i % plane) / p.dst_w, x = i % p.dst_w;
  const uint ch = c == 0u ? p.map0 : (c == 1u ? p.map1 : p.map2);
  float v;
  if (p.mode == UMW_IMAGE_NEAREST) {
    v = float(fetch(umw_image_nearest(y, p.src_h, p.dst_h), umw_image_nearest(x, p.src_w, p.dst_w), ch));
  } else {
    const float fy = umw_image_position(y, p.sy), fx = umw_image_position(x, p.sx);
    const uint y0 = umw_image_lower(fy, p.src_h), x0 = umw_image_lower(fx, p.src_w);
    const uint y1 = umw_image_upper(y0, p.src_h), x1 = umw_image_upper(x0, p.src_w);
    v = umw_image_blend(float(fetch(y0, x0, ch)), float(fetch(y0, x1, ch)), float(fetch(y1, x0, ch)),
                        float(fetch(y1, x1, ch)), umw_image_weight(fx, x0, p.src_w), umw_image_weight(fy, y0, p.src_h));
  }
  const float mean = c == 0u ? p.mean0 : (c == 1u ? p.mean1 : p.mean2);
  const float scale = c == 0u ? p.scale0 : (c == 1u ? p.scale1 : p.scale2);
  Floats(p.out_addr).v[p.out_off + i] = (v - mean) * scale;
}
#endif
