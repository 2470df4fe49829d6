/* conv3d family: direct 3-D convolution, NCDHW f32, one work-item per output
 * element. The correct baseline every faster variant is checked against.
 * Contract: docs/KERNELS.md. */
#include "umwelt_conv3d.h"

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

/* conv3d_tiled: one work-item per block of UMW_CONV3D_TILE_K output channels
 * of one group times UMW_CONV3D_TILE_W (16) neighbouring outputs along w. The
 * 16 positions are the lanes of float16 accumulators, one per channel: every
 * tap loads 16 inputs as one vector (contiguous for stride 1, the even lanes
 * of two vectors for stride 2) and multiplies it by TILE_K weights. OpenCL
 * compilers for CPUs (PoCL) vectorise explicit vector types but not work-item
 * loops around inner loops, so the vectors have to be written out. Rows whose
 * taps would leave the input (padding, strides above 2, the end of a row)
 * gather lane by lane with bounds checks instead. Item order: n, group, block,
 * od, oh, w-chunk. */
#define TK UMW_CONV3D_TILE_K
#define TW UMW_CONV3D_TILE_W
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void conv3d_tiled(__global const float* in, __global const float* w, __global const float* bias, __global float* out,
                  Conv3dParams p) {
  const uint item = p.base + (uint)get_global_id(0);
  if (item >= p.items) return;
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
  const uint kcount = min((uint)TK, kg - b * TK);
  const uint kvol = p.k_d * p.k_h * p.k_w;
  const uint ow0 = chunk * TW, lanes = min((uint)TW, p.out_w - ow0);
  const int sw = (int)umw_geo_stride(p.geo_w);
  const int d0 = (int)(od * umw_geo_stride(p.geo_d)) - (int)umw_geo_pad(p.geo_d);
  const int h0 = (int)(oh * umw_geo_stride(p.geo_h)) - (int)umw_geo_pad(p.geo_h);
  const int w0 = (int)(ow0 * (uint)sw) - (int)umw_geo_pad(p.geo_w);
  const int dd = (int)umw_geo_dilation(p.geo_d), dh = (int)umw_geo_dilation(p.geo_h), dw = (int)umw_geo_dilation(p.geo_w);
  /* Vector loads when every lane of every tap lies inside the row. */
  const int span = sw == 1 ? TW : 2 * TW;
  const bool vector_rows = (sw == 1 || sw == 2) && w0 >= 0 && w0 + ((int)p.k_w - 1) * dw + span <= (int)p.in_w;
  uint wj[TK];
  _Pragma("unroll") for (uint j = 0; j < TK; ++j) wj[j] = min(j, kcount - 1u) * cg * kvol;
  float16 acc[TK];
  _Pragma("unroll") for (uint j = 0; j < TK; ++j) acc[j] = (float16)(0.0f);
  for (uint c = 0; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + g * cg + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + (k0 * cg + c) * kvol;
    for (uint kd = 0; kd < p.k_d; ++kd) {
      const int id = d0 + (int)kd * dd;
      if (id < 0 || id >= (int)p.in_d) continue;
      for (uint kh = 0; kh < p.k_h; ++kh) {
        const int ih = h0 + (int)kh * dh;
        if (ih < 0 || ih >= (int)p.in_h) continue;
        __global const float* row = in + in_c + ((uint)id * p.in_h + (uint)ih) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = 0; kw < p.k_w; ++kw) {
          const int iw = w0 + (int)kw * dw;
          float16 x;
          if (vector_rows && sw == 1) {
            x = vload16(0, row + iw);
          } else if (vector_rows) {
            const float16 lo = vload16(0, row + iw), hi = vload16(0, row + iw + TW);
            x = (float16)(lo.even, hi.even);
          } else {
            float xs[TW];
            for (int l = 0; l < TW; ++l) {
              const int at = iw + l * sw;
              xs[l] = (at >= 0 && at < (int)p.in_w) ? row[at] : 0.0f;
            }
            x = vload16(0, xs);
          }
          _Pragma("unroll") for (uint j = 0; j < TK; ++j) acc[j] = mad(x, (float16)(w[w_row + kw + wj[j]]), acc[j]);
        }
      }
    }
  }
  const uint plane = p.out_d * p.out_h * p.out_w;
  const uint o = p.out_off + ((n * p.out_channels + k0) * p.out_d + od) * p.out_h * p.out_w + oh * p.out_w + ow0;
  for (uint j = 0; j < kcount; ++j) {
    float ys[TW];
    vstore16(acc[j], 0, ys);
    const float add = (p.flags & 1u) ? bias[p.b_off + k0 + j] : 0.0f;
    for (uint l = 0; l < lanes; ++l) out[o + j * plane + l] = umw_activate((p.flags >> 8) & 255u, ys[l] + add, p.slope);
  }
}
