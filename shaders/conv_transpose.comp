#version 450
// conv_transpose family: the same gather, arithmetic and order as
// kernels/conv_transpose.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "conv_transpose_params.glsl"  // the push-constant block (generated from the family declaration)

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
  const uint kg = p.out_channels / p.groups, cg = p.channels / p.groups;
  const uint g = k / kg, kl = k - g * kg;
  const uint td = od + umw_geo_pad(p.geo_d), th = oh + umw_geo_pad(p.geo_h), tw = ow + umw_geo_pad(p.geo_w);
  const uint sd = umw_geo_stride(p.geo_d), sh = umw_geo_stride(p.geo_h), sw = umw_geo_stride(p.geo_w);
  const uint dd = umw_geo_dilation(p.geo_d), dh = umw_geo_dilation(p.geo_h), dw = umw_geo_dilation(p.geo_w);
  /* The first tap of each axis that can reach this output, and the step to the next. */
  const uint fd = umw_ct_first(td, sd, dd, p.k_d), fh = umw_ct_first(th, sh, dh, p.k_h);
  const uint fw = umw_ct_first(tw, sw, dw, p.k_w);
  const uint ed = umw_ct_step(sd, dd), eh = umw_ct_step(sh, dh), ew = umw_ct_step(sw, dw);
  const uint kvol = p.k_d * p.k_h * p.k_w;
  float acc = 0.0f;
  for (uint c = 0u; c < cg; ++c) {
    const uint in_c = p.in_off + (n * p.channels + g * cg + c) * p.in_d * p.in_h * p.in_w;
    const uint w_c = p.w_off + ((g * cg + c) * kg + kl) * kvol;
    for (uint kd = fd; kd < p.k_d; kd += ed) {
      const int qd = int(td) - int(kd * dd);
      if (qd < 0) break;
      const uint id = uint(qd) / sd;
      if (id >= p.in_d) continue;
      for (uint kh = fh; kh < p.k_h; kh += eh) {
        const int qh = int(th) - int(kh * dh);
        if (qh < 0) break;
        const uint ih = uint(qh) / sh;
        if (ih >= p.in_h) continue;
        const uint in_row = in_c + (id * p.in_h + ih) * p.in_w;
        const uint w_row = w_c + (kd * p.k_h + kh) * p.k_w;
        for (uint kw = fw; kw < p.k_w; kw += ew) {
          const int qw = int(tw) - int(kw * dw);
          if (qw < 0) break;
          const uint iw = uint(qw) / sw;
          if (iw >= p.in_w) continue;
          acc += x.v[in_row + iw] * wt.v[w_row + kw];
        }
      }
    }
  }
  if ((p.flags & 1u) != 0u) acc += Floats(p.bias_addr).v[p.b_off + k];
  Floats(p.out_addr).v[p.out_off + o] = umw_activate((p.flags >> 8) & 255u, acc, p.slope);
}
