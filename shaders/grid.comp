#version 450
// grid family: fill, read and write boxes of a ring-buffered, brick-major
// dense grid (layout: kernels/shared/umwelt_grid.h). Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "grid_params.glsl"  // the push-constant blocks (generated from the family declaration)

// Storage index of box item i, or 0xffffffff where the voxel lies outside the ROI.
uint grid_cell(uint i) {
  const uint x = i % p.ext_x;
  const uint t = i / p.ext_x;
  const uint y = t % p.ext_y;
  const uint z = t / p.ext_y;
  const int vx = p.lo_x + int(x), vy = p.lo_y + int(y), vz = p.lo_z + int(z);
  if (vx < 0 || vy < 0 || vz < 0 || uint(vx) >= umw_grid_dim(p.grid_x) || uint(vy) >= umw_grid_dim(p.grid_y) ||
      uint(vz) >= umw_grid_dim(p.grid_z))
    return 0xffffffffu;
  return umw_grid_voxel(uint(vx), uint(vy), uint(vz), p.grid_x, p.grid_y, p.grid_z);
}

void main() {
  const uint i = umw_item(p.base);
  if (i >= p.items) return;
  const uint cell = grid_cell(i);
#if defined(UMW_ENTRY_grid_fill)
  if (cell != 0xffffffffu) Uints(p.grid_addr).v[p.grid_off + cell] = p.value;
#elif defined(UMW_ENTRY_grid_read)
  Uints(p.dense_addr).v[p.dense_off + i] = cell != 0xffffffffu ? Uints(p.grid_addr).v[p.grid_off + cell] : 0u;
#elif defined(UMW_ENTRY_grid_write)
  if (cell != 0xffffffffu) Uints(p.grid_addr).v[p.grid_off + cell] = Uints(p.dense_addr).v[p.dense_off + i];
#endif
}
