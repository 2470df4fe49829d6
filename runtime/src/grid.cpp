// The one grid geometry of the grid, raycast and elevation families: its
// storage index (the shared umw_grid_index) and its one check, with one set
// of limits (docs/RAYCAST.md, "Grid geometry").
#include <cmath>
#include <limits>
#include <string>

#include "ops_support.hpp"
#include "umwelt/grid.hpp"
#include "umwelt_grid.h"

namespace umwelt {

std::size_t GridGeometry::index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
  namespace abi = umwelt::abi;
  return abi::umw_grid_index(abi::umw_grid_wrap(x, ring[0], dims[0]), abi::umw_grid_wrap(y, ring[1], dims[1]),
                             abi::umw_grid_wrap(z, ring[2], dims[2]), bricks(0), bricks(1),
                             two_d() ? 0u : UMW_BRICK_SHIFT);
}

namespace ops::support {

GridWords check_grid(const GridGeometry& g, const std::string& op) {
  if (!(g.resolution > 0.f) || !std::isfinite(g.resolution) || !std::isfinite(1.0f / g.resolution))
    fail(op, "grid resolution " + std::to_string(g.resolution) + " must be positive and finite");
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    if (!std::isfinite(g.roi_min[i])) fail(op, "grid roi_min[" + std::to_string(a) + "] must be finite");
    if (g.dims[i] < 1 || g.dims[i] > UMW_GRID_MAX_DIM)
      fail(op, "grid dims[" + std::to_string(a) + "] = " + std::to_string(g.dims[i]) + " must be 1.." +
                   std::to_string(UMW_GRID_MAX_DIM));
    if (g.ring[i] >= g.dims[i])
      fail(op, "grid ring[" + std::to_string(a) + "] = " + std::to_string(g.ring[i]) + " must be below dims[" +
                   std::to_string(a) + "] = " + std::to_string(g.dims[i]));
  }
  if (g.storage_size() > std::numeric_limits<std::uint32_t>::max())
    fail(op, "grid storage of " + std::to_string(g.storage_size()) + " elements exceeds the 2^32 a kernel indexes");
  return {abi::umw_grid_encode(g.dims[0], g.ring[0]), abi::umw_grid_encode(g.dims[1], g.ring[1]),
          abi::umw_grid_encode(g.dims[2], g.ring[2])};
}

GridWords check_grid_2d(const GridGeometry& g, const std::string& op, std::size_t channels) {
  if (g.dims[2] != 1) fail(op, "the grid must be 2-D (dims[2] == 1), got dims[2] = " + std::to_string(g.dims[2]));
  if (g.ring[2] != 0) fail(op, "ring[2] of a 2-D grid must be 0");
  const GridWords w = check_grid(g, op);
  if (g.storage_size() * channels > std::numeric_limits<std::uint32_t>::max())
    fail(op, "grid of " + std::to_string(g.storage_size()) + " cells exceeds what a kernel indexes");
  return w;
}

}  // namespace ops::support
}  // namespace umwelt
