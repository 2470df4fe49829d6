#version 450
// conv3d family: direct 3-D convolution, the same loop order as
// kernels/conv3d.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "conv3d_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_conv3d_direct)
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
// conv3d_tiled: the same work split as kernels/conv3d.cl — an invocation
// computes UMW_CONV3D_TILE_K channels times UMW_CONV3D_TILE_W (16) outputs
// along w, as four vec4 accumulators per channel.
#define TK UMW_CONV3D_TILE_K
#define TW UMW_CONV3D_TILE_W
// Loops over the tile are unrolled so the accumulators stay in registers
// (llvmpipe keeps dynamically indexed arrays in memory).
void main() {
  const uint item = umw_item(p.base);
  if (item >= p.items) return;
  Floats x = Floats(p.in_addr);
  Floats wt = Floats(p.w_addr);
  const uint kg = p.out_channels / p.groups, cg = p.channels / p.groups;
  const uint blocks = (kg + TK - 1) / TK, chunks = (p.out_w + TW - 1) / TW;
  uint r = item;
  const uint chunk = r % chunks; r /= chunks;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d; r /= p.out_d;
  const uint b = r % blocks; r /= blocks;
  const uint g = r % p.groups;
  const uint n = r / p.groups;
  const uint k0 = g * kg + b * TK;
  const uint kcount = min(uint(TK), kg - b * TK);
  const uint kvol = p.k_d * p.k_h * p.k_w;
  const uint ow0 = chunk * TW, lanes = min(uint(TW), p.out_w - ow0);
  const int sw = int(umw_geo_stride(p.geo_w));
  const int d0 = int(od * umw_geo_stride(p.geo_d)) - int(umw_geo_pad(p.geo_d));
  const int h0 = int(oh * umw_geo_stride(p.geo_h)) - int(umw_geo_pad(p.geo_h));
  const int w0 = int(ow0 * uint(sw)) - int(umw_geo_pad(p.geo_w));
  const int dd = int(umw_geo_dilation(p.geo_d)), dh = int(umw_geo_dilation(p.geo_h)), dw = int(umw_geo_dilation(p.geo_w));
  // Unchecked loads when every lane of every tap lies inside the row.
  const bool inside = w0 >= 0 && w0 + (int(p.k_w) - 1) * dw + (TW - 1) * sw < int(p.in_w);
  uint wj[TK];
  [[unroll]] for (uint j = 0u; j < TK; ++j) wj[j] = min(j, kcount - 1u) * cg * kvol;
  vec4 acc[TK][4];
  [[unroll]] for (uint j = 0u; j < TK; ++j)
    [[unroll]] for (uint q = 0u; q < 4u; ++q) acc[j][q] = vec4(0.0);
  for (uint c = 0u; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + g * cg + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k0 * cg + c) * kvol;
    for (uint kd = 0u; kd < p.k_d; ++kd) {
      const int id = d0 + int(kd) * dd;
      if (id < 0 || id >= int(p.in_d)) continue;
      for (uint kh = 0u; kh < p.k_h; ++kh) {
        const int ih = h0 + int(kh) * dh;
        if (ih < 0 || ih >= int(p.in_h)) continue;
        const uint row = in_c + (uint(id) * p.in_h + uint(ih)) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0u; kw < p.k_w; ++kw) {
          const int iw = w0 + int(kw) * dw;
          vec4 xv[4];
          [[unroll]] for (uint q = 0u; q < 4u; ++q)
            [[unroll]] for (uint l = 0u; l < 4u; ++l) {
              const int at = iw + int(q * 4u + l) * sw;
              xv[q][l] = (inside || (at >= 0 && at < int(p.in_w))) ? x.v[row + uint(at)] : 0.0;
            }
          [[unroll]] for (uint j = 0u; j < TK; ++j) {
            const float wv = wt.v[w_row + kw + wj[j]];
            [[unroll]] for (uint q = 0u; q < 4u; ++q) acc[j][q] += xv[q] * wv;
          }
        }
      }
    }
  }
  const uint plane = p.out_d * p.out_h * p.out_w;
  const uint o = p.out_off + ((n * p.out_channels + k0) * p.out_d + od) * p.out_h * p.out_w + oh * p.out_w + ow0;
  Floats y = Floats(p.out_addr);
  for (uint j = 0u; j < kcount; ++j) {
    const float add = (p.flags & 1u) != 0u ? Floats(p.bias_addr).v[p.b_off + k0 + j] : 0.0;
    for (uint l = 0u; l < lanes; ++l)
      y.v[o + j * plane + l] = umw_activate((p.flags >> 8) & 255u, acc[j][l / 4u][l % 4u] + add, p.slope);
  }
}
#endif
