/* occupancy_input family: an occupancy grid (or a strided patch view of one)
 * to the network input, one work-item per voxel. Contract: docs/KERNELS.md. */
#include "umwelt_occupancy_input.h"

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void occupancy_input(__global float* out, __global const uint* grid, __global const uint* passes,
                     ElementwiseParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint oo = p.out_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.out_s0, p.out_s1, p.out_s2, p.out_s3);
  const uint ao = p.a_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.a_s0, p.a_s1, p.a_s2, p.a_s3);
  const uint bo = p.b_off + umw_item_offset(i, p.items, p.d1, p.d2, p.d3, p.b_s0, p.b_s1, p.b_s2, p.b_s3);
  out[oo] = umw_occupancy(p.op, grid[ao], passes[bo]);
}
