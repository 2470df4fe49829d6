/* grid family: fill, read and write boxes of a ring-buffered, brick-major
 * dense grid (layout: kernels/shared/umwelt_grid.h). Contract: docs/KERNELS.md. */
#include "umwelt_grid.h"

/* Storage index of box item i, or 0xffffffff where the voxel lies outside the ROI. */
uint grid_cell(const GridBoxParams* p, uint i) {
  const uint x = i % p->ext_x;
  const uint t = i / p->ext_x;
  const uint y = t % p->ext_y;
  const uint z = t / p->ext_y;
  const int vx = p->lo_x + (int)x, vy = p->lo_y + (int)y, vz = p->lo_z + (int)z;
  if (vx < 0 || vy < 0 || vz < 0 || (uint)vx >= umw_grid_dim(p->grid_x) || (uint)vy >= umw_grid_dim(p->grid_y) ||
      (uint)vz >= umw_grid_dim(p->grid_z))
    return 0xffffffffu;
  return umw_grid_voxel((uint)vx, (uint)vy, (uint)vz, p->grid_x, p->grid_y, p->grid_z);
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void grid_fill(__global uint* grid, GridBoxParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint cell = grid_cell(&p, i);
  if (cell != 0xffffffffu) grid[p.grid_off + cell] = p.value;
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void grid_read(__global const uint* grid, __global uint* dense, GridBoxParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint cell = grid_cell(&p, i);
  dense[p.dense_off + i] = cell != 0xffffffffu ? grid[p.grid_off + cell] : 0u;
}

__kernel __attribute__((reqd_work_group_size(UMW_WG, 1, 1)))
void grid_write(__global uint* grid, __global const uint* dense, GridBoxParams p) {
  const uint i = p.base + (uint)get_global_id(0);
  if (i >= p.items) return;
  const uint cell = grid_cell(&p, i);
  if (cell != 0xffffffffu) grid[p.grid_off + cell] = dense[p.dense_off + i];
}
