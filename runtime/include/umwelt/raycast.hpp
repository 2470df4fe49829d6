#pragma once
// The raycast family: exact voxel traversal of rays (sensor origin -> point)
// through a dense ROI grid (umwelt/grid.hpp), identical on every backend.
// Contract, fixed-point and tie rules, limits: docs/RAYCAST.md.
#include <cstdint>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/grid.hpp"
#include "umwelt/tensor.hpp"

namespace umwelt::ops {

struct RayOptions {
  float min_range = 0.f;  // rays shorter than this are dropped (stats[4])
  float max_range = 0.f;  // 0: none; longer rays update free space up to it, no hit (stats[5])
  bool ignore_endpoint = false;  // the end voxel is never a hit (and never a pass)
};

// Layout of the u32 stats tensor (at least kRayStats elements) the kernels add
// to atomically; the caller zeroes it (per scan, for ray_count with marks).
enum RayStat : std::uint32_t {
  kRaysIn = 0,         // rays (points) seen
  kDroppedNonFinite,   // a coordinate NaN or Inf
  kDroppedFar,         // an end 2^14 voxels or more from roi_min
  kDroppedZero,        // origin and point quantize to the same position
  kDroppedShort,       // shorter than min_range
  kCutMaxRange,        // cut at max_range (walked, no hit)
  kMissedRoi,          // the walk reached no ROI voxel (point_count: point outside the ROI)
  kPassVisits,         // pass visits counted
  kHitVisits,          // hit visits counted
  kTouched,            // ray_count with marks: voxels first touched in this scan (slots claimed)
  kTouchedOverflow,    // of those, the ones that did not fit the touched list
  kRayStats            // number of counters
};

// Per-scan marks (OctoMap's insertPointCloud rule): marks is a u32 channel of
// the grid, zero before the first scan; touched a u32 list of storage indices;
// scan >= 1, increasing from scan to scan, < 2^31.
struct ScanMarks {
  Tensor marks;
  Tensor touched;
  std::uint32_t scan = 1;
};

// points: f32 [n, 3] world coordinates; origins: f32 [n, 3] or [1, 3]. Per ray:
// every ROI voxel before the end voxel is a PASS, the end voxel (inside the ROI,
// not cut, not ignore_endpoint) the HIT. hits / passes: u32 channels
// (geometry.storage_size() elements) that get += 1 per visit; either both or
// neither (then `marks` is required). With marks: PASS raises marks[i] to
// 2*scan, HIT to 2*scan+1 (atomic max); a voxel first raised in this scan is
// appended to touched (counter stats[kTouched], overflow stats[kTouchedOverflow]).
UMWELT_API Event ray_count(Context& ctx, const GridGeometry& geometry, const Tensor& points, const Tensor& origins,
                           const RayOptions& options, const Tensor& hits, const Tensor& passes, const Tensor& stats,
                           const ScanMarks* marks = nullptr);

struct LogOddsParams {
  float l_occ = 1.38f;
  float l_free = -1.38f;
  float l_min = -4.f;
  float l_max = 4.f;
};

// After the rays of scan `scan` went through ray_count with marks: each voxel
// touched in that scan (every voxel of the grid when the touched list
// overflowed) gets L = clamp(L + l_occ) if marks == 2*scan+1, clamp(L + l_free)
// if marks == 2*scan (OctoMap: add, then clamp to [l_min, l_max]). logodds: f32
// channel (fill it with l0 = 0 to start). One update per voxel per scan.
UMWELT_API Event scan_logodds(Context& ctx, const GridGeometry& geometry, const ScanMarks& marks, const Tensor& stats,
                              const Tensor& logodds, const LogOddsParams& params = {});

// Voxel indexing of points (f32 [n, 3]): hits[voxel of the point] += 1 for
// points inside the ROI; the others are counted (stats[kMissedRoi], NaN/Inf,
// far) and dropped.
UMWELT_API Event point_count(Context& ctx, const GridGeometry& geometry, const Tensor& points, const Tensor& hits,
                             const Tensor& stats);

// Flags per ray in ray_visits' info[i][1] (stats[k + 1] counts bit k, k < 6).
enum RayFlag : std::uint32_t {
  kRayNonFinite = 1,
  kRayFar = 2,
  kRayZero = 4,
  kRayShort = 8,
  kRayCut = 16,
  kRayMissed = 32,
  kRayHit = 64,        // the last visit listed is the hit
  kRayTruncated = 128  // more visits than max_visits; info[i][0] still counts all
};

// For tests and tools: the visited ROI voxels of every ray, in order, as ROI
// coordinates: visits u32 [n, max_visits, 3] (x, y, z); info u32 [n, 2]
// (visit count, flags). Passes then, if kRayHit, the hit last. Stats as ray_count.
UMWELT_API Event ray_visits(Context& ctx, const GridGeometry& geometry, const Tensor& points, const Tensor& origins,
                            const RayOptions& options, const Tensor& visits, const Tensor& info, const Tensor& stats);

// Fixed-point range (2^-15 voxel units) the kernels compare with, as documented.
UMWELT_API std::uint32_t ray_fixed_range(const GridGeometry& geometry, float range);

}  // namespace umwelt::ops
