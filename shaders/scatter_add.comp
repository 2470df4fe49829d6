#version 450
// scatter_add family: grid[idx[i]] += value with 32-bit atomics, so the grid
// does not depend on invocation order. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#if defined(UMW_ENTRY_scatter_add)
layout(push_constant) uniform Params {
  uvec2 idx_addr, val_addr, grid_addr, dropped_addr;
  uint base, items, idx_off, val_off, grid_off, grid_size, has_values, dropped_off;
} p;
void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint cell = Uints(p.idx_addr).v[p.idx_off + i];
  if (cell >= p.grid_size) {
    atomicAdd(Uints(p.dropped_addr).v[p.dropped_off], 1u);
    return;
  }
  atomicAdd(Uints(p.grid_addr).v[p.grid_off + cell], p.has_values != 0u ? Uints(p.val_addr).v[p.val_off + i] : 1u);
}
#endif
