#version 450
// pool3d family: pool3d and global_avgpool, the same arithmetic and order as
// kernels/pool3d.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pool3d_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_pool3d)
void main() {
  const uint o = umw_item(p.base);
  if (o >= p.items) return;
  Floats x = Floats(p.in_addr);
  uint r = o;
  const uint ow = r % p.out_w; r /= p.out_w;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d;
  const uint nc = r / p.out_d;
  const int d0 = int(od * umw_geo_stride(p.geo_d)) - int(umw_geo_pad(p.geo_d));
  const int h0 = int(oh * umw_geo_stride(p.geo_h)) - int(umw_geo_pad(p.geo_h));
  const int w0 = int(ow * umw_geo_stride(p.geo_w)) - int(umw_geo_pad(p.geo_w));
  const uint dd = umw_geo_dilation(p.geo_d), dh = umw_geo_dilation(p.geo_h), dw = umw_geo_dilation(p.geo_w);
  const uint kd0 = umw_tap_first(d0, dd, 0), kd1 = umw_tap_end(d0, p.k_d, dd, int(p.in_d));
  const uint kh0 = umw_tap_first(h0, dh, 0), kh1 = umw_tap_end(h0, p.k_h, dh, int(p.in_h));
  const uint kw0 = umw_tap_first(w0, dw, 0), kw1 = umw_tap_end(w0, p.k_w, dw, int(p.in_w));
  const uint plane = p.in_off + nc * p.in_d * p.in_h * p.in_w;
  const bool is_max = p.op == UMW_POOL_MAX;
  float acc = is_max ? UMW_NEG_INF : 0.0f;
  for (uint kd = kd0; kd < kd1; ++kd) {
    const uint id = uint(d0 + int(kd * dd));
    for (uint kh = kh0; kh < kh1; ++kh) {
      const uint row = plane + (id * p.in_h + uint(h0 + int(kh * dh))) * p.in_w;
      for (uint kw = kw0; kw < kw1; ++kw) {
        const float v = x.v[row + uint(w0 + int(kw * dw))];
        acc = is_max ? umw_max_nan(acc, v) : acc + v;
      }
    }
  }
  if (!is_max) {
    uint count;
    if (p.op == UMW_POOL_AVG_INCLUDE_PAD)
      count = umw_tap_count(d0, p.k_d, dd, -int(umw_geo_pad(p.geo_d)), int(p.in_d + p.end_d)) *
              umw_tap_count(h0, p.k_h, dh, -int(umw_geo_pad(p.geo_h)), int(p.in_h + p.end_h)) *
              umw_tap_count(w0, p.k_w, dw, -int(umw_geo_pad(p.geo_w)), int(p.in_w + p.end_w));
    else
      count = (kd1 > kd0 ? kd1 - kd0 : 0u) * (kh1 > kh0 ? kh1 - kh0 : 0u) * (kw1 > kw0 ? kw1 - kw0 : 0u);
    acc = count > 0u ? acc / float(count) : 0.0f;
  }
  Floats(p.out_addr).v[p.out_off + o] = acc;
}
#endif

#if defined(UMW_ENTRY_global_avgpool)
shared float lanes[WG];
void main() {
  const uint lid = gl_LocalInvocationID.x;
  const uint g = umw_item(p.base) / WG;
  if (g * WG >= p.items) return;  // the whole group leaves together
  Floats x = Floats(p.in_addr);
  const uint first = p.in_off + g * p.spatial;
  float acc = 0.0f;
  for (uint i = lid; i < p.spatial; i += WG) acc += x.v[first + i];
  lanes[lid] = acc;
  barrier();
  for (uint s = WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = lanes[lid] + lanes[lid + s];
    barrier();
  }
  if (lid == 0) Floats(p.out_addr).v[p.out_off + g] = lanes[0] / float(p.spatial);
}
#endif
