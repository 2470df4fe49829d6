#version 450
// scatter_add family: grid[idx[i]] += value with 32-bit atomics, so the grid
// does not depend on invocation order. Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "scatter_add_params.glsl"  // the push-constant blocks (generated from the family declaration)

#if defined(UMW_ENTRY_scatter_add)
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
