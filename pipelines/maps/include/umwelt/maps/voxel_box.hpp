#pragma once
// World-aligned integer voxel boxes and dense host blocks, shared by the
// dense scrolling grid (VoxelGrid) and the OpenVDB store (VdbStore).
//
// Global voxel (i, j, k) covers world [i, i+1) x [j, j+1) x [k, k+1) times the
// resolution; a world point w lies in voxel floor(w / resolution), computed in
// double, so a point has the same global voxel whatever map origin is chosen
// (world positions are double: UTM coordinates need it, float32 has a 0.5 m
// step at 4.5e6 m).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::maps {

using VoxelCoord = std::array<std::int32_t, 3>;  // global voxel (x, y, z)
using WorldPoint = std::array<double, 3>;        // world position, metres

struct VoxelBox {
  VoxelCoord lo{0, 0, 0};
  std::array<std::uint32_t, 3> size{0, 0, 0};

  std::size_t count() const { return std::size_t{size[0]} * size[1] * size[2]; }
  bool empty() const { return count() == 0; }
  std::int64_t hi(int axis) const {
    return std::int64_t{lo[static_cast<std::size_t>(axis)]} + size[static_cast<std::size_t>(axis)];
  }
  bool contains(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x >= lo[0] && y >= lo[1] && z >= lo[2] && x < hi(0) && y < hi(1) && z < hi(2);
  }
  // Index of global voxel (x, y, z) in a dense block of this box (x fastest).
  std::size_t offset(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return (static_cast<std::size_t>(z - lo[2]) * size[1] + static_cast<std::size_t>(y - lo[1])) * size[0] +
           static_cast<std::size_t>(x - lo[0]);
  }
  bool operator==(const VoxelBox&) const = default;
};

// The voxels of `a` not in `b`, as at most 6 disjoint boxes (axis by axis).
UMWELT_API std::vector<VoxelBox> box_minus(const VoxelBox& a, const VoxelBox& b);
// The voxels in both (empty size when disjoint).
UMWELT_API VoxelBox box_intersection(const VoxelBox& a, const VoxelBox& b);

inline VoxelCoord world_to_voxel(const WorldPoint& w, double resolution) {
  VoxelCoord v{};
  for (std::size_t a = 0; a < 3; ++a) v[a] = static_cast<std::int32_t>(std::floor(w[a] / resolution));
  return v;
}

// The world position of a global voxel's low corner.
inline WorldPoint voxel_to_world(const VoxelCoord& v, double resolution) {
  return {v[0] * resolution, v[1] * resolution, v[2] * resolution};
}

// The size^3 box centred on the voxel of world_center: voxels c - size/2 ..
// c - size/2 + size - 1 per axis.
inline VoxelBox patch_box(const WorldPoint& world_center, double resolution, std::uint32_t size) {
  VoxelBox b;
  const VoxelCoord c = world_to_voxel(world_center, resolution);
  for (std::size_t a = 0; a < 3; ++a) b.lo[a] = c[a] - static_cast<std::int32_t>(size / 2);
  b.size = {size, size, size};
  return b;
}

// A dense host block of one channel: box.count() voxels in z, y, x order
// (x fastest), each as its 32 bits (u32, i32 or f32, `dtype` says which).
struct UMWELT_API DenseBlock {
  VoxelBox box;
  DType dtype = DType::u32;
  std::vector<std::uint32_t> bits;

  std::uint32_t at(std::int64_t x, std::int64_t y, std::int64_t z) const { return bits[box.offset(x, y, z)]; }
  std::vector<float> as_f32() const;
};

}  // namespace umwelt::maps
