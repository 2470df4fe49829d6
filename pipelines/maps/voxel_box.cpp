#include "umwelt/maps/voxel_box.hpp"

#include <algorithm>
#include <bit>

namespace umwelt::maps {

VoxelBox box_intersection(const VoxelBox& a, const VoxelBox& b) {
  VoxelBox r;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const std::int64_t lo = std::max<std::int64_t>(a.lo[k], b.lo[k]);
    const std::int64_t hi = std::min(a.hi(i), b.hi(i));
    r.lo[k] = static_cast<std::int32_t>(lo);
    r.size[k] = hi > lo ? static_cast<std::uint32_t>(hi - lo) : 0u;
  }
  if (r.empty()) r.size = {0, 0, 0};
  return r;
}

std::vector<VoxelBox> box_minus(const VoxelBox& a, const VoxelBox& b) {
  std::vector<VoxelBox> out;
  if (a.empty()) return out;
  if (box_intersection(a, b).empty()) {
    out.push_back(a);
    return out;
  }
  // Peel the parts of `a` below and above `b` off one axis at a time; what is
  // left of `rest` shrinks to the intersection.
  VoxelBox rest = a;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (rest.lo[k] < b.lo[k]) {
      VoxelBox below = rest;
      below.size[k] = static_cast<std::uint32_t>(b.lo[k] - rest.lo[k]);
      out.push_back(below);
      rest.size[k] = static_cast<std::uint32_t>(rest.hi(i) - b.lo[k]);
      rest.lo[k] = b.lo[k];
    }
    if (rest.hi(i) > b.hi(i)) {
      VoxelBox above = rest;
      above.lo[k] = static_cast<std::int32_t>(b.hi(i));
      above.size[k] = static_cast<std::uint32_t>(rest.hi(i) - b.hi(i));
      out.push_back(above);
      rest.size[k] = static_cast<std::uint32_t>(b.hi(i) - rest.lo[k]);
    }
  }
  return out;
}

std::vector<float> DenseBlock::as_f32() const {
  std::vector<float> out(bits.size());
  for (std::size_t i = 0; i < bits.size(); ++i) out[i] = std::bit_cast<float>(bits[i]);
  return out;
}

}  // namespace umwelt::maps
