/* umwelt dense grids: storage layout, the one grid geometry encoding every
 * family uses, and the grid family's parameters. Shared by OpenCL C, GLSL and C++.
 *
 * ---- Grid storage ---------------------------------------------------------
 * A dense grid covers an axis-aligned region of interest (ROI) of dim voxels
 * per axis. ROI voxel v (0 <= v < dim) is stored at physical coordinate
 * p = (v + ring) mod dim: scrolling the ROI by whole voxels changes `ring`
 * (and clears the voxels that left), never moves the kept data. Storage is
 * brick-major: bricks of 8 x 8 x 8 voxels (8 x 8 x 1 for 2-D grids, dims z == 1),
 * bricks in x-fastest order, voxels in a brick x-fastest, so a ray stays in
 * one 2 KiB brick per channel for several steps.
 *
 * ---- Grid geometry in kernel parameters -----------------------------------
 * One encoding, UMW_GRID_FIELDS, in GridBoxParams, RayParams,
 * ElevationRaysParams, LabelProjectParams and LabelBlocksParams: per axis one
 * word dims | ring << 16. The host checks every geometry with one function
 * and one set of limits (runtime/src/grid.cpp, docs/RAYCAST.md): dims
 * 1..UMW_GRID_MAX_DIM, ring < dims, storage < 2^32.
 * Bricks and the 2-D layout follow from dims.
 */
#ifndef UMWELT_GRID_H
#define UMWELT_GRID_H
#include "umwelt_abi.h"
#if defined(__cplusplus)
namespace umwelt::abi {
#endif

#define UMW_BRICK_SHIFT 3u
#define UMW_BRICK_MASK 7u
/* Voxels per axis at most: the traversal's fixed point covers 2^14 voxels from roi_min. */
#define UMW_GRID_MAX_DIM 16384u

/* Bricks along an axis of `dim` voxels. */
UMW_FN uint umw_grid_bricks(uint dim) { return (dim + UMW_BRICK_MASK) >> UMW_BRICK_SHIFT; }

/* Storage index of physical coordinate p (already ring-shifted). nbx, nby:
 * bricks along x and y; bz_shift: 3 for 3-D grids, 0 for 2-D grids (pz = 0). */
UMW_FN uint umw_grid_index(uint px, uint py, uint pz, uint nbx, uint nby, uint bz_shift) {
  const uint bx = px >> UMW_BRICK_SHIFT, by = py >> UMW_BRICK_SHIFT, bz = pz >> bz_shift;
  const uint brick = (bz * nby + by) * nbx + bx;
  const uint zmask = (1u << bz_shift) - 1u;
  const uint inner = (((pz & zmask) << UMW_BRICK_SHIFT) | (py & UMW_BRICK_MASK)) << UMW_BRICK_SHIFT | (px & UMW_BRICK_MASK);
  return (brick << (UMW_BRICK_SHIFT + UMW_BRICK_SHIFT + bz_shift)) | inner;
}

/* Physical coordinate of ROI coordinate v (0 <= v < dim) with ring offset r (0 <= r < dim). */
UMW_FN uint umw_grid_wrap(uint v, uint r, uint dim) {
  const uint p = v + r;
  return p >= dim ? p - dim : p;
}

/* ---- the encoded geometry -------------------------------------------- */
#define UMW_GRID_FIELDS(U) U(grid_x) U(grid_y) U(grid_z)
UMW_FN uint umw_grid_encode(uint dim, uint ring) { return dim | (ring << 16); }
UMW_FN uint umw_grid_dim(uint g) { return g & 0xffffu; }
UMW_FN uint umw_grid_ring(uint g) { return g >> 16; }
/* The brick depth shift of a grid whose z axis is encoded as gz: 0 for 2-D grids. */
UMW_FN uint umw_grid_bz_shift(uint gz) { return umw_grid_dim(gz) == 1u ? 0u : UMW_BRICK_SHIFT; }

/* Storage index of ROI voxel v (0 <= v < dims) of the grid encoded as gx, gy, gz. */
UMW_FN uint umw_grid_voxel(uint vx, uint vy, uint vz, uint gx, uint gy, uint gz) {
  return umw_grid_index(umw_grid_wrap(vx, umw_grid_ring(gx), umw_grid_dim(gx)),
                        umw_grid_wrap(vy, umw_grid_ring(gy), umw_grid_dim(gy)),
                        umw_grid_wrap(vz, umw_grid_ring(gz), umw_grid_dim(gz)), umw_grid_bricks(umw_grid_dim(gx)),
                        umw_grid_bricks(umw_grid_dim(gy)), umw_grid_bz_shift(gz));
}

/* ---- grid family ------------------------------------------------------- */
/* A box of ext_x * ext_y * ext_z ROI voxels starting at ROI voxel lo (x
 * fastest), one item per box voxel. grid_fill: every box voxel = value (the
 * host clips the box to the ROI first). grid_read: dense[dense_off + i] = the
 * voxel, 0 where it lies outside the ROI. grid_write: the voxel =
 * dense[dense_off + i] where it lies inside the ROI. */
#define UMW_FIELDS_GridBoxParams(U, I, F)                                                                     \
  U(base) U(items) UMW_GRID_FIELDS(U) I(lo_x) I(lo_y) I(lo_z) U(ext_x) U(ext_y) U(ext_z) U(grid_off) \
  U(dense_off) U(value)
UMW_PARAMS(GridBoxParams)

#if defined(__cplusplus)
}  // namespace umwelt::abi
#endif
#endif /* UMWELT_GRID_H */
