#version 450
// conv3d family: direct 3-D convolution, the same loop order as
// kernels/conv3d.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#if defined(UMW_ENTRY_conv3d_direct)
layout(push_constant) uniform Params {
  uvec2 in_addr, w_addr, bias_addr, out_addr;
  uint base, items;
  uint channels, in_d, in_h, in_w;
  uint out_channels, k_d, k_h, k_w;
  uint out_d, out_h, out_w;
  uint geo_d, geo_h, geo_w;
  uint in_off, w_off, b_off, out_off;
  uint groups, flags;
  float slope;
} p;
void main() {
  const uint o = umw_item(p.base);
  if (o >= p.items) return;
  Floats x = Floats(p.in_addr);
  Floats wt = Floats(p.w_addr);
  uint r = o;
  const uint ow = r % p.out_w; r /= p.out_w;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d; r /= p.out_d;
  const uint k = r % p.out_channels;
  const uint n = r / p.out_channels;
  const uint cg = p.channels / p.groups;
  const uint c0 = k / (p.out_channels / p.groups) * cg;
  const int d0 = int(od * umw_geo_stride(p.geo_d)) - int(umw_geo_pad(p.geo_d));
  const int h0 = int(oh * umw_geo_stride(p.geo_h)) - int(umw_geo_pad(p.geo_h));
  const int w0 = int(ow * umw_geo_stride(p.geo_w)) - int(umw_geo_pad(p.geo_w));
  const int dd = int(umw_geo_dilation(p.geo_d)), dh = int(umw_geo_dilation(p.geo_h)), dw = int(umw_geo_dilation(p.geo_w));
  float acc = 0.0f;
  for (uint c = 0; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + c0 + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k * cg + c) * p.k_d * p.k_h * p.k_w;
    for (uint kd = 0; kd < p.k_d; ++kd) {
      const int id = d0 + int(kd) * dd;
      if (id < 0 || id >= int(p.in_d)) continue;
      for (uint kh = 0; kh < p.k_h; ++kh) {
        const int ih = h0 + int(kh) * dh;
        if (ih < 0 || ih >= int(p.in_h)) continue;
        const uint in_row = in_c + (uint(id) * p.in_h + uint(ih)) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0; kw < p.k_w; ++kw) {
          const int iw = w0 + int(kw) * dw;
          if (iw < 0 || iw >= int(p.in_w)) continue;
          acc += x.v[in_row + uint(iw)] * wt.v[w_row + kw];
        }
      }
    }
  }
  if ((p.flags & 1u) != 0u) acc += Floats(p.bias_addr).v[p.b_off + k];
  Floats(p.out_addr).v[p.out_off + o] = umw_activate((p.flags >> 8) & 255u, acc, p.slope);
}
#endif

#if defined(UMW_ENTRY_conv3d_tiled)
// conv3d_tiled: the same work split as kernels/conv3d.cl (one item per output
// position and block of UMW_CONV3D_TILE_K output channels).
layout(push_constant) uniform Params {
  uvec2 in_addr, w_addr, bias_addr, out_addr;
  uint base, items;
  uint channels, in_d, in_h, in_w;
  uint out_channels, k_d, k_h, k_w;
  uint out_d, out_h, out_w;
  uint geo_d, geo_h, geo_w;
  uint in_off, w_off, b_off, out_off;
  uint groups, flags;
  float slope;
} p;
#define TK UMW_CONV3D_TILE_K
void main() {
  const uint item = umw_item(p.base);
  if (item >= p.items) return;
  Floats x = Floats(p.in_addr);
  Floats wt = Floats(p.w_addr);
  const uint kg = p.out_channels / p.groups, cg = p.channels / p.groups;
  const uint blocks = (kg + TK - 1) / TK;
  uint r = item;
  const uint ow = r % p.out_w; r /= p.out_w;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d; r /= p.out_d;
  const uint b = r % blocks; r /= blocks;
  const uint g = r % p.groups;
  const uint n = r / p.groups;
  const uint k0 = g * kg + b * TK;
  const uint kcount = min(uint(TK), kg - b * TK);
  const uint kvol = p.k_d * p.k_h * p.k_w;
  const int d0 = int(od * umw_geo_stride(p.geo_d)) - int(umw_geo_pad(p.geo_d));
  const int h0 = int(oh * umw_geo_stride(p.geo_h)) - int(umw_geo_pad(p.geo_h));
  const int w0 = int(ow * umw_geo_stride(p.geo_w)) - int(umw_geo_pad(p.geo_w));
  const int dd = int(umw_geo_dilation(p.geo_d)), dh = int(umw_geo_dilation(p.geo_h)), dw = int(umw_geo_dilation(p.geo_w));
  uint wj[TK];
  for (uint j = 0u; j < TK; ++j) wj[j] = min(j, kcount - 1u) * cg * kvol;
  float acc[TK];
  for (uint j = 0u; j < TK; ++j) acc[j] = 0.0;
  for (uint c = 0u; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + g * cg + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k0 * cg + c) * kvol;
    for (uint kd = 0u; kd < p.k_d; ++kd) {
      const int id = d0 + int(kd) * dd;
      if (id < 0 || id >= int(p.in_d)) continue;
      for (uint kh = 0u; kh < p.k_h; ++kh) {
        const int ih = h0 + int(kh) * dh;
        if (ih < 0 || ih >= int(p.in_h)) continue;
        const uint in_row = in_c + (uint(id) * p.in_h + uint(ih)) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0u; kw < p.k_w; ++kw) {
          const int iw = w0 + int(kw) * dw;
          if (iw < 0 || iw >= int(p.in_w)) continue;
          const float xv = x.v[in_row + uint(iw)];
          for (uint j = 0u; j < TK; ++j) acc[j] += xv * wt.v[w_row + kw + wj[j]];
        }
      }
    }
  }
  const uint plane = p.out_d * p.out_h * p.out_w;
  const uint o = p.out_off + ((n * p.out_channels + k0) * p.out_d + od) * p.out_h * p.out_w + oh * p.out_w + ow;
  Floats y = Floats(p.out_addr);
  for (uint j = 0u; j < kcount; ++j) {
    float v = acc[j];
    if ((p.flags & 1u) != 0u) v += Floats(p.bias_addr).v[p.b_off + k0 + j];
    y.v[o + j * plane] = umw_activate((p.flags >> 8) & 255u, v, p.slope);
  }
}
#endif
