#pragma once
// The volumetric mapping pipeline as an embeddable stage: fed one lidar frame
// at a time (points and ray origins in double world coordinates), it keeps a
// scrolling VoxelGrid of hit / pass counters centred on the sensor, spills
// what leaves the ROI to a VdbStore, and accumulates the per-frame and total
// ray counters. `umwelt map` is a thin caller of it; a ROS node or a script
// drives it the same way (docs/MAPS.md).
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/maps/voxel_grid.hpp"
#include "umwelt/raycast.hpp"

namespace umwelt::maps {

struct MapperOptions {
  float resolution = 0.25f;                       // voxel edge, metres
  std::array<std::uint32_t, 3> dims{400, 240, 160};  // ROI voxels
  // The ROI scrolls along an axis when the sensor is more than this many
  // voxels from its centre voxel; unset: dims[0] / 8.
  std::optional<std::uint32_t> slack;
  ops::RayOptions rays;  // max_range, ...
  // Also keep OctoMap-style log-odds (channels log_odds and marks).
  bool log_odds = false;
  ops::LogOddsParams log_odds_params;
};

// One frame: x, y, z triples in world metres (double). The spans are read
// during insert() only.
struct UMWELT_API MapperFrame {
  std::span<const double> points;
  // One origin per point, or a single sensor position for every ray.
  std::span<const double> origins;
  // Where the ROI is kept centred (x, y; z is fixed on the first frame): the
  // sensor's position, e.g. from its pose at the frame's time (must be finite).
  // Unset: the per-axis (lower) median of the finite origins, so that one bad
  // origin cannot move the ROI. Rays with a NaN/Inf or absurdly far coordinate
  // are dropped and counted (MapperFrameStats::rays); the frame goes on.
  std::optional<WorldPoint> sensor;
  double time = std::numeric_limits<double>::quiet_NaN();  // seconds, if known (reported back)
};

struct UMWELT_API MapperFrameStats {
  std::uint64_t index = 0;   // 0-based, counting every frame fed
  double time = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t points = 0;
  bool scrolled = false;     // the ROI moved for this frame
  VoxelGrid::ScanStats rays{};  // ops::RayStat counters; all 0 for an empty frame
  double cast_seconds = 0;   // in VoxelGrid::insert_scan (upload, cast, counters back)
};

struct MapperTotals {
  std::uint64_t frames = 0, points = 0;
  std::uint64_t visits = 0;   // voxel visits: pass + hit
  std::uint64_t dropped = 0;  // non-finite, too far, zero length
  std::uint64_t missed = 0;   // rays that touched no voxel of the ROI
  double cast_seconds = 0;
};

class UMWELT_API Mapper {
 public:
  explicit Mapper(Context& ctx, const MapperOptions& options = {});

  // Folds one frame into the map. The first frame with finite rays places the ROI:
  // centred on the sensor in x and y, with its centre 0.3 of its height above
  // the frame's lowest tenth of finite points (so its lowest fifth lies below the
  // ground); the world origin is that centre voxel's corner. Every frame then
  // scrolls the ROI to keep the sensor (x, y; z as placed) within the slack of
  // its centre, and casts the rays. A frame without points changes nothing; one
  // without a single finite ray changes nothing either and counts every ray as
  // dropped (rays[kRaysIn] = rays[kDroppedNonFinite] = its points).
  // Returns the frame's counters (also last_frame()).
  MapperFrameStats insert(const MapperFrame& frame);
  // Brings the store up to date with the whole ROI (before writing a .vdb or
  // reading the store); mapping may go on afterwards.
  void spill();

  // Whether a frame with points has come (before that there is no grid).
  bool started() const { return grid_ != nullptr; }
  const VoxelGrid& grid() const;
  VoxelGrid& grid();
  const VdbStore& store() const { return store_; }
  VdbStore& store() { return store_; }
  const MapperOptions& options() const { return options_; }
  // The last frame's counters, and the sums over every frame fed.
  const MapperFrameStats& last_frame() const { return last_; }
  const MapperTotals& totals() const { return totals_; }

 private:
  Context* ctx_;
  MapperOptions options_;
  VdbStore store_;
  std::unique_ptr<VoxelGrid> grid_;
  double centre_z_ = 0;
  MapperFrameStats last_;
  MapperTotals totals_;
};

}  // namespace umwelt::maps
