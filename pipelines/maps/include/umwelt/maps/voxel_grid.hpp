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
};

// hits (u32), passes (u32), optionally log_odds (f32) and marks (u32, the
// per-scan update rule's scratch).
UMWELT_API std::vector<ChannelSpec> counter_channels(bool log_odds = false, bool marks = false);

class UMWELT_API VoxelGrid {
 public:
  // geometry.roi_min is rounded to whole voxels of the resolution (the grid is
  // world-aligned); geometry.ring is kept.
  VoxelGrid(Context& ctx, const GridGeometry& geometry, std::vector<ChannelSpec> channels = counter_channels());
  // The ROI whose centre voxel (origin + dims / 2) holds `center`.
  VoxelGrid(Context& ctx, const std::array<float, 3>& center, float resolution, const std::array<std::uint32_t, 3>& dims,
            std::vector<ChannelSpec> channels = counter_channels());

  Context& context() const { return *ctx_; }
  const GridGeometry& geometry() const { return geom_; }
  // Global voxel of ROI voxel (0, 0, 0); geometry().roi_min = origin * resolution.
  const VoxelCoord& origin() const { return origin_; }
  VoxelBox roi() const;
  const std::vector<ChannelSpec>& channels() const { return specs_; }
  bool has_channel(const std::string& name) const;
  // The channel's storage (GridGeometry::storage_size() elements), for kernels.
  const Tensor& channel(const std::string& name) const;

  // Moves the ROI by whole voxels. Kept voxels stay where they are in memory
  // (only ring and roi_min change); voxels that entered are cleared (grid_fill
  // of the slabs) or, with a store, loaded from it; a shift of at least the
  // grid size along an axis clears (or loads) everything. With a store, the
  // voxels that left are written to it first.
  void scroll(std::int32_t dx, std::int32_t dy, std::int32_t dz);
  // Scrolls so that `position` is in the centre voxel, along each axis where
  // it is more than `slack` voxels away from it (never along z of a 2-D grid).
  // Returns whether the ROI moved.
  bool scroll_to(const std::array<float, 3>& position, std::uint32_t slack = 0);

  // Dense copy of global box `box` (zeros outside the ROI): host or device.
  DenseBlock read(const std::string& channel, const VoxelBox& box) const;
  Tensor read_tensor(const std::string& channel, const VoxelBox& box) const;  // [D, H, W], the channel's dtype
  // Writes the block's voxels that lie inside the ROI (the rest is ignored).
  void write(const std::string& channel, const DenseBlock& block);
  void clear();  // every channel to its empty value (nothing is written to the store)

  // Device bytes of the channels, and what a grid of this geometry would need.
  std::uint64_t bytes() const;
  static std::uint64_t bytes_for(const GridGeometry& geometry, const std::vector<ChannelSpec>& channels);

  // Spill store (not owned; nullptr detaches). Attaching loads nothing.
  void set_store(VdbStore* store);
  VdbStore* store() const { return store_; }
  void spill();              // every ROI voxel of every channel into the store
  void load_from_store();    // every ROI voxel of every channel from the store

  // ---- ray insertion -------------------------------------------------------
  // Casts one scan into the grid (ops::ray_count, docs/RAYCAST.md): points f32
  // [n, 3] in world metres, origins [n, 3] or one [1, 3] sensor position. The
  // hits / passes counters get every ray (the per-ray rule: Beta density,
  // porosity); with a log_odds channel (and marks) each voxel the scan touched
  // is also updated once (the per-scan rule of OctoMap's insertPointCloud:
  // occupied if a ray ended in it, else free). Rays outside the ROI's reach
  // are clipped; bad ones are dropped and counted. Blocks until the scan is
  // in, and returns its counters (indexed by ops::RayStat).
  using ScanStats = std::array<std::uint32_t, ops::kRayStats>;
  ScanStats insert_scan(const Tensor& points, const Tensor& origins, const ops::RayOptions& options = {},
                        const ops::LogOddsParams& log_odds = {});
  ScanStats insert_scan(const std::vector<float>& points, const std::vector<float>& origins,
                        const ops::RayOptions& options = {}, const ops::LogOddsParams& log_odds = {});
  // Scans inserted so far.
  std::uint64_t scans() const { return scans_; }

 private:
  void init(std::vector<ChannelSpec> channels);
  std::size_t find(const std::string& name) const;

  Context* ctx_;
  GridGeometry geom_;
  VoxelCoord origin_{0, 0, 0};
  std::vector<ChannelSpec> specs_;
  std::vector<Tensor> tensors_;
  VdbStore* store_ = nullptr;
  Tensor touched_, stats_;      // per-scan touched list, ray counters (allocated on first use)
  std::uint32_t scan_mark_ = 0;  // the marks channel's current scan number
  std::uint64_t scans_ = 0;
};

// A dense size^3 patch around world_center (maps::patch_box): voxels from the
// dense grid where its ROI holds them, from the store elsewhere (zeros where
// neither has them, or where store is nullptr).
UMWELT_API DenseBlock extract_patch(const VoxelGrid& grid, const VdbStore* store, const std::string& channel,
                                    const std::array<float, 3>& world_center, std::uint32_t size = 32);

}  // namespace umwelt::maps
