/* lrn family: local response normalisation across channels. Contract:
 * docs/KERNELS.md. One work-item per element; items past p.items return. */
#include "umwelt_lrn.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void lrn(__global const float* in, __global float* out, LrnParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint c = (i / p.inner) % p.channels;
  const uint row = p.in_off + i - c * p.inner; /* element (n, 0, s) */
  const uint last = umw_lrn_last(c, p.after, p.channels);
  float sum = 0.0f;
  for (uint k = umw_lrn_first(c, p.before); k <= last; ++k) {
    const float v = in[row + k * p.inner];
    sum += v * v;
  }
  out[p.out_off + i] = umw_lrn_value(in[p.in_off + i], sum, p.alpha_over_size, p.bias, p.beta);
}
