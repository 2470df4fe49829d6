#pragma once
// A dense scrolling voxel grid on a Context: the region of interest (ROI)
// that follows the vehicle (thesis 3.3.4). Channels (hit and pass counters,
// optional log-odds and per-scan marks) are ring-buffered brick grids
// (umwelt/grid.hpp); scrolling by whole voxels moves the ring offsets and
// clears only the voxels that entered the ROI, never copying kept data.
// With a VdbStore attached, voxels that leave are written to it first and
// voxels that enter are loaded from it, so nothing seen is lost.
// Semantics: docs/MAPS.md.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/maps/voxel_box.hpp"
#include "umwelt/raycast.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::maps {

class VdbStore;

struct ChannelSpec {
  std::string name;
  DType dtype = DType::u32;
  // The bits of a voxel nothing has touched: what a new grid, clear() and the
  // voxels a scroll brings in hold. 0 for counters and log-odds; an elevation
  // map's heights use +inf / -inf (unknown). The VDB store keeps only
  // channels whose empty value is 0.
  std::uint32_t empty_bits = 0;
  // Values per voxel: a channel of n components is one [n, storage_size()]
  // tensor (e.g. a semantic map's K class sums), component c at c * storage_size().
  // The VDB store keeps single-component channels only.
  std::uint32_t components = 1;
};

// hits (u32), passes (u32), optionally log_odds (f32) and marks (u32, the
// per-scan update rule's scratch).
UMWELT_API std::vector<ChannelSpec> counter_channels(bool log_odds = false, bool marks = false);

// World positions are double (WorldPoint). Each grid keeps a world origin, a
// whole number of voxels in double precision; the device (GridGeometry's
// float roi_min, the f32 points the kernels take) works relative to it, so
// the float magnitudes stay those of the ROI even at UTM coordinates, and a
// map at (589 000, 4 477 000) equals the same map at (0, 0). Global voxel
// coordinates (origin(), roi(), VoxelBox, the VDB store) do not depend on it.
class UMWELT_API VoxelGrid {
 public:
  // geometry.roi_min is relative to world_origin; both are rounded to whole
  // voxels of the resolution (the grid is world-aligned); geometry.ring is kept.
  VoxelGrid(Context& ctx, const GridGeometry& geometry, std::vector<ChannelSpec> channels = counter_channels(),
            const WorldPoint& world_origin = {0, 0, 0});
  // The ROI whose centre voxel (origin + dims / 2) holds `center`. The world
  // origin is that voxel's low corner unless one is given (rounded to whole voxels).
  VoxelGrid(Context& ctx, const WorldPoint& center, float resolution, const std::array<std::uint32_t, 3>& dims,
            std::vector<ChannelSpec> channels = counter_channels(),
            const std::optional<WorldPoint>& world_origin = std::nullopt);

  Context& context() const { return *ctx_; }
  // What the kernels take: roi_min is relative to world_origin().
  const GridGeometry& geometry() const { return geom_; }
  // Global voxel of ROI voxel (0, 0, 0):
  // geometry().roi_min = origin * resolution - world_origin().
  const VoxelCoord& origin() const { return origin_; }
  // The double-precision origin of the device coordinates (whole voxels).
  WorldPoint world_origin() const { return voxel_to_world(world_origin_, geom_.resolution); }
  // A world position as the device sees it: relative to world_origin(), in float.
  std::array<float, 3> to_local(const WorldPoint& world) const;
  VoxelBox roi() const;
  const std::vector<ChannelSpec>& channels() const { return specs_; }
  bool has_channel(const std::string& name) const;
  // The channel's storage (GridGeometry::storage_size() elements per
  // component, [components, storage_size()] when more than one), for kernels.
  const Tensor& channel(const std::string& name) const;
  // One component of a channel: a view of storage_size() elements.
  Tensor component(const std::string& name, std::uint32_t component) const;

  // Moves the ROI by whole voxels. Kept voxels stay where they are in memory
  // (only ring and roi_min change); voxels that entered are cleared (grid_fill
  // of the slabs) or, with a store, loaded from it; a shift of at least the
  // grid size along an axis clears (or loads) everything. With a store, the
  // voxels that left are written to it first.
  void scroll(std::int32_t dx, std::int32_t dy, std::int32_t dz);
  // Scrolls so that world `position` is in the centre voxel, along each axis
  // where it is more than `slack` voxels away from it (never along z of a 2-D
  // grid). Returns whether the ROI moved.
  bool scroll_to(const WorldPoint& position, std::uint32_t slack = 0);

