#version 450
// elementwise family: fill, copy, unary, binary (one entry per SPIR-V module,
// selected by -DUMW_ENTRY_<name>). Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "elementwise_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_fill)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  Uints(p.out_addr).v[p.out_off + i] = p.value_bits;
}
#endif

#if defined(UMW_ENTRY_copy)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  Uints(p.out_addr).v[p.out_off + i] = Uints(p.in_addr).v[p.in_off + i];
}
#endif

#if defined(UMW_ENTRY_unary) || defined(UMW_ENTRY_binary)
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
