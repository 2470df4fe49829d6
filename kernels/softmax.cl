/* softmax family: softmax / log-softmax along one axis, numerically stable
 * (the line's maximum is subtracted before exp). Contract: docs/KERNELS.md. */
#include "umwelt_softmax.h"

/* One work-item per line: three passes (max, sum of exp, write) in index
 * order. For short lines, e.g. class scores per voxel. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void softmax(__global const float* in, __global float* out, SoftmaxParams p) {
  const uint line = p.base + (uint)get_global_id(0);
  if (line >= p.items) return;
  const uint first = (line / p.inner) * p.len * p.inner + line % p.inner;
  __global const float* x = in + p.in_off + first;
  __global float* y = out + p.out_off + first;
  float m = UMW_NEG_INF;
  for (uint j = 0; j < p.len; ++j) m = umw_max_nan(m, x[j * p.inner]);
  float s = 0.0f;
  for (uint j = 0; j < p.len; ++j) s += exp(x[j * p.inner] - m);
  for (uint j = 0; j < p.len; ++j) y[j * p.inner] = umw_softmax_value(x[j * p.inner], m, s, p.log_out);
}

/* One work-group per line: item l folds elements l, l+WG, ... then the group
 * combines its items in a halving tree; for long lines (a flattened tensor). */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void softmax_wide(__global const float* in, __global float* out, SoftmaxParams p) {
  __local float lanes[UMW_WG];
  const uint lid = (uint)get_local_id(0);
  const uint line = (p.base + (uint)get_global_id(0)) / UMW_WG;
  if (line * UMW_WG >= p.items) return; /* the whole group leaves together */
  const uint first = (line / p.inner) * p.len * p.inner + line % p.inner;
  __global const float* x = in + p.in_off + first;
  __global float* y = out + p.out_off + first;
  float acc = UMW_NEG_INF;
  for (uint j = lid; j < p.len; j += UMW_WG) acc = umw_max_nan(acc, x[j * p.inner]);
  lanes[lid] = acc;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint s = UMW_WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = umw_max_nan(lanes[lid], lanes[lid + s]);
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const float m = lanes[0];
  barrier(CLK_LOCAL_MEM_FENCE); /* everyone has read m before lanes is reused */
  acc = 0.0f;
  for (uint j = lid; j < p.len; j += UMW_WG) acc += exp(x[j * p.inner] - m);
  lanes[lid] = acc;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint s = UMW_WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = lanes[lid] + lanes[lid + s];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const float sum = lanes[0];
  for (uint j = lid; j < p.len; j += UMW_WG) y[j * p.inner] = umw_softmax_value(x[j * p.inner], m, sum, p.log_out);
}
