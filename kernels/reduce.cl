/* reduce family: reduce_blocks (one pass of a whole-buffer reduction) and
 * reduce_axis. Contract: docs/KERNELS.md. */
#include "umwelt_reduce.h"

/* Work-group g folds elements [g*WG*ITEMS, (g+1)*WG*ITEMS): each item folds
 * ITEMS elements spaced WG apart, then a fixed tree in local memory. The order
 * of operations depends only on n and WG, so results repeat run to run. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void reduce_blocks(__global const float* in_val, __global const uint* in_idx, __global float* out_val,
                   __global uint* out_idx, ReduceBlocksParams p) {
  __local float sv[UMW_WG];
  __local uint si[UMW_WG];
  const uint lid = (uint)get_local_id(0);
  const uint g = (p.base + (uint)get_global_id(0)) / UMW_WG;
  const uint start = g * UMW_WG * UMW_REDUCE_ITEMS;
  float acc = p.op == UMW_REDUCE_SUM ? 0.0f : UMW_NEG_INF;
  uint acc_i = UMW_NO_INDEX;
  for (uint k = 0; k < UMW_REDUCE_ITEMS; ++k) {
    const uint i = start + k * UMW_WG + lid;
    if (i < p.n) {
      const float v = in_val[p.in_off + i];
      const uint vi = p.has_idx ? in_idx[p.in_off + i] : i;
      if (p.op == UMW_REDUCE_SUM) {
        acc += v;
      } else if (p.op == UMW_REDUCE_MAX) {
        acc = umw_max_nan(acc, v);
      } else if (umw_argmax_take(v, vi, acc, acc_i)) {
        acc = v;
        acc_i = vi;
      }
    }
  }
  sv[lid] = acc;
  si[lid] = acc_i;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint s = UMW_WG / 2; s > 0; s >>= 1) {
    if (lid < s) {
      if (p.op == UMW_REDUCE_SUM) {
        sv[lid] = sv[lid] + sv[lid + s];
      } else if (p.op == UMW_REDUCE_MAX) {
        sv[lid] = umw_max_nan(sv[lid], sv[lid + s]);
      } else if (umw_argmax_take(sv[lid + s], si[lid + s], sv[lid], si[lid])) {
        sv[lid] = sv[lid + s];
        si[lid] = si[lid + s];
      }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) {
    out_val[g] = sv[0];
    out_idx[g] = si[0];
  }
}

/* One item per output element, folding along the axis in index order. */
__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void reduce_axis(__global const float* in, __global float* out_val, __global uint* out_idx, ReduceAxisParams p) {
  const uint o = p.base + (uint)get_global_id(0);
  if (o >= p.items) return;
  const uint x0 = p.in_off + (o / p.inner) * p.s_outer + (o % p.inner) * p.s_inner;
  if (p.op == UMW_REDUCE_ARGMAX) {
    float best = in[x0];
    uint best_k = 0;
    for (uint k = 1; k < p.len; ++k) {
      const float v = in[x0 + k * p.s_axis];
      if (umw_argmax_better(v, k, best, best_k)) {
        best = v;
        best_k = k;
      }
    }
    out_idx[p.out_off + o] = best_k;
    return;
  }
  float acc = p.op == UMW_REDUCE_SUM ? 0.0f : UMW_NEG_INF;
  for (uint k = 0; k < p.len; ++k) {
    const float v = in[x0 + k * p.s_axis];
    acc = p.op == UMW_REDUCE_SUM ? acc + v : umw_max_nan(acc, v);
  }
  out_val[p.out_off + o] = acc;
}
