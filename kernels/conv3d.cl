/* conv3d family: direct 3-D convolution, NCDHW f32, one work-item per output
 * element. The correct baseline every faster variant is checked against.
 * Contract: docs/KERNELS.md. */
#include "umwelt_abi.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void conv3d_direct(__global const float* in, __global const float* w, __global const float* bias, __global float* out,
                   Conv3dParams p) {
  const uint o = p.base + (uint)get_global_id(0);
  if (o >= p.items) return;
  uint r = o;
  const uint ow = r % p.out_w; r /= p.out_w;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d; r /= p.out_d;
  const uint k = r % p.out_channels;
  const uint n = r / p.out_channels;
  const uint cg = p.channels / p.groups;                 /* input channels per group */
  const uint c0 = k / (p.out_channels / p.groups) * cg;  /* first input channel of k's group */
  /* int: the first tap may lie in the padding, before the input */
  const int d0 = (int)(od * umw_geo_stride(p.geo_d)) - (int)umw_geo_pad(p.geo_d);
  const int h0 = (int)(oh * umw_geo_stride(p.geo_h)) - (int)umw_geo_pad(p.geo_h);
  const int w0 = (int)(ow * umw_geo_stride(p.geo_w)) - (int)umw_geo_pad(p.geo_w);
  const int dd = (int)umw_geo_dilation(p.geo_d), dh = (int)umw_geo_dilation(p.geo_h), dw = (int)umw_geo_dilation(p.geo_w);
  float acc = 0.0f;
  for (uint c = 0; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + c0 + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k * cg + c) * p.k_d * p.k_h * p.k_w;
    for (uint kd = 0; kd < p.k_d; ++kd) {
      const int id = d0 + (int)kd * dd;
      if (id < 0 || id >= (int)p.in_d) continue;
      for (uint kh = 0; kh < p.k_h; ++kh) {
        const int ih = h0 + (int)kh * dh;
        if (ih < 0 || ih >= (int)p.in_h) continue;
        const uint in_row = in_c + ((uint)id * p.in_h + (uint)ih) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0; kw < p.k_w; ++kw) {
          const int iw = w0 + (int)kw * dw;
          if (iw < 0 || iw >= (int)p.in_w) continue;
          acc += in[in_row + (uint)iw] * w[w_row + kw];
        }
      }
    }
  }
  if (p.flags & 1u) acc += bias[p.b_off + k];
  out[p.out_off + o] = umw_activate((p.flags >> 8) & 255u, acc, p.slope);
}

/* conv3d_tiled: one work-item per output position and block of
 * UMW_CONV3D_TILE_K output channels of one group, so each input value loaded
 * feeds TILE_K multiply-adds from registers. Items run with w fastest, so a
 * work-group shares its channel block (uniform weight loads) and reads
 * neighbouring inputs. Item order: n, group, block, od, oh, ow. */
#define TK UMW_CONV3D_TILE_K
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void conv3d_tiled(__global const float* in, __global const float* w, __global const float* bias, __global float* out,
                  Conv3dParams p) {
  const uint item = p.base + (uint)get_global_id(0);
  if (item >= p.items) return;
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
  const uint kcount = min((uint)TK, kg - b * TK);
  const uint kvol = p.k_d * p.k_h * p.k_w;
  const int d0 = (int)(od * umw_geo_stride(p.geo_d)) - (int)umw_geo_pad(p.geo_d);
  const int h0 = (int)(oh * umw_geo_stride(p.geo_h)) - (int)umw_geo_pad(p.geo_h);
  const int w0 = (int)(ow * umw_geo_stride(p.geo_w)) - (int)umw_geo_pad(p.geo_w);
  const int dd = (int)umw_geo_dilation(p.geo_d), dh = (int)umw_geo_dilation(p.geo_h), dw = (int)umw_geo_dilation(p.geo_w);
  /* Channels past the group's last are computed from its last one and dropped. */
  uint wj[TK];
  for (uint j = 0; j < TK; ++j) wj[j] = min(j, kcount - 1u) * cg * kvol;
  float acc[TK];
  for (uint j = 0; j < TK; ++j) acc[j] = 0.0f;
  for (uint c = 0; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + g * cg + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k0 * cg + c) * kvol;
    for (uint kd = 0; kd < p.k_d; ++kd) {
      const int id = d0 + (int)kd * dd;
      if (id < 0 || id >= (int)p.in_d) continue;
      for (uint kh = 0; kh < p.k_h; ++kh) {
        const int ih = h0 + (int)kh * dh;
        if (ih < 0 || ih >= (int)p.in_h) continue;
        const uint in_row = in_c + ((uint)id * p.in_h + (uint)ih) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0; kw < p.k_w; ++kw) {
          const int iw = w0 + (int)kw * dw;
          if (iw < 0 || iw >= (int)p.in_w) continue;
          const float x = in[in_row + (uint)iw];
          for (uint j = 0; j < TK; ++j) acc[j] += x * w[w_row + kw + wj[j]];
        }
      }
    }
  }
  const uint plane = p.out_d * p.out_h * p.out_w;
  const uint o = p.out_off + ((n * p.out_channels + k0) * p.out_d + od) * p.out_h * p.out_w + oh * p.out_w + ow;
  for (uint j = 0; j < kcount; ++j) {
    float v = acc[j];
    if (p.flags & 1u) v += bias[p.b_off + k0 + j];
    out[o + j * plane] = umw_activate((p.flags >> 8) & 255u, v, p.slope);
  }
}
