/* scatter_add family: grid[idx[i]] += value. Contract: docs/KERNELS.md.
 * 32-bit integer atomics (core since OpenCL 1.1) make the result independent
 * of the order in which work-items run. */
#include "umwelt_scatter_add.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void scatter_add(__global const uint* idx, __global const uint* val, __global uint* grid, __global uint* dropped,
                 ScatterAddParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint cell = idx[p.idx_off + i];
  if (cell >= p.grid_size) {
    atomic_inc(&dropped[p.dropped_off]);
    return;
  }
  atomic_add(&grid[p.grid_off + cell], p.has_values ? val[p.val_off + i] : 1u);
}
