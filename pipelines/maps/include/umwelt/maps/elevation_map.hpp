#pragma once
// A scrolling 2.5-D elevation map (thesis 5.3.3): per 2-D cell the running
// minimum and maximum height that lidar rays support, folded in scan by scan
// by the elevation kernels (ops::elevation_rays / elevation_merge; the rules:
// docs/ELEVATION.md), on a 2-D VoxelGrid whose ROI follows the vehicle. Cells
// that scroll in are unknown (+inf / -inf).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "umwelt/elevation.hpp"
#include "umwelt/export.hpp"
#include "umwelt/maps/voxel_grid.hpp"

namespace umwelt::maps {

class UMWELT_API ElevationMap {
 public:
  using ScanStats = std::array<std::uint32_t, ops::kElevationStats>;

  // cells_x * cells_y cells of `resolution` metres, centred on `center`
  // (world metres, double; center's z only sets the fixed-point reference).
  // The world origin (the grid's, see VoxelGrid) is the centre cell's corner
  // at z = 0 unless one is given; heights are z above its z, so world z by
  // default (float has a 1 mm step up to 8 km: heights need no shift).
  // `extra` channels ride on the same grid and scroll with the heights (a
  // semantic map's class sums); their names must differ from min_z / max_z.
  ElevationMap(Context& ctx, const WorldPoint& center, float resolution, std::uint32_t cells_x, std::uint32_t cells_y,
               const std::optional<WorldPoint>& world_origin = std::nullopt, std::vector<ChannelSpec> extra = {});

  const VoxelGrid& grid() const { return grid_; }
  const GridGeometry& geometry() const { return grid_.geometry(); }
  WorldPoint world_origin() const { return grid_.world_origin(); }

  // One scan: rays from origins ([n, 3] or [1, 3]) to points ([n, 3]), world
  // metres as x, y, z triples in double, folded into the map by one merge.
  // Blocks; returns the scan's ray counters.
  ScanStats insert_scan(std::span<const double> points, std::span<const double> origins,
                        const ops::ElevationRayOptions& options = {});
  // Device tensors, f32, relative to world_origin().
  ScanStats insert_scan(const Tensor& points, const Tensor& origins, const ops::ElevationRayOptions& options = {});

  // Keeps world `position` near the centre cell (never moves in z); between scans.
  bool scroll_to(const WorldPoint& position, std::uint32_t slack = 0) {
    return grid_.scroll_to(position, slack);
  }
  void scroll(std::int32_t dx, std::int32_t dy) { grid_.scroll(dx, dy, 0); }

  // Heights of the cells of a global box inside roi() (one z layer), x
  // fastest, above world_origin()[2]; min +inf / max -inf where a cell is unknown.
  VoxelBox roi() const { return grid_.roi(); }
  std::vector<float> min_z(const VoxelBox& box) const { return grid_.read("min_z", box).as_f32(); }
  std::vector<float> max_z(const VoxelBox& box) const { return grid_.read("max_z", box).as_f32(); }

 private:
  VoxelGrid grid_;
  Tensor scan_, stats_;
};

}  // namespace umwelt::maps
