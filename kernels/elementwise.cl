/* elementwise family: fill, copy, unary, binary. Contract: docs/KERNELS.md.
 * One work-item per element; items past p.items return. UMW_WG is the
 * work-group size, passed as a build option. */
#include "umwelt_elementwise.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void fill(__global uint* out, FillParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  out[p.out_off + i] = p.value_bits;
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void copy(__global const uint* in, __global uint* out, CopyParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  out[p.out_off + i] = in[p.in_off + i];
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void unary(__global float* out, __global const float* a, ElementwiseParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint oo = p.out_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
  const uint ao = p.a_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
  out[oo] = umw_unary(p.op, a[ao], p.alpha, p.beta);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void binary(__global float* out, __global const float* a, __global const float* b, ElementwiseParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint oo = p.out_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
  const uint ao = p.a_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
  const uint bo = p.b_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
  out[oo] = umw_binary(p.op, a[ao], b[bo]);
}