  // Dense copy of global box `box` (zeros outside the ROI) of one component: host or device.
  DenseBlock read(const std::string& channel, const VoxelBox& box, std::uint32_t component = 0) const;
  Tensor read_tensor(const std::string& channel, const VoxelBox& box,
                     std::uint32_t component = 0) const;  // [D, H, W], the channel's dtype
  // Writes the block's voxels that lie inside the ROI (the rest is ignored).
  void write(const std::string& channel, const DenseBlock& block, std::uint32_t component = 0);
  void clear();  // every channel to its empty value (nothing is written to the store)

  // Device bytes of the channels, and what a grid of this geometry would need.
  std::uint64_t bytes() const;
  static std::uint64_t bytes_for(const GridGeometry& geometry, const std::vector<ChannelSpec>& channels);
  // Traffic with the store (scrolls, spill(), load_from_store()) goes in slabs
  // of at most this many voxels, so the device and host copies it needs stay
  // bounded (16 MiB of a 32-bit channel) however large the ROI.
  static constexpr std::size_t store_slab_voxels = std::size_t{4} << 20;

  // Spill store (not owned; nullptr detaches). Attaching loads nothing.
  void set_store(VdbStore* store);
  VdbStore* store() const { return store_; }
  void spill();              // every ROI voxel of every channel into the store
  void load_from_store();    // every ROI voxel of every channel from the store

  // ---- ray insertion -------------------------------------------------------
  // Casts one scan into the grid (ops::ray_count, docs/RAYCAST.md): points
  // [n, 3] and origins [n, 3] or one [1, 3] sensor position, world metres. The
  // hits / passes counters get every ray (the per-ray rule: Beta density,
  // porosity); with a log_odds channel (and marks) each voxel the scan touched
  // is also updated once (the per-scan rule of OctoMap's insertPointCloud:
  // occupied if a ray ended in it, else free). Rays outside the ROI's reach
  // are clipped; bad ones are dropped and counted. Blocks until the scan is
  // in, and returns its counters (indexed by ops::RayStat).
  using ScanStats = std::array<std::uint32_t, ops::kRayStats>;
  // World positions, x, y, z triples in double: the world origin is taken
  // off in double on the host before they become f32 for the device.
  ScanStats insert_scan(std::span<const double> points, std::span<const double> origins,
                        const ops::RayOptions& options = {}, const ops::LogOddsParams& log_odds = {});
  // Device tensors, f32, already relative to world_origin() (to_local()).
  ScanStats insert_scan(const Tensor& points, const Tensor& origins, const ops::RayOptions& options = {},
                        const ops::LogOddsParams& log_odds = {});
  // Scans inserted so far.
  std::uint64_t scans() const { return scans_; }

 private:
  void init(std::vector<ChannelSpec> channels);
  void update_roi_min();
  std::size_t find(const std::string& name) const;

  Context* ctx_;
  GridGeometry geom_;
  VoxelCoord origin_{0, 0, 0};
  VoxelCoord world_origin_{0, 0, 0};  // in voxels
  std::vector<ChannelSpec> specs_;
  std::vector<Tensor> tensors_;
  VdbStore* store_ = nullptr;
  Tensor touched_, stats_;      // per-scan touched list, ray counters (allocated on first use)
  std::uint32_t scan_mark_ = 0;  // the marks channel's current scan number
  std::uint64_t scans_ = 0;
};

// A dense size^3 patch around world_center (maps::patch_box, world metres): voxels from the
// dense grid where its ROI holds them, from the store elsewhere (zeros where
// neither has them, or where store is nullptr).
UMWELT_API DenseBlock extract_patch(const VoxelGrid& grid, const VdbStore* store, const std::string& channel,
                                    const WorldPoint& world_center, std::uint32_t size = 32);

// x, y, z triples of world positions relative to world_origin (taken off in
// double), as the f32 the device takes.
UMWELT_API std::vector<float> local_f32(std::span<const double> xyz, const WorldPoint& world_origin);

}  // namespace umwelt::maps
