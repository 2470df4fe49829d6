#version 450
// reduce family: reduce_blocks and reduce_axis. Same arithmetic order as
// kernels/reduce.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "reduce_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_reduce_blocks)
shared float sv[WG];
shared uint si[WG];
void main() {
  const uint lid = gl_LocalInvocationID.x;
  const uint g = umw_item(p.base) / WG;
  const uint start = g * WG * UMW_REDUCE_ITEMS;
  float acc = p.op == UMW_REDUCE_SUM ? 0.0f : UMW_NEG_INF;
  uint acc_i = UMW_NO_INDEX;
  for (uint k = 0; k < UMW_REDUCE_ITEMS; ++k) {
    const uint i = start + k * WG + lid;
    if (i < p.n) {
      const float v = Floats(p.in_val_addr).v[p.in_off + i];
      const uint vi = p.has_idx != 0u ? Uints(p.in_idx_addr).v[p.in_off + i] : i;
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
  barrier();
  for (uint s = WG / 2; s > 0; s >>= 1) {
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
    barrier();
  }
  if (lid == 0) {
    Floats(p.out_val_addr).v[g] = sv[0];
    Uints(p.out_idx_addr).v[g] = si[0];
  }
}
#endif

#if defined(UMW_ENTRY_reduce_axis)
void main() {
  const uint o = umw_item(p.base);
  if (o >= p.items) return;
  Floats x = Floats(p.in_addr);
  const uint x0 = p.in_off + (o / p.inner) * p.s_outer + (o % p.inner) * p.s_inner;
  if (p.op == UMW_REDUCE_ARGMAX) {
    float best = x.v[x0];
    uint best_k = 0;
    for (uint k = 1; k < p.len; ++k) {
      const float v = x.v[x0 + k * p.s_axis];
      if (umw_argmax_better(v, k, best, best_k)) {
        best = v;
        best_k = k;
      }
    }
    Uints(p.out_idx_addr).v[p.out_off + o] = best_k;
    return;
  }
  float acc = p.op == UMW_REDUCE_SUM ? 0.0f : UMW_NEG_INF;
  for (uint k = 0; k < p.len; ++k) {
    const float v = x.v[x0 + k * p.s_axis];
    acc = p.op == UMW_REDUCE_SUM ? acc + v : umw_max_nan(acc, v);
  }
  Floats(p.out_val_addr).v[p.out_off + o] = acc;
}
#endif
