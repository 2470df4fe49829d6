#pragma once
// The elevation kernel family: a 2.5-D elevation map (per cell a running
// minimum and maximum height) built from lidar rays, thesis section 5.3.3.
// Contract, merge rule and the reasons for it: docs/ELEVATION.md.
//
// Per scan:
//   elevation_scan_clear(scan)            once, before the first scan
//   elevation_rays(rays of the scan)      any number of calls, any order
//   elevation_merge(scan -> min_z, max_z) folds the scan in, clears `scan`
// Every step is deterministic: the same map on every backend and for any
// order of the rays inside a scan.
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

// Scan aggregates: i32 [kElevationScanChannels, geometry.storage_size()],
// heights in fixed point (2^-15 cell edge above roi_min[2]):
// channel 0 the lowest pass height, 1 the highest endpoint, 2 the lowest endpoint.
inline constexpr std::size_t kElevationScanChannels = 3;
// Ray counters: u32 [kElevationStats] (the caller zeroes them):
// 0 bad input (NaN / Inf, a grid coordinate with |g| >= 2^14 cells, zero
// length in fixed point: dropped), 1 shorter than min_range (dropped),
// 2 longer than max_range (cut: free space up to max_range, no endpoint),
// 3 touched no cell of the ROI.
inline constexpr std::size_t kElevationStats = 4;

struct ElevationRayOptions {
  float min_range = 0.f;  // metres; rays shorter than this are dropped (0: none)
  float max_range = 0.f;  // metres; longer rays are cut here, no endpoint (0 or inf: none)
};

// Sets the scan aggregates to "nothing seen".
UMWELT_API Event elevation_scan_clear(Context& ctx, const Tensor& scan);
// Sets a map to unknown: min_z = +inf, max_z = -inf (f32, storage_size() each).
UMWELT_API Event elevation_map_clear(Context& ctx, const Tensor& min_z, const Tensor& max_z);

// One ray per point: from origins[i] (or origins[0] when origins is [1, 3])
// to points[i], f32 [N, 3] world coordinates, through the 2-D grid `g`
// (g.dims[2] == 1; cells g.resolution square, heights relative to g.roi_min[2]).
UMWELT_API Event elevation_rays(Context& ctx, const GridGeometry& g, const Tensor& points, const Tensor& origins,
                                const Tensor& scan, const Tensor& stats, const ElevationRayOptions& options = {});

// Folds the scan into min_z / max_z (f32, storage_size() each, storage order
// of GridGeometry::index) and clears the scan for the next one.
UMWELT_API Event elevation_merge(Context& ctx, const GridGeometry& g, const Tensor& scan, const Tensor& min_z,
                                 const Tensor& max_z);

// World height of a fixed-point scan height, as the merge computes it.
UMWELT_API float elevation_height(const GridGeometry& g, std::int32_t q);
// A range in metres as the fixed-point range the kernels compare with (0: none).
UMWELT_API std::uint32_t elevation_fixed_range(const GridGeometry& g, float metres);

}  // namespace umwelt::ops
