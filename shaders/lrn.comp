#version 450
// lrn family: local response normalisation across channels, the same
// arithmetic and order as kernels/lrn.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "lrn_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_lrn)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  Floats x = Floats(p.in_addr);
  const uint c = (i / p.inner) % p.channels;
  const uint row = p.in_off + i - c * p.inner;  // element (n, 0, s)
  const uint last = umw_lrn_last(c, p.after, p.channels);
  float sum = 0.0f;
  for (uint k = umw_lrn_first(c, p.before); k <= last; ++k) {
    const float v = x.v[row + k * p.inner];
    sum += v * v;
  }
  Floats(p.out_addr).v[p.out_off + i] = umw_lrn_value(x.v[p.in_off + i], sum, p.alpha_over_size, p.bias, p.beta);
}
#endif
