#version 450
// occupancy_input family: the same arithmetic as kernels/occupancy_input.cl.
// Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#if defined(UMW_ENTRY_occupancy_input)
layout(push_constant) uniform Params {
  uvec2 out_addr, grid_addr, passes_addr;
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
  const uint bo = p.b_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
  Floats(p.out_addr).v[oo] = umw_occupancy(p.op, Uints(p.grid_addr).v[ao], Uints(p.passes_addr).v[bo]);
}
#endif
