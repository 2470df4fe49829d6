#version 450
// elementwise family: fill, copy, unary, binary (one entry per SPIR-V module,
// selected by -DUMW_ENTRY_<name>). Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#if defined(UMW_ENTRY_fill)
layout(push_constant) uniform Params { uvec2 out_addr; uint base, items, out_off, value_bits; } p;
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  Uints(p.out_addr).v[p.out_off + i] = p.value_bits;
}
#endif

#if defined(UMW_ENTRY_copy)
layout(push_constant) uniform Params { uvec2 in_addr, out_addr; uint base, items, in_off, out_off; } p;
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  Uints(p.out_addr).v[p.out_off + i] = Uints(p.in_addr).v[p.in_off + i];
}
#endif

#if defined(UMW_ENTRY_unary) || defined(UMW_ENTRY_binary)
layout(push_constant) uniform Params {
#if defined(UMW_ENTRY_unary)
  uvec2 out_addr, a_addr;
#else
  uvec2 out_addr, a_addr, b_addr;
#endif
  uint base, items, op, d1, d2, d3;
  uint out_off, out_s0, out_s1, out_s2, out_s3;
  uint a_off, a_s0, a_s1, a_s2, a_s3;
  uint b_off, b_s0, b_s1, b_s2, b_s3;
  float alpha, beta;
} p;
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint oo = p.out_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
  const uint ao = p.a_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
#if defined(UMW_ENTRY_unary)
  Floats(p.out_addr).v[oo] = umw_unary(p.op, Floats(p.a_addr).v[ao], p.alpha, p.beta);
#else
  const uint bo = p.b_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
  Floats(p.out_addr).v[oo] = umw_binary(p.op, Floats(p.a_addr).v[ao], Floats(p.b_addr).v[bo]);
#endif
}
#endif
