#version 450
// occupancy_input family: the same arithmetic as kernels/occupancy_input.cl.
// Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "occupancy_input_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_occupancy_input)
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint oo = p.out_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
  const uint ao = p.a_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
  const uint bo = p.b_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
  Floats(p.out_addr).v[oo] = umw_occupancy(p.op, Uints(p.grid_addr).v[ao], Uints(p.passes_addr).v[bo]);
}
#endif
