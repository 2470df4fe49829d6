/* unpool family: max pooling with the index of each maximum (maxpool_indices)
 * and max unpooling (unpool_claim, then unpool_gather). NCDHW f32, u32
 * indices. Contract: docs/KERNELS.md. */
#include "umwelt_unpool.h"

/* One work-item per output element: the window clipped to the input as in
 * pool3d, taps folded in order kd, kh, kw with umw_max_tap_wins. The index
 * starts at the first in-bounds tap (an all -inf window names it), or
 * UMW_NO_INDEX when the window holds none. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void maxpool_indices(__global const float* in, __global float* out, __global uint* idx, MaxPoolIndicesParams p) {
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
  const uint plane = nc * p.in_d * p.in_h * p.in_w;
  const uint order = p.op & UMW_INDEX_ORDER_MASK;
  float m = UMW_NEG_INF;
  uint best = UMW_NO_INDEX;
  if (kd0 < kd1 && kh0 < kh1 && kw0 < kw1)
    best = umw_pool_index(order, plane, (uint)(d0 + (int)(kd0 * dd)), (uint)(h0 + (int)(kh0 * dh)),
                          (uint)(w0 + (int)(kw0 * dw)), p.in_d, p.in_h, p.in_w);
  for (uint kd = kd0; kd < kd1; ++kd) {
    const uint id = (uint)(d0 + (int)(kd * dd));
    for (uint kh = kh0; kh < kh1; ++kh) {
      const uint ih = (uint)(h0 + (int)(kh * dh));
      const uint row = p.in_off + plane + (id * p.in_h + ih) * p.in_w;
      for (uint kw = kw0; kw < kw1; ++kw) {
        const uint iw = (uint)(w0 + (int)(kw * dw));
        const float v = in[row + iw];
        if (umw_max_tap_wins(v, m)) {
          m = v;
          best = umw_pool_index(order, plane, id, ih, iw, p.in_d, p.in_h, p.in_w);
        }
      }
    }
  }
  if ((p.op & UMW_INDEX_NO_VALUES) == 0u) out[p.out_off + o] = m;
  idx[p.idx_off + o] = best;
}

/* One work-item per input element: the largest j + 1 claims each output. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void unpool_claim(__global const uint* idx, __global uint* claim, UnpoolParams p) {
  const uint j = p.base + (uint)get_global_id(0);
  if (j >= p.items) return;
  const uint at = umw_unpool_target(idx[p.idx_off + j], p.idx_size, p.g_d, p.g_h, p.g_w, p.out_d, p.out_h, p.out_w);
  if (at != UMW_NO_INDEX) atomic_max(&claim[p.out_off + at], j + 1u);
}

/* One work-item per output element, in place over the claims. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void unpool_gather(__global const float* in, __global float* out, UnpoolParams p) {
  const uint o = p.base + (uint)get_global_id(0);
  if (o >= p.items) return;
  const uint c = as_uint(out[p.out_off + o]);
  out[p.out_off + o] = c != 0u ? in[p.in_off + c - 1u] : 0.0f;
}
