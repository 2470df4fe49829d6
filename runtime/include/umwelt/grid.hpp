#pragma once
// Dense region-of-interest grids on the device: the geometry that the grid,
// raycast and elevation kernel families share. Storage is a ring buffer of
// 8x8x8 bricks (8x8 for 2-D grids); the layout and the exact traversal rules
// are in kernels/shared/umwelt_grid.h, umwelt_ray.h and docs/RAYCAST.md; the
// limits every op checks (dims 1..16384, ring < dims, storage < 2^32, a
// positive finite resolution, a finite roi_min) in docs/RAYCAST.md.
#include <array>
#include <cstddef>
#include <cstdint>

#include "umwelt/export.hpp"

namespace umwelt {

struct UMWELT_API GridGeometry {
  // World position of the low corner of ROI voxel (0, 0, 0), and the voxel edge.
  std::array<float, 3> roi_min{0.f, 0.f, 0.f};
  float resolution = 0.25f;
  // Voxels per axis. A 2-D grid (cells of an elevation map) has dims[2] == 1.
  std::array<std::uint32_t, 3> dims{0, 0, 0};
  // Ring offsets: ROI voxel v is stored at physical (v + ring) mod dims.
  std::array<std::uint32_t, 3> ring{0, 0, 0};

  bool two_d() const { return dims[2] == 1; }
  std::uint32_t bricks(int axis) const { return (dims[static_cast<std::size_t>(axis)] + 7u) / 8u; }
  // Storage elements of one channel (bricks are padded to whole bricks).
  std::size_t storage_size() const {
    const std::size_t brick = two_d() ? 64u : 512u;
    return std::size_t{bricks(0)} * bricks(1) * (two_d() ? 1u : bricks(2)) * brick;
  }
  std::size_t voxels() const { return std::size_t{dims[0]} * dims[1] * dims[2]; }
  // Storage index of ROI voxel (x, y, z); the caller keeps v < dims. The
  // layout of kernels/shared/umwelt_grid.h (umw_grid_index), for geometries
  // within the limits every grid op checks (storage_size() < 2^32).
  std::size_t index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const;
};

}  // namespace umwelt
