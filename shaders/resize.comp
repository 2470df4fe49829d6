#version 450
// resize family: the same arithmetic and order as kernels/resize.cl.
// Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "umwelt_resize.h"
#include "resize_params.glsl"  // the push-constant blocks (generated from the family declaration)

void main() {
  const uint o = umw_item(p.base);
  if (o >= p.items) return;
  Floats x = Floats(p.in_addr);
  uint t = o;
  const uint ow = t % p.out_w; t /= p.out_w;
  const uint oh = t % p.out_h; t /= p.out_h;
  const uint od = t % p.out_d;
  const uint nc = t / p.out_d;
  const uint interp = p.mode & 15u, coord = (p.mode >> 4) & 15u, rounding = (p.mode >> 8) & 15u;
  const float cd = umw_resize_coord(od, p.in_d, p.scale_d, p.span_d, coord);
  const float ch = umw_resize_coord(oh, p.in_h, p.scale_h, p.span_h, coord);
  const float cw = umw_resize_coord(ow, p.in_w, p.scale_w, p.span_w, coord);
  const uint plane = p.in_off + nc * p.in_d * p.in_h * p.in_w;
  if (interp == UMW_RESIZE_NEAREST) {
    const uint id = umw_resize_nearest(cd, p.in_d, rounding), ih = umw_resize_nearest(ch, p.in_h, rounding);
    const uint iw = umw_resize_nearest(cw, p.in_w, rounding);
    Floats(p.out_addr).v[p.out_off + o] = x.v[plane + (id * p.in_h + ih) * p.in_w + iw];
    return;
  }
  const float fd = floor(cd), fh = floor(ch), fw = floor(cw);
  const float rd = cd - fd, rh = ch - fh, rw = cw - fw;
  const uint nd = rd > 0.0f ? 2u : 1u, nh = rh > 0.0f ? 2u : 1u, nw = rw > 0.0f ? 2u : 1u;
  float acc = 0.0f;
  for (uint a = 0u; a < nd; ++a) {
    const uint id = uint(umw_resize_clamp(int(fd) + int(a), p.in_d));
    float acc_h = 0.0f;
    for (uint b = 0u; b < nh; ++b) {
      const uint row = plane + (id * p.in_h + uint(umw_resize_clamp(int(fh) + int(b), p.in_h))) * p.in_w;
      float acc_w = 0.0f;
      for (uint c = 0u; c < nw; ++c) {
        const float wgt = nw == 1u ? 1.0f : (c == 0u ? 1.0f - rw : rw);
        acc_w += wgt * x.v[row + uint(umw_resize_clamp(int(fw) + int(c), p.in_w))];
      }
      acc_h += (nh == 1u ? 1.0f : (b == 0u ? 1.0f - rh : rh)) * acc_w;
    }
    acc += (nd == 1u ? 1.0f : (a == 0u ? 1.0f - rd : rd)) * acc_h;
  }
  Floats(p.out_addr).v[p.out_off + o] = acc;
}
