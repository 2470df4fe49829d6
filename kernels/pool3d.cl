/* pool3d family: max / average pooling over 3-D windows (pool3d) and the mean
 * over all spatial positions (global_avgpool). NCDHW f32. Contract:
 * docs/KERNELS.md. */
#include "umwelt_pool3d.h"

/* One work-item per output element; the window is clipped to the input up
 * front, so the loops carry no bounds checks (padding never contributes). */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void pool3d(__global const float* in, __global float* out, Pool3dParams p) {
  const uint o = p.base + (uint)get_global_id(0);
  if (o >= p.items) return;
  uint r = o;
  const uint ow = r % p.out_w; r /= p.out_w;
  const uint oh = r % p.out_h; r /= p.out_h;
  const uint od = r % p.out_d;
  const uint nc = r / p.out_d;
  const int d0 = (int)(od * umw_geo_stride(p.geo_d)) - (int)umw_geo_pad(p.geo_d);
  const int h0 = (int)(oh * umw_geo_stride(p.geo_h)) - (int)umw_geo_pad(p.geo_h);
  const int w0 = (int)(ow * umw_geo_stride(p.geo_w)) - (int)umw_geo_pad(p.geo_w);
  const uint dd = umw_geo_dilation(p.geo_d), dh = umw_geo_dilation(p.geo_h), dw = umw_geo_dilation(p.geo_w);
  const uint kd0 = umw_tap_first(d0, dd, 0), kd1 = umw_tap_end(d0, p.k_d, dd, (int)p.in_d);
  const uint kh0 = umw_tap_first(h0, dh, 0), kh1 = umw_tap_end(h0, p.k_h, dh, (int)p.in_h);
  const uint kw0 = umw_tap_first(w0, dw, 0), kw1 = umw_tap_end(w0, p.k_w, dw, (int)p.in_w);
  const uint plane = p.in_off + nc * p.in_d * p.in_h * p.in_w;
  const bool is_max = p.op == UMW_POOL_MAX;
  float acc = is_max ? UMW_NEG_INF : 0.0f;
  for (uint kd = kd0; kd < kd1; ++kd) {
    const uint id = (uint)(d0 + (int)(kd * dd));
    for (uint kh = kh0; kh < kh1; ++kh) {
      const uint row = plane + (id * p.in_h + (uint)(h0 + (int)(kh * dh))) * p.in_w;
      for (uint kw = kw0; kw < kw1; ++kw) {
        const float v = in[row + (uint)(w0 + (int)(kw * dw))];
        acc = is_max ? umw_max_nan(acc, v) : acc + v;
      }
    }
  }
  if (!is_max) {
    uint count;
    if (p.op == UMW_POOL_AVG_INCLUDE_PAD)
      count = umw_tap_count(d0, p.k_d, dd, -(int)umw_geo_pad(p.geo_d), (int)(p.in_d + p.end_d)) *
              umw_tap_count(h0, p.k_h, dh, -(int)umw_geo_pad(p.geo_h), (int)(p.in_h + p.end_h)) *
              umw_tap_count(w0, p.k_w, dw, -(int)umw_geo_pad(p.geo_w), (int)(p.in_w + p.end_w));
    else
      count = (kd1 > kd0 ? kd1 - kd0 : 0u) * (kh1 > kh0 ? kh1 - kh0 : 0u) * (kw1 > kw0 ? kw1 - kw0 : 0u);
    acc = count > 0u ? acc / (float)count : 0.0f;
  }
  out[p.out_off + o] = acc;
}

/* One work-group per (n, c): the order of the sum depends only on the
 * spatial size and WG, so it repeats run to run. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void global_avgpool(__global const float* in, __global float* out, GlobalPoolParams p) {
  __local float lanes[UMW_WG];
  const uint lid = (uint)get_local_id(0);
  const uint g = (p.base + (uint)get_global_id(0)) / UMW_WG;
  if (g * UMW_WG >= p.items) return; /* the whole group leaves together */
  const uint first = p.in_off + g * p.spatial;
  float acc = 0.0f;
  for (uint i = lid; i < p.spatial; i += UMW_WG) acc += in[first + i];
  lanes[lid] = acc;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint s = UMW_WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = lanes[lid] + lanes[lid + s];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) out[p.out_off + g] = lanes[0] / (float)p.spatial;
}
