#pragma once
// Naive reference for the grid family (docs/KERNELS.md, "grid"): the storage
// index of a ring-buffered, brick-major grid written out from the contract,
// sharing nothing with the runtime, and the box operations voxel by voxel.
#include <array>
#include <cstdint>
#include <vector>

namespace umwelt::naive {

struct GridShape {
  std::array<std::uint32_t, 3> dims{1, 1, 1};
  std::array<std::uint32_t, 3> ring{0, 0, 0};
  bool flat() const { return dims[2] == 1; }
  std::uint32_t bricks(int a) const { return (dims[static_cast<std::size_t>(a)] + 7) / 8; }
  std::size_t brick_voxels() const { return flat() ? 64 : 512; }
  std::size_t storage() const {
    return std::size_t{bricks(0)} * bricks(1) * (flat() ? 1 : bricks(2)) * brick_voxels();
  }
  bool inside(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < dims[0] && y < dims[1] && z < dims[2];
  }
  // ROI voxel v is at physical (v + ring) mod dims; bricks x-fastest, voxels
  // in a brick x-fastest; 2-D grids have one layer of 8 x 8 bricks.
  std::size_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::int64_t v[3] = {x, y, z};
    std::size_t p[3];
    for (std::size_t a = 0; a < 3; ++a) p[a] = static_cast<std::size_t>((v[a] + ring[a]) % dims[a]);
    const std::size_t bd = flat() ? 1 : 8;
    const std::size_t brick = (p[2] / bd * bricks(1) + p[1] / 8) * bricks(0) + p[0] / 8;
    const std::size_t inner = ((p[2] % bd) * 8 + p[1] % 8) * 8 + p[0] % 8;
    return brick * brick_voxels() + inner;
  }
};

// out[z][y][x] (x fastest) of the box at lo with extent ext; 0 outside the ROI.
inline std::vector<std::uint32_t> grid_read(const GridShape& g, const std::vector<std::uint32_t>& storage,
                                            const std::array<std::int64_t, 3>& lo,
                                            const std::array<std::size_t, 3>& ext) {
  std::vector<std::uint32_t> out;
  for (std::size_t z = 0; z < ext[2]; ++z)
    for (std::size_t y = 0; y < ext[1]; ++y)
      for (std::size_t x = 0; x < ext[0]; ++x) {
        const std::int64_t vx = lo[0] + std::int64_t(x), vy = lo[1] + std::int64_t(y), vz = lo[2] + std::int64_t(z);
        out.push_back(g.inside(vx, vy, vz) ? storage[g.index(vx, vy, vz)] : 0u);
      }
  return out;
}

inline void grid_write(const GridShape& g, std::vector<std::uint32_t>& storage, const std::array<std::int64_t, 3>& lo,
                       const std::array<std::size_t, 3>& ext, const std::vector<std::uint32_t>& in) {
  std::size_t i = 0;
  for (std::size_t z = 0; z < ext[2]; ++z)
    for (std::size_t y = 0; y < ext[1]; ++y)
      for (std::size_t x = 0; x < ext[0]; ++x, ++i) {
        const std::int64_t vx = lo[0] + std::int64_t(x), vy = lo[1] + std::int64_t(y), vz = lo[2] + std::int64_t(z);
        if (g.inside(vx, vy, vz)) storage[g.index(vx, vy, vz)] = in[i];
      }
}

// Every ROI voxel in [lo, hi) = value.
inline void grid_fill(const GridShape& g, std::vector<std::uint32_t>& storage, const std::array<std::int64_t, 3>& lo,
                      const std::array<std::int64_t, 3>& hi, std::uint32_t value) {
  for (std::int64_t z = lo[2]; z < hi[2]; ++z)
    for (std::int64_t y = lo[1]; y < hi[1]; ++y)
      for (std::int64_t x = lo[0]; x < hi[0]; ++x)
        if (g.inside(x, y, z)) storage[g.index(x, y, z)] = value;
}

}  // namespace umwelt::naive
