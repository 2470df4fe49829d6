#version 450
// grid family: fill, read and write boxes of a ring-buffered, brick-major
// dense grid (layout: kernels/shared/umwelt_ray.h). Contract: docs/KERNELS.md.
#extension GL_GOOGLE_include_directive : require
// umwelt_ray.h declares 64-bit helpers for the traversal; the grid entries do
// not call them, so the SPIR-V needs no Int64 capability.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "common.glsl"
#include "umwelt_ray.h"

#if defined(UMW_ENTRY_grid_fill)
layout(push_constant) uniform Params {
  uvec2 grid_addr;
#else
layout(push_constant) uniform Params {
  uvec2 grid_addr, dense_addr;
#endif
  uint base, items;
  uint dim_x, dim_y, dim_z;
  uint ring_x, ring_y, ring_z;
  uint nbx, nby, bz_shift;
  int lo_x, lo_y, lo_z;
  uint ext_x, ext_y, ext_z;
  uint grid_off, dense_off, value;
} p;

// Storage index of box item i, or 0xffffffff where the voxel lies outside the ROI.
uint grid_cell(uint i) {
  const uint x = i % p.ext_x;
  const uint t = i / p.ext_x;
  const uint y = t % p.ext_y;
  const uint z = t / p.ext_y;
  const int vx = p.lo_x + int(x), vy = p.lo_y + int(y), vz = p.lo_z + int(z);
  if (vx < 0 || vy < 0 || vz < 0 || uint(vx) >= p.dim_x || uint(vy) >= p.dim_y || uint(vz) >= p.dim_z)
    return 0xffffffffu;
  return umw_grid_index(umw_grid_wrap(uint(vx), p.ring_x, p.dim_x), umw_grid_wrap(uint(vy), p.ring_y, p.dim_y),
                        umw_grid_wrap(uint(vz), p.ring_z, p.dim_z), p.nbx, p.nby, p.bz_shift);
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
