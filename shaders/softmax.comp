#version 450
// softmax family: softmax and softmax_wide, the same arithmetic and order as
// kernels/softmax.cl. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "softmax_params.glsl"  // the push-constant blocks (generated from the family declaration)


#if defined(UMW_ENTRY_softmax)
void main() {
  const uint line = umw_item(p.base);
  if (line >= p.items) return;
  Floats x = Floats(p.in_addr);
  Floats y = Floats(p.out_addr);
  const uint first = (line / p.inner) * p.len * p.inner + line % p.inner;
  const uint xi = p.in_off + first, yi = p.out_off + first;
  float m = UMW_NEG_INF;
  for (uint j = 0; j < p.len; ++j) m = umw_max_nan(m, x.v[xi + j * p.inner]);
  float s = 0.0f;
  for (uint j = 0; j < p.len; ++j) s += exp(x.v[xi + j * p.inner] - m);
  for (uint j = 0; j < p.len; ++j) y.v[yi + j * p.inner] = umw_softmax_value(x.v[xi + j * p.inner], m, s, p.log_out);
}
#endif

#if defined(UMW_ENTRY_softmax_wide)
shared float lanes[WG];
void main() {
  const uint lid = gl_LocalInvocationID.x;
  const uint line = umw_item(p.base) / WG;
  if (line * WG >= p.items) return;  // the whole group leaves together
  Floats x = Floats(p.in_addr);
  Floats y = Floats(p.out_addr);
  const uint first = (line / p.inner) * p.len * p.inner + line % p.inner;
  const uint xi = p.in_off + first, yi = p.out_off + first;
  float acc = UMW_NEG_INF;
  for (uint j = lid; j < p.len; j += WG) acc = umw_max_nan(acc, x.v[xi + j * p.inner]);
  lanes[lid] = acc;
  barrier();
  for (uint s = WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = umw_max_nan(lanes[lid], lanes[lid + s]);
    barrier();
  }
  const float m = lanes[0];
  barrier();  // everyone has read m before lanes is reused
  acc = 0.0f;
  for (uint j = lid; j < p.len; j += WG) acc += exp(x.v[xi + j * p.inner] - m);
  lanes[lid] = acc;
  barrier();
  for (uint s = WG / 2; s > 0; s >>= 1) {
    if (lid < s) lanes[lid] = lanes[lid] + lanes[lid + s];
    barrier();
  }
  const float sum = lanes[0];
  for (uint j = lid; j < p.len; j += WG) y.v[yi + j * p.inner] = umw_softmax_value(x.v[xi + j * p.inner], m, sum, p.log_out);
}
#endif
